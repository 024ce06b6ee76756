"""What instruction counts depend on besides the code: the environment of a counted run.

The same code counts the same instructions only with the same interpreter, the same
compiled libraries, the same valgrind, the same host CPU (glibc and numpy pick their
kernels by CPU) and the same environment variables of the counted run: the tool's own
(:data:`RUN_SETTINGS`) and the project's (``run-env``, ``unset-env``: for instance the CPU
a JIT compiler compiles for).  :func:`describe` records those; :func:`differences` says
which of them differ between a baseline and now, so that the gate never compares counts
across them.

This module imports only the standard library: :mod:`dmpbench.bench.runner` loads it by
its path into the interpreter of a worktree it measures, whatever that tree holds.
"""

from __future__ import annotations

import platform
import shutil
import subprocess
import sys
from collections.abc import Iterable, Mapping
from importlib import metadata
from pathlib import Path

#: Environment variables of every counted run (and of the native run before it).
RUN_SETTINGS = {
    "PYTHONHASHSEED": "0",  # str/bytes hashes, hence dict and set layouts, fixed
    "OPENBLAS_NUM_THREADS": "1",  # no BLAS threads: one deterministic instruction stream
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "OPENBLAS_CORETYPE": "Haswell",  # the same OpenBLAS kernels on every x86-64 host
}


def valgrind_version() -> str | None:
    """``valgrind --version`` (None when valgrind is not on PATH)."""
    exe = shutil.which("valgrind")
    if exe is None:
        return None
    out = subprocess.run([exe, "--version"], capture_output=True, text=True, check=False)
    return out.stdout.strip() or None


def cpu_model() -> str:
    """The host CPU's model name (``/proc/cpuinfo``; ``platform.processor()`` elsewhere)."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text(errors="replace").splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    return platform.processor() or "unknown"


def package_versions(packages: tuple[str, ...]) -> dict[str, str | None]:
    """Installed version of each distribution (None when it is not installed)."""
    out: dict[str, str | None] = {}
    for name in packages:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def settings(run_env: Mapping[str, str]) -> dict[str, str]:
    """The variables a counted run sets: :data:`RUN_SETTINGS`, then the project's ``run-env``."""
    return {**RUN_SETTINGS, **run_env}


def describe(
    packages: Iterable[str], run_env: Mapping[str, str], unset_env: Iterable[str]
) -> dict[str, object]:
    """The environment of a counted run made with this interpreter.

    Parameters
    ----------
    packages : iterable of str
        Distributions whose installed versions are recorded.
    run_env : mapping of str to str
        The project's variables of the counted run (``run-env``), recorded in
        ``settings`` with the tool's own.
    unset_env : iterable of str
        The variables removed from it (``unset-env``), recorded sorted under ``unset``.
    """
    return {
        "python": f"{sys.implementation.name} {platform.python_version()}",
        "machine": platform.machine(),
        "cpu": cpu_model(),
        "valgrind": valgrind_version(),
        "settings": settings(run_env),
        "unset": sorted(unset_env),
        "packages": package_versions(tuple(packages)),
    }


def differences(baseline: dict[str, object], now: dict[str, object]) -> list[str]:
    """Human-readable differences between two environments (empty when they match)."""
    out = []
    for key in sorted(set(baseline) | set(now)):
        a, b = baseline.get(key), now.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            for sub in sorted(set(a) | set(b)):
                if a.get(sub) != b.get(sub):
                    out.append(f"{key}.{sub}: {a.get(sub)!r} (baseline) vs {b.get(sub)!r} (now)")
        elif a != b:
            out.append(f"{key}: {a!r} (baseline) vs {b!r} (now)")
    return out
