"""Benchmarks of metric evaluation: all registered metrics on one Fig. 2-sized cell.

Run with ``make bench``.  The cell is the comp_scalings demo (3 DoF, 1012
samples, T = 5.055 s) replayed as an execution with a 0.05 s tail, so every
sample-count-dependent cost is that of a real paper cell.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.metrics.registry import evaluate
from dmpbench.scenarios import demos
from dmpbench.scenarios.scenario import CellResult, Event, Scenario
from dmpbench.variants import Trajectory

from dmpbench import metrics

#: Costly calls are counted once under callgrind (counts are deterministic), after 3 warm-ups.
ONE_CALL = pytest.mark.instructions(calls=1, warmup=3)


def _cell() -> CellResult:
    demo = demos.load("comp_scalings")
    tail = 10
    t = np.r_[demo.t - demo.t[0], demo.duration + 0.005 * np.arange(1, tail + 1)]
    pad = lambda a: np.vstack([a, np.repeat(a[-1:], tail, axis=0)])  # noqa: E731
    traj = Trajectory(t, t / demo.duration, pad(demo.y), pad(demo.dy), pad(demo.ddy))
    sc = Scenario(
        "bench", "comp_scalings", goal=tuple(demo.goal), dt=0.005,
        events=(Event(2.0, "goal", goal=tuple(demo.goal)),),
    )  # fmt: skip
    return CellResult(sc, "replay", demo, traj, np.full(t.size - 1, 2e-5))


@ONE_CALL
def test_bench_evaluate_all_metrics(benchmark) -> None:
    cell = _cell()
    rows = benchmark(evaluate, cell)
    assert {r[0].split(".")[0] for r in rows} == set(metrics.available())


@ONE_CALL
def test_bench_frechet(benchmark) -> None:
    cell = _cell()
    value = benchmark(metrics.get("frechet").fn, cell)
    assert value < 1e-9
