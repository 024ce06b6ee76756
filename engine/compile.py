"""Load or compile the machine code of the built-in variants (``dmpbench compile``).

The variants' per-step work is compiled by numba (variants/compiled/jit.py) the first
time it runs on a machine and cached on disk (a directory named by the sources'
hash); every later process loads it from there.  :func:`compile_variants` runs one short cell of
every built-in variant on the paper's and the pose suite's scenarios, so that
this happens once, at installation (``make install``), and not inside the
first sweep or test (docs/performance.md §2).  ``dmpbench compile`` first removes the
cache's damaged files (:func:`dmpbench.variants.compiled.jit.repair_active_cache`, before any
compiled code is loaded), so that it always leaves a cache that verifies.
"""

from __future__ import annotations

import time

from ..scenarios.scenario import get
from .cell import run_cell

#: ``(scenario, variants)``: together they reach every compiled path of the built-in
#: variants (goal moves, via-point groups added and moved, kinematic limits, poses).
WARM_CELLS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("dynamic_via_points", ("dmp_pp", "vmp")),
    ("displaced_target_a", ("dmp", "dmp_rot", "dmp_bio_plus", "dmp_pp", "vmp")),
    ("close_endpoints", ("dmp_pp",)),
    ("kinematic_limits", ("mpc_classical", "mpc_dmp_pp")),
    ("pose_box_displaced", ("dmp_pose", "dmp_pp_pose")),
    ("pose_packing_obstacle", ("dmp_pp_pose",)),
)


def compile_variants() -> list[tuple[str, str, float]]:
    """Run each cell of :data:`WARM_CELLS`; return ``(scenario, variant, seconds)`` per cell.

    Raises
    ------
    RuntimeError
        If a cell does not finish ``ok`` (naming it and its note).
    """
    times = []
    for scenario, names in WARM_CELLS:
        for name in names:
            t0 = time.perf_counter()
            cell = run_cell(get(scenario), name)
            if cell.status != "ok":
                raise RuntimeError(f"compile: {scenario} x {name} ended {cell.status}: {cell.note}")
            times.append((scenario, name, time.perf_counter() - t0))
    return times
