"""DMP++'s online cycle through its slotted pool: copies keep it, states stay reusable."""

from __future__ import annotations

import copy
import pickle
import weakref

import numpy as np
from dmpbench.scenarios import demos
from dmpbench.variants.dmp_pp.cycle_pool import CyclePool
from dmpbench.variants.state_pool import REUSE

from dmpbench import variants


def _running() -> variants.Variant:
    demo = demos.load("comp_scalings")
    v = variants.create("dmp_pp", n_kernels=15).fit(demo)
    v.start(demo.y0, demo.goal, 4.0)
    v.set_via_points("target", demo.y[[800, 900]])
    v.step(0.002)
    return v


def _trace(v: variants.Variant, goal: np.ndarray, n: int = 200) -> np.ndarray:
    rows = []
    for k in range(n):
        if k % 4 == 0:
            v.set_goal(goal + 1e-4 * k)
        s = v.step(0.002)
        rows.append(np.concatenate([s.y, s.dy, s.ddy, [s.t, s.s]]))
    return np.array(rows)


def test_copies_of_a_running_dmp_pp_cycle_as_the_original() -> None:
    v = _running()
    goal = demos.load("comp_scalings").goal
    copies = [copy.deepcopy(v), pickle.loads(pickle.dumps(v))]
    expected = _trace(v, goal)
    for c in copies:
        assert type(c._pool) is CyclePool
        np.testing.assert_array_equal(_trace(c, goal), expected)


def test_a_cycle_reuses_the_state_of_two_steps_ago_only_when_dropped() -> None:
    v = _running()
    first = v.step(0.002)
    kept = first.y.copy()
    v.step(0.002)
    third = v.step(0.002)
    assert third is not first  # ``first`` is still held here: never written again
    np.testing.assert_array_equal(first.y, kept)
    if REUSE:  # dropped at once: the pool's two states in turn (ids could be recycled)
        older, newer = weakref.ref(v.step(0.002).y), weakref.ref(v.step(0.002).y)
        for _ in range(4):
            y = v.step(0.002).y
            assert y is older()  # a weak reference holds nothing: the state is reused
            older, newer = newer, weakref.ref(y)
            del y
