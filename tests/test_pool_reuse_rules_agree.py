"""``StatePool.take``, ``PooledStep.step`` and ``CyclePool.cycle`` decide reuse alike.

The rule is written inline in each (one frame per step, docs/performance.md §4); this
drives both through the same patterns of what the caller keeps and requires the same
decisions: a state is reused only when nothing outside the pool refers to it or its arrays.
"""

from __future__ import annotations

import contextlib
import weakref

import numpy as np
from dmpbench.variants.compiled.dmp_pp_cycle import CFG
from dmpbench.variants.dmp_pp import cycle_pool
from dmpbench.variants.dmp_pp.cycle_pool import CyclePool
from dmpbench.variants.state_pool import REUSE, PooledStep, StatePool
from hypothesis import given, settings
from hypothesis import strategies as st

#: What the caller keeps of each state it gets, until the end of the run.
KEEPS = ("nothing", "state", "y", "dy slice", "ddy view", "weak reference to y")


class _Native:
    """A stand-in for the compiled step: writes nothing, returns the phase 0."""

    @staticmethod
    def call(*args: object) -> float:
        return 0.0


@contextlib.contextmanager
def _stub_cycle():
    """``CyclePool.cycle`` with the compiled cycle replaced by :class:`_Native` (status 0)."""
    real = cycle_pool.ONLINE_CYCLE
    cycle_pool.ONLINE_CYCLE = _Native()
    try:
        yield
    finally:
        cycle_pool.ONLINE_CYCLE = real


def _keep(state, how: str, held: list) -> None:
    if how == "state":
        held.append(state)
    elif how == "y":
        held.append(state.y)
    elif how == "dy slice":
        held.append(state.dy[1:])
    elif how == "ddy view":
        held.append(state.ddy.view())
    elif how == "weak reference to y":
        held.append(weakref.ref(state.y))  # does not hold it: reuse stays allowed


def _decisions(get, pattern: list[str]) -> list[bool]:
    """For each call: whether it handed out the state of two calls before."""
    held: list = []
    ids: list[int] = []
    out = []
    for how in pattern:
        state = get()
        out.append(len(ids) >= 2 and id(state) == ids[-2])
        ids.append(id(state))
        _keep(state, how, held)
        del state
    return out


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from(KEEPS), min_size=3, max_size=30))
def test_take_step_and_cycle_reuse_the_same_states(pattern: list[str]) -> None:
    pool = StatePool(3)
    step = PooledStep(3, _Native(), np.zeros(4))
    by_take = _decisions(lambda: pool.take(0.0, 0.0), pattern)
    by_step = _decisions(lambda: step.step(None, 0.001), pattern)
    assert by_take == by_step
    with _stub_cycle():
        cp, a, cfg, x = CyclePool(3), np.zeros((1, 1)), np.zeros(len(CFG) + 1), np.zeros(3)
        by_cycle = _decisions(lambda: cp.cycle(a, a, a, a, cfg, x, None, True, 0.001), pattern)
    assert by_cycle == by_take
    if not REUSE:
        assert not any(by_take)


def test_a_state_nothing_keeps_is_reused_and_a_kept_one_is_not() -> None:
    pattern = ["nothing"] * 4 + ["y", "nothing", "nothing"]
    got = _decisions(lambda: PooledStep(3, _Native(), np.zeros(4)).step(None, 0.001), ["nothing"])
    assert got == [False]
    step = PooledStep(3, _Native(), np.zeros(4))
    decisions = _decisions(lambda: step.step(None, 0.001), pattern)
    if REUSE:  # the 5th state's y is kept: the 7th call must not reuse it
        assert decisions == [False, False, True, True, True, True, False]
