"""Benchmarks of the pose variants: fit and one step on the packing demo (7-D poses).

The steps are regular mid-motion steps (long commanded duration) towards a
target displaced in position and rotated about z, so the orientation part
(quaternion log/exp maps and their Jacobians) does real work every step.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios.pose import packing_demo
from dmpbench.variants.core import quaternion as qt

from dmpbench import variants

DT = 0.002

#: Costly calls are counted once under callgrind (counts are deterministic), after 3 warm-ups.
ONE_CALL = pytest.mark.instructions(calls=1, warmup=3)


def _goal(demo) -> np.ndarray:
    goal = demo.goal.copy()
    goal[:3] += np.array([0.1, -0.05, 0.02])
    goal[3:] = qt.product(qt.exp(np.array([0.0, 0.0, 0.2])), goal[3:])
    return goal


def _bench_fit(benchmark, name: str) -> None:
    demo = packing_demo()
    benchmark(lambda: variants.create(name).fit(demo))


def _bench_step(benchmark, name: str) -> None:
    demo = packing_demo()
    v = variants.create(name).fit(demo)
    v.start(demo.y0, _goal(demo), 1e4)
    v.step(DT)
    benchmark(v.step, DT)


@ONE_CALL
def test_bench_dmp_pose_fit(benchmark) -> None:
    _bench_fit(benchmark, "dmp_pose")


def test_bench_dmp_pose_step(benchmark) -> None:
    _bench_step(benchmark, "dmp_pose")


@ONE_CALL
def test_bench_dmp_pp_pose_fit(benchmark) -> None:
    _bench_fit(benchmark, "dmp_pp_pose")


def test_bench_dmp_pp_pose_step(benchmark) -> None:
    _bench_step(benchmark, "dmp_pp_pose")
