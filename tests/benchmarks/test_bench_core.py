"""Benchmarks of the foundation: one DMP++ control cycle and one classical DMP step.

Run with ``make bench``.  The DMP++ cycle is the paper's online loop body
(docs/method.md §5.9-§5.11): 3 DoF, 30 kernels, the target moved every cycle, two
via-point groups with 5 points active.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios import demos

from dmpbench import variants
from tests.benchmarks._moving import moved

DT = 0.002

#: Costly calls are counted once under callgrind (counts are deterministic), after 3 warm-ups.
ONE_CALL = pytest.mark.instructions(calls=1, warmup=3)


def _dmp_pp_running(scaling: str = "none"):
    demo = demos.load("comp_scalings")
    v = variants.create("dmp_pp", n_kernels=30, scaling=scaling).fit(demo)
    v.start(demo.y0, demo.goal + np.array([-0.3, 0.4, 0.1]) * (scaling != "none"), 10.0)
    v.set_via_points("obstacle", demo.y[[300, 400, 500]])
    v.set_via_points("target", demo.y[[800, 900]])
    v.step(DT)
    return v, demo.goal


def _cycle_benchmark(benchmark, scaling: str) -> None:
    v, goal = _dmp_pp_running(scaling)
    goals = moved(goal, 0.05)

    def cycle() -> None:
        v.set_goal(next(goals))
        v.step(DT)

    benchmark(cycle)
    assert v.via_point_groups == ("obstacle", "target")


def test_bench_dmp_pp_cycle(benchmark) -> None:
    _cycle_benchmark(benchmark, "none")


def test_bench_dmp_pp_cycle_rot(benchmark) -> None:
    """The same cycle with a rotation K_s (its own reference path through K_s)."""
    _cycle_benchmark(benchmark, "rot")


def test_bench_dmp_pp_event_cycle(benchmark) -> None:
    """An event cycle: the obstacle group (3 points) moved, then ``step``.

    The step removes the group (downdate), searches the new points' phases
    backwards against the updated reference (docs/method.md §5.10), adds them as
    one batch, then runs the control cycle (state constraints, eq. (1), Euler, phase).
    """
    v, _ = _dmp_pp_running("none")
    groups = moved(demos.load("comp_scalings").y[[300, 400, 500]], 0.02)

    def cycle() -> None:
        v.set_via_points("obstacle", next(groups))
        v.step(DT)

    benchmark(cycle)
    assert v.via_point_groups == ("obstacle", "target")


@ONE_CALL
def test_bench_dmp_pp_fit(benchmark) -> None:
    demo = demos.load("comp_scalings")
    benchmark(lambda: variants.create("dmp_pp", n_kernels=30).fit(demo))


def test_bench_dmp_step(benchmark) -> None:
    demo = demos.load("comp_scalings")
    v = variants.create("dmp").fit(demo)
    v.start(demo.y0, demo.goal, 1e6)  # long duration: every benchmarked step is a regular one
    benchmark(v.step, DT)


@ONE_CALL
def test_bench_dmp_fit(benchmark) -> None:
    demo = demos.load("comp_scalings")
    benchmark(lambda: variants.create("dmp").fit(demo))
