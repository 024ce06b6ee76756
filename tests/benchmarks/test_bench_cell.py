"""One full scenario cell: DMP++ on the paper's dynamic via-point task (Figs. 3-4).

:func:`dmpbench.engine.cell.run_cell` end to end: demo, fit, 1500 control cycles
with a moving obstacle (via-point group replaced at t > 1.8 s) and a moving
box (goal change at t > 3 s), every step timed.  This is the number the
timing gate watches for the whole pipeline; the per-variant benchmarks watch
the pieces.
"""

from __future__ import annotations

from dmpbench.engine.cell import run_cell
from dmpbench.scenarios import scenario as sc

SCENARIO = "dynamic_via_points"
VARIANT = "dmp_pp"


def test_bench_cell_dynamic_via_points_dmp_pp(benchmark) -> None:
    scenario = sc.get(SCENARIO)
    cell = benchmark.pedantic(run_cell, args=(scenario, VARIANT), rounds=5, warmup_rounds=1)
    assert cell.status == "ok", cell.note
    assert cell.trajectory is not None and len(cell.step_times) == len(cell.trajectory) - 1
