"""The conformance suite: built-ins pass, deliberately broken variants fail the right checks."""

from __future__ import annotations

import os

import numpy as np
import pytest
from dmpbench.variants import Changes, Demo, State, Variant, check_variant
from dmpbench.variants.checks.suite import (
    CheckReport,
    ConformanceError,
    check_names,
    synthetic_demo,
    synthetic_pose_demo,
)
from dmpbench.variants.interface import FloatArray

from dmpbench import variants


class PointAttractor(Variant):
    """A crude but honest baseline: a critically damped spring to the goal.

    ``ÿ = ω² (g - y) - 2ω ẏ`` with ``ω = 10 / T``, semi-implicit Euler; it
    ignores the demo's shape entirely.
    """

    name = "test_attractor"
    label = "Attractor"
    capabilities = frozenset({"online_goal"})

    def _fit(self, demo: Demo) -> None:
        pass

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        self._t, self._y, self._dy, self._g = 0.0, y0, np.zeros_like(y0), goal
        self._w = 10.0 / duration
        return self._state_now()

    def _acc(self) -> FloatArray:
        return self._w**2 * (self._g - self._y) - 2 * self._w * self._dy

    def _state_now(self) -> State:
        s = min(self._t * self._w / 10.0, 1.0)
        return State(self._t, s, self._y.copy(), self._dy.copy(), self._acc())

    def _integrate(self, h: float) -> None:
        self._dy = self._dy + h * self._acc()
        self._y = self._y + h * self._dy

    def _step(self, dt: float, changes: Changes) -> State:
        if changes.goal is not None:
            self._g = changes.goal
        self._integrate(dt)
        self._t += dt
        return self._state_now()


class IgnoresDt(PointAttractor):
    """Reports t + dt but always integrates 10 ms."""

    name = "test_ignores_dt"

    def _step(self, dt: float, changes: Changes) -> State:
        if changes.goal is not None:
            self._g = changes.goal
        self._integrate(0.01)
        self._t += dt
        return self._state_now()


class FrozenClock(PointAttractor):
    """Never advances t (a rollout would loop forever: the checks must not)."""

    name = "test_frozen_clock"

    def _step(self, dt: float, changes: Changes) -> State:
        self._integrate(dt)
        return self._state_now()


class LeaksState(PointAttractor):
    """Keeps the velocity of the previous execution."""

    name = "test_leaks_state"

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        dy = getattr(self, "_dy", np.zeros_like(y0))
        st = super()._start(y0, goal, duration)
        if dy.shape == y0.shape:
            self._dy = dy
        return st


class FakeViaPoints(PointAttractor):
    """Claims via-points; the base class validates them, the variant ignores them."""

    name = "test_fake_via"
    capabilities = frozenset({"online_goal", "via_points"})


class AcceptsNaN(PointAttractor):
    """Bypasses the validation of start()."""

    name = "test_accepts_nan"

    def start(self, y0, goal, duration) -> State:  # type: ignore[override]
        y0, goal = np.asarray(y0, float), np.asarray(goal, float)
        self._y0, self._goal, self._duration = y0, goal, abs(float(duration)) or 1.0
        self._active_groups, self._pending_goal, self._pending_groups = set(), None, {}
        self._state = self._start(y0.copy(), goal.copy(), self._duration)
        return self._state


class SilentGoal(PointAttractor):
    """Does not declare online_goal but silently accepts set_goal()."""

    name = "test_silent_goal"
    capabilities = frozenset()

    def set_goal(self, goal) -> None:  # type: ignore[override]
        self._pending_goal = np.asarray(goal, float)


class Noisy(PointAttractor):
    """Non-deterministic: noise from the OS entropy pool."""

    name = "test_noisy"

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        rng = np.random.default_rng(int.from_bytes(os.urandom(8), "little"))
        return super()._start(y0, goal + 1e-3 * rng.standard_normal(goal.shape), duration)


class WrongShapes(PointAttractor):
    """Returns positions of shape (1, n)."""

    name = "test_wrong_shapes"

    def _state_now(self) -> State:
        st = super()._state_now()
        return State(st.t, st.s, st.y[None, :], st.dy, st.ddy)


class NoLabel(PointAttractor):
    name = "test_no_label"
    label = ""


class FallsShort(PointAttractor):
    """Heads for a point 80 % of the way to the goal (online goal changes are honest)."""

    name = "test_falls_short"

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        return super()._start(y0, y0 + 0.8 * (goal - y0), duration)


class HidesParameter(PointAttractor):
    """Keeps its constructor argument under another name: get_params() cannot read it back."""

    name = "test_hides_parameter"

    def __init__(self, stiffness: float = 100.0) -> None:
        super().__init__()
        self._k = stiffness


class MisreportsParameter(PointAttractor):
    """Stores a different value than it was given: the rebuilt variant behaves differently."""

    name = "test_misreports_parameter"

    def __init__(self, speed: float = 10.0) -> None:
        super().__init__()
        self.speed = speed + 1.0  # wrong: not the argument

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        st = super()._start(y0, goal, duration)
        self._w = self.speed / duration
        return st


class PhaseRunsAway(PointAttractor):
    """Reports a phase of 5 t / T: past 1 long before the commanded duration."""

    name = "test_phase_runs_away"

    def _state_now(self) -> State:
        st = super()._state_now()
        st.s = 5.0 * self._t * self._w / 10.0
        return st


class ReenablesWriting(PointAttractor):
    """Makes its demo writeable again and shifts the first sample."""

    name = "test_reenables_writing"

    def _fit(self, demo: Demo) -> None:
        demo.y.setflags(write=True)
        demo.y[0] += 0.1


class WritesThroughBase(PointAttractor):
    """Writes into the array its demo's view is a view of."""

    name = "test_writes_through_base"

    def _fit(self, demo: Demo) -> None:
        demo.dy.base[0] += 0.1


# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("name", variants.available())
def test_every_registered_variant_conforms(name: str) -> None:
    report = check_variant(name)
    assert [r.name for r in report] == check_names()
    assert report.passed, report.format()


def test_a_crude_but_honest_baseline_passes() -> None:
    report = check_variant(PointAttractor)
    assert report.passed, report.format()
    assert report["behaviour.via_points_met"].status == "skip"
    assert report["capabilities.via_points"].status == "pass"


@pytest.mark.parametrize(
    ("cls", "expected"),
    [
        (IgnoresDt, {"behaviour.dt_convergence"}),
        (LeaksState, {"behaviour.no_state_leak"}),
        (FakeViaPoints, {"behaviour.via_points_met"}),
        (AcceptsNaN, {"validation.start_inputs"}),
        (SilentGoal, {"capabilities.online_goal"}),
        (Noisy, {"behaviour.determinism", "behaviour.no_state_leak", "closed_loop.ignored"}),
        (NoLabel, {"interface.attributes"}),
        (FallsShort, {"behaviour.goal_reached"}),
        (HidesParameter, {"interface.constructor", "behaviour.params_round_trip"}),
        (MisreportsParameter, {"behaviour.params_round_trip"}),
        (PhaseRunsAway, {"interface.phase_range"}),
    ],
    ids=lambda x: x.__name__ if isinstance(x, type) else "",
)
def test_broken_variants_fail_exactly_the_right_checks(cls: type, expected: set[str]) -> None:
    report = check_variant(cls)
    assert not report.passed
    assert report.failed_names == expected, report.format()


def test_wrong_shapes_fail_the_interface_checks() -> None:
    report = check_variant(WrongShapes)
    assert {"interface.start", "interface.step"} <= report.failed_names
    assert "shape (1,), got (1, 1)" in report["interface.start"].message


def test_a_frozen_clock_fails_instead_of_hanging() -> None:
    report = check_variant(FrozenClock)
    assert {"interface.step", "interface.rollout", "behaviour.goal_reached"} <= report.failed_names
    assert "did not stop" in report["behaviour.goal_reached"].message


def test_report_formatting_and_raising() -> None:
    good, bad = check_variant("dmp"), check_variant(IgnoresDt)
    text = bad.format()
    for name in check_names():
        assert name in text
    assert "FAIL  behaviour.dt_convergence" in text
    assert text.splitlines()[-1] == "DOES NOT CONFORM: 21 checks passed, 1 failed, 5 not applicable"
    good.raise_for_failures()
    with pytest.raises(ConformanceError, match="dt_convergence"):
        bad.raise_for_failures()
    with pytest.raises(KeyError):
        good["no.such.check"]
    assert isinstance(good, CheckReport) and good.variant == "dmp"


def test_a_parameter_that_cannot_be_read_back_is_named() -> None:
    report = check_variant(HidesParameter)
    assert "'stiffness'" in report["behaviour.params_round_trip"].message
    assert "HidesParameter" in report["behaviour.params_round_trip"].message


def test_constructor_parameters_are_used() -> None:
    report = check_variant("dmp", params={"n_kernels": -3})
    assert "interface.constructor" in report.failed_names


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="unknown variant"):
        check_variant("no_such_variant")
    with pytest.raises(TypeError, match="Variant subclass"):
        check_variant(42)  # type: ignore[arg-type]


@pytest.mark.parametrize("n", [1, 2])
def test_synthetic_demo_is_smooth_point_to_point(n: int) -> None:
    d = synthetic_demo(n)
    assert d.n_dof == n
    np.testing.assert_allclose(d.dy[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.gradient(d.y, d.t, axis=0)[5:-5], d.dy[5:-5], atol=1e-3)
    with pytest.raises(ValueError, match="1 or 2 DoFs"):
        synthetic_demo(3)


def test_synthetic_pose_demo_has_unit_quaternions_and_exact_derivatives() -> None:
    d = synthetic_pose_demo()
    assert d.n_dof == 7
    np.testing.assert_allclose(np.linalg.norm(d.y[:, 3:], axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.gradient(d.y, d.t, axis=0)[5:-5], d.dy[5:-5], atol=1e-3)
    np.testing.assert_allclose(np.gradient(d.dy, d.t, axis=0)[5:-5], d.ddy[5:-5], atol=1e-2)
    np.testing.assert_allclose(d.dy[[0, -1]], 0.0, atol=1e-12)


class PoseAttractor(PointAttractor):
    """Claims orientation: it must be checked on 7-D poses (it treats them as vectors,
    and reports 6 rates as a pose variant does, dropping the quaternion's first)."""

    name = "test_pose_attractor"
    capabilities = frozenset({"online_goal", "orientation"})

    def _fit(self, demo: Demo) -> None:
        if demo.n_dof != 7:
            raise ValueError(f"pose demo must have 7 columns, got {demo.n_dof}")

    def _state_now(self) -> State:
        st = super()._state_now()
        return State(st.t, st.s, st.y, np.delete(st.dy, 3), np.delete(st.ddy, 3))


class PoseAttractorWithQuaternionRates(PointAttractor):
    """Claims orientation but reports 7 rates (the quaternion's derivative, not ω)."""

    name = "test_pose_attractor_q_rates"
    capabilities = frozenset({"online_goal", "orientation"})


def test_orientation_variants_are_checked_on_the_pose_demo() -> None:
    report = check_variant(PoseAttractor)
    assert report.passed, report.format()
    assert "7 DoFs" in report["interface.fit"].message


def test_a_pose_variant_reporting_quaternion_rates_fails_the_state_shape_check() -> None:
    result = check_variant(PoseAttractorWithQuaternionRates)["interface.start"]
    assert result.status == "fail" and "State.dy" in result.message and "(6,)" in result.message


@pytest.mark.parametrize(
    ("cls", "array"), [(ReenablesWriting, "Demo.y"), (WritesThroughBase, "Demo.dy")]
)
def test_a_variant_writing_into_its_demo_fails_naming_the_array(cls: type, array: str) -> None:
    report = check_variant(cls)
    result = report["interface.inputs_read_only"]
    assert result.status == "fail" and array in result.message, report.format()
    # fit() refuses it everywhere, not only in the check (nothing runs on a changed demo)
    demo = synthetic_demo(2)
    y, dy = demo.y.copy(), demo.dy.copy()
    with pytest.raises(RuntimeError, match=array.replace(".", r"\.")):
        cls().fit(demo)
    assert np.array_equal(demo.y, y) and np.array_equal(demo.dy, dy)


def test_a_phase_past_one_before_the_duration_is_named() -> None:
    message = check_variant(PhaseRunsAway)["interface.phase_range"].message
    assert "State.s = " in message and "max(1, t/T_f)" in message


# --------------------------------------------------------------------------- #
# capabilities computed per instance
# --------------------------------------------------------------------------- #
def test_a_phase_stopping_dmp_is_checked_with_its_measured_state_capability() -> None:
    """``dmp(phase_stopping=…)`` declares ``measured_state`` per instance: the check reads
    it from an instance, so the closed-loop check runs instead of being skipped."""
    plain = check_variant("dmp")
    assert "measured_state" not in plain.capabilities
    assert plain["closed_loop.used"].status == "skip"
    report = check_variant("dmp", params={"phase_stopping": 5.0})
    assert "measured_state" in report.capabilities
    assert report["closed_loop.used"].status == "pass", report.format()
    assert report.passed, report.format()


def test_per_instance_attributes_are_declared_on_the_class_and_computed_on_instances() -> None:
    cls = variants.get("dmp")
    assert cls.capabilities == frozenset({"online_goal"})  # what the registry lists
    assert cls(phase_stopping=2.0).capabilities == frozenset({"online_goal", "measured_state"})
    assert cls().capabilities == cls.capabilities
    assert "measured_state" in variants.create("dmp_pp", adapt_to_state=True).capabilities
    pose = variants.create("dmp_pose")
    ori = pose.orientation_variant
    assert ori.label == "DMP (orientation)" and type(ori).label == "orientation"
    assert ori.capabilities == frozenset({"online_goal", "orientation"})
    assert ori.stopping == pose.stopping == variants.get("dmp").stopping
