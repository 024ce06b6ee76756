"""One choice of BLAS kernels, so that results do not depend on the CPU model.

OpenBLAS (numpy's BLAS) picks its kernels for the CPU it runs on, and kernels differ in the
order of their floating-point operations.  Most cells do not notice; the cells that amplify
last-bit differences (docs/performance.md §3: DMP++ with goals and via-point groups moved
while the motion runs) do, by up to about 1e-1 relative in a goal error of 1e-6 m.  Measured on
the DMP++ moving via-points cell: OpenBLAS' ``SkylakeX`` kernels give a goal error of
9.888e-7 m, ``Haswell`` and ``Zen`` 8.823e-7 m, ``Prescott`` 9.547e-7 m.

:func:`pin_kernels` selects the ``Haswell`` kernels (AVX2 and FMA: every x86-64 CPU of the last
decade, AMD included) through ``OPENBLAS_CORETYPE`` before numpy loads OpenBLAS, so the
committed reports reproduce on any such machine.  It is called when :mod:`dmpbench` is imported
and changes nothing when the variable is already set, when numpy was imported first (then the
kernels are chosen already; :func:`kernels` reports which) or when the CPU lacks those
instructions.  Worker processes inherit the variable.  :func:`mismatch` says when the loaded
kernels are others (``dmpbench run`` and ``reproduce`` print it before a sweep), so that a
run whose last-bit-sensitive cells may differ from the committed reports is never silent.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

#: The OpenBLAS core type the committed reports were computed with.
CORETYPE = "Haswell"
#: CPU flags (``/proc/cpuinfo``) the kernels need.
_NEEDED_FLAGS = frozenset({"avx2", "fma"})


def _cpu_flags() -> frozenset[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return frozenset()
    for line in text.splitlines():
        if line.startswith("flags"):
            return frozenset(line.partition(":")[2].split())
    return frozenset()


def pin_kernels() -> bool:
    """Select :data:`CORETYPE` for OpenBLAS if it can still take effect; True if it did."""
    if "OPENBLAS_CORETYPE" in os.environ or "numpy" in sys.modules:
        return False
    if not _NEEDED_FLAGS <= _cpu_flags():
        return False
    os.environ["OPENBLAS_CORETYPE"] = CORETYPE
    return True


def kernels() -> str:
    """The kernels the loaded OpenBLAS uses (``"unknown"`` for another BLAS or no OpenBLAS)."""
    try:
        from threadpoolctl import threadpool_info
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        return "unknown"
    for pool in threadpool_info():
        if pool.get("internal_api") == "openblas":
            return str(pool.get("architecture") or "unknown")
    return "unknown"


def mismatch() -> str | None:
    """Why this process's numbers may differ from the committed reports, or None.

    None when the loaded OpenBLAS uses :data:`CORETYPE` or the kernels are unknown
    (another BLAS); else one sentence naming the kernels and the remedy.
    """
    found = kernels()
    if found == "unknown" or found.lower() == CORETYPE.lower():
        return None
    lead = (
        f"OpenBLAS uses its {found} kernels, not {CORETYPE}: cells that amplify last-bit "
        "differences (docs/performance.md §3) may differ from the committed reports"
    )
    if not _NEEDED_FLAGS <= _cpu_flags():
        return f"{lead}; this CPU lacks {'/'.join(sorted(_NEEDED_FLAGS))}, which they need"
    if "OPENBLAS_CORETYPE" in os.environ:
        return f"{lead} (OPENBLAS_CORETYPE={os.environ['OPENBLAS_CORETYPE']} is set)"
    return (
        f"{lead} (numpy was imported before dmpbench); set OPENBLAS_CORETYPE={CORETYPE} "
        "or import dmpbench before numpy"
    )
