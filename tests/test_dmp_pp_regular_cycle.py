"""DMP++'s regular cycle: ``Variant.step`` calls the online cycle directly, with the same numbers.

With no measurement and no via-point change, ``step`` hands a moved goal (or none) to
the variant's regular cycle (``OnlineStep._regular_moved``, ``_regular_step``, bound in a
``MethodStep``) instead of ``_step`` and ``Changes``; everything else takes the hook.  A
variant whose steps all go through the hook (``_regular`` cleared) must give the same
states bit for bit, keep the same pending changes and raise the same errors, whatever the
sequence of goal moves (late ones re-time the remainder), via-point groups, measured
states and step lengths.
"""

from __future__ import annotations

import copy
import gc
import pickle
import warnings
import weakref
from functools import cache
from unittest import mock

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.dmp_pp import cycle_pool
from dmpbench.variants.dmp_pp.primitive import DMPPlusPlus, ViaPointsLeftOut
from dmpbench.variants.dmp_pp.via_event_step import EventMethodStep
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants

DT = 0.002
#: One action between two steps: a goal move (of this size), a via-point group, a measured
#: state, or nothing; and the step's length in control periods.
ACTIONS = st.tuples(
    st.sampled_from(["none", "goal", "goal", "late goal", "group", "clear", "measured"]),
    st.floats(-0.05, 0.05),
    st.sampled_from([1.0, 1.0, 1.0, 4.0, 0.5]),
)


@cache
def _fitted(scaling: str, adapt: bool) -> DMPPlusPlus:
    demo = demos.load("comp_scalings")
    v = variants.create("dmp_pp", n_kernels=15, scaling=scaling, adapt_to_state=adapt)
    assert isinstance(v, DMPPlusPlus)
    return v.fit(demo)


def _pair(scaling: str, adapt: bool, duration: float) -> tuple[DMPPlusPlus, DMPPlusPlus]:
    demo = demos.load("comp_scalings")
    pair = copy.deepcopy(_fitted(scaling, adapt)), copy.deepcopy(_fitted(scaling, adapt))
    for v in pair:
        v.start(demo.y0, demo.goal + 0.1 * (scaling != "none"), duration)
        v.set_via_points("target", demo.y[[800, 900]])
    assert isinstance(pair[0]._regular, EventMethodStep)
    pair[1]._regular = None  # every step through the hook
    return pair


def _values(state: variants.State) -> tuple[float, float, bytes]:
    return state.t, state.s, np.concatenate([state.y, state.dy, state.ddy]).tobytes()


def _act(v: DMPPlusPlus, action: tuple[str, float, float]) -> str:
    kind, size, periods = action
    demo = demos.load("comp_scalings")
    try:
        if kind == "goal":
            v.set_goal(v.goal + size)
        elif kind == "late goal":
            v.set_goal(v.goal + 20 * size)
        elif kind == "group":
            v.set_via_points("obstacle", demo.y[[300, 400]] + size)
        elif kind == "clear" and "obstacle" in v.via_point_groups:
            v.clear_via_points("obstacle")
        elif kind == "measured":
            v.set_measured_state(v.state.y + size / 10, v.state.dy)
        return repr(_values(v.step(DT * periods)))
    except (ValueError, RuntimeError, KeyError) as exc:
        return f"{type(exc).__name__}: {exc}"


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(["none", "rot"]),
    st.booleans(),
    st.floats(0.3, 2.0),
    st.lists(ACTIONS, min_size=1, max_size=120),
)
def test_the_regular_cycle_gives_the_hooks_numbers_bit_for_bit(
    scaling: str, adapt: bool, duration: float, actions: list[tuple[str, float, float]]
) -> None:
    fast, hooked = _pair(scaling, adapt, duration)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ViaPointsLeftOut)  # raised alike by both
        for action in actions:
            assert _act(fast, action) == _act(hooked, action)
            assert fast.goal.tobytes() == hooked.goal.tobytes()
            assert fast.via_point_groups == hooked.via_point_groups
    np.testing.assert_array_equal(fast.weights, hooked.weights)
    np.testing.assert_array_equal(fast.P, hooked.P)


def _refuse(*args: object) -> None:
    raise AssertionError("the regular cycle called _step")


def test_a_moved_goal_and_a_plain_step_bypass_the_hook() -> None:
    v, _ = _pair("none", False, 2.0)
    v.step(DT)  # applies the pending group through the hook
    v._step = _refuse  # type: ignore[method-assign]
    for k in range(50):
        if k % 2:
            v.set_goal(v.goal + 1e-4)
        state = v.step(DT)
        assert v.state is state and v._pending_goal is None
    assert state.t == pytest.approx(51 * DT, rel=1e-14)


def test_a_late_goal_move_re_times_in_the_regular_cycle_as_in_the_hook() -> None:
    fast, hooked = _pair("none", False, 1.0)
    for v in (fast, hooked):
        for _ in range(400):
            v.step(DT)
        v.set_goal(v.goal + 0.3)
    assert _values(fast.step(DT)) == _values(hooked.step(DT))
    assert fast._retimed and hooked._retimed
    np.testing.assert_array_equal(fast.weights, hooked.weights)


def test_the_hook_takes_what_the_regular_cycle_does_not() -> None:
    demo = demos.load("comp_scalings")
    ledger = variants.create("dmp_pp", n_kernels=15, record_constraints=True).fit(demo)
    reference = variants.create("dmp_pp", n_kernels=15, execution="reference").fit(demo)
    for v in (ledger, reference):
        v.start(demo.y0, demo.goal, 2.0)
        assert v._regular is None

    class OwnStep(DMPPlusPlus):
        def _step(self, dt: float, changes: variants.Changes) -> variants.State:
            return super()._step(dt, changes)

    own = OwnStep(n_kernels=15).fit(demo)
    own.start(demo.y0, demo.goal, 2.0)
    assert own._regular is None
    v, _ = _pair("none", True, 2.0)
    v.step(DT)
    v.set_measured_state(v.state.y + 0.01, v.state.dy)
    v.set_goal(v.goal + 0.01)
    assert v._regular.moved(v, DT, v._pending_goal) is None  # a measured state waits: no change
    calls = []
    hook = v._step
    v._step = lambda dt, changes: calls.append(changes) or hook(dt, changes)  # type: ignore
    v.step(DT)
    assert len(calls) == 1 and calls[0].goal is not None and v._measured is None
    v.step(DT)
    assert len(calls) == 1  # back to the regular cycle
    for _ in range(300):
        v.step(DT)
    v.reverse()
    assert v._regular is None


def test_a_failing_cycle_leaves_the_goal_pending() -> None:
    v = _pair("none", False, 2.0)[0]
    v.step(DT)
    goal_before = v.goal
    moved = v.goal + 0.01
    v.set_goal(moved)

    class Singular:
        @staticmethod
        def call(*args: object) -> int:
            return -2

    real = cycle_pool.ONLINE_CYCLE
    cycle_pool.ONLINE_CYCLE = Singular()  # type: ignore[assignment]
    try:
        with pytest.raises(np.linalg.LinAlgError, match=r"singular innovation matrix S .*info=2"):
            v.step(DT)
    finally:
        cycle_pool.ONLINE_CYCLE = real
    np.testing.assert_array_equal(v.goal, goal_before)
    np.testing.assert_array_equal(v._pending_goal, moved)


def test_copies_of_a_running_dmp_pp_keep_their_own_regular_cycle() -> None:
    v, _ = _pair("rot", False, 2.0)
    v.step(DT)
    for c in (copy.deepcopy(v), pickle.loads(pickle.dumps(v))):
        run = c._regular
        assert isinstance(run, EventMethodStep) and run.step is DMPPlusPlus._regular_step
        assert run.event is DMPPlusPlus._regular_event
        assert run.limit == v._regular.limit == v.max_step
        twin = copy.deepcopy(v)
        for w in (twin, c):
            w.set_goal(w.goal + 0.01)
        assert _values(c.step(DT)) == _values(twin.step(DT))


@pytest.mark.parametrize("name", ["dmp", "vmp", "dmp_pp"])
def test_a_started_variant_is_freed_with_its_last_reference(name: str) -> None:
    """The regular step holds no reference back to its variant: no cycle to collect."""
    demo = demos.load("comp_scalings")
    v = variants.create(name, n_kernels=15).fit(demo)
    v.start(demo.y0, demo.goal, 2.0)
    v.set_goal(demo.goal + 0.01)
    v.step(DT)
    assert v._regular is not None
    ref = weakref.ref(v)
    enabled = gc.isenabled()
    gc.disable()
    try:
        del v
        assert ref() is None
    finally:
        if enabled:
            gc.enable()


@pytest.mark.parametrize("name", ["dmp", "vmp", "dmp_pp"])
def test_a_step_hook_set_on_the_instance_before_start_runs_every_step(name: str) -> None:
    """An instance's own ``_step`` (set before ``start``) is not bypassed by the regular step."""
    demo = demos.load("comp_scalings")
    v = variants.create(name, n_kernels=15).fit(demo)
    calls: list[float] = []
    hook = v._step
    v._step = lambda dt, changes: calls.append(dt) or hook(dt, changes)  # type: ignore
    v.start(demo.y0, demo.goal, 2.0)
    assert v._regular is None
    for k in range(4):
        if k == 2:
            v.set_goal(demo.goal + 0.01)
        v.step(DT)
    assert calls == [DT] * 4


@pytest.mark.parametrize("name", ["dmp", "vmp", "dmp_pp"])
def test_a_step_hook_patched_on_the_class_runs_every_step(name: str) -> None:
    """``mock.patch.object`` of the variant's class's ``_step`` is honoured (started after it)."""
    demo = demos.load("comp_scalings")
    v = variants.create(name, n_kernels=15).fit(demo)
    cls = type(v)
    calls: list[float] = []
    hook = cls._step

    def spy(self: variants.Variant, dt: float, changes: object) -> variants.State:
        calls.append(dt)
        return hook(self, dt, changes)

    with mock.patch.object(cls, "_step", spy):
        v.start(demo.y0, demo.goal, 2.0)
        assert v._regular is None
        for _ in range(3):
            v.step(DT)
    assert calls == [DT] * 3
    v.start(demo.y0, demo.goal, 2.0)  # the patch is gone: the regular step again
    assert v._regular is not None
