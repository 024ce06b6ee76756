"""Large steps, tiny durations, atomic steps and the smaller step items."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import Demo
from dmpbench.variants.core.dynamics import MAX_SUBSTEPS, euler_step_bound, euler_substeps
from dmpbench.variants.kinematic_limits.bounds import KinematicLimits

from dmpbench import variants

INTEGRATED = ("dmp", "dmp_rot", "dmp_bio_plus", "dmp_pp", "vmp")


def _run(v: variants.Variant, dt: float, n: int) -> float:
    peak = 0.0
    for _ in range(n):
        st = v.step(dt)
        assert np.all(np.isfinite(st.y)) and np.all(np.isfinite(st.dy))
        peak = max(peak, float(np.abs(st.y).max()))
    return peak


@pytest.mark.parametrize("name", INTEGRATED)
@pytest.mark.parametrize(("dt", "n"), [(0.2, 100), (10.0, 5)])
def test_large_steps_stay_finite_and_reach_the_goal(demo_vp: Demo, name: str, dt, n) -> None:
    v = variants.create(name).fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    assert _run(v, dt, n) < 1.0  # was 1e45 (DMP++ at 0.2 s), 3e6-2.5e9 at 10 s
    np.testing.assert_allclose(v.state.y, [0.9, 0.0], atol=1e-3)


@pytest.mark.parametrize("name", ("dmp", "dmp_rot", "dmp_bio_plus"))
def test_tiny_duration_stays_finite(demo_vp: Demo, name: str) -> None:
    v = variants.create(name).fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 0.01)
    assert _run(v, 0.004, 1000) < 1.0  # the classical family was NaN from step 329 on
    np.testing.assert_allclose(v.state.y, [0.9, 0.0], atol=1e-3)  # at rest on the goal
    np.testing.assert_allclose(v.state.dy, 0.0, atol=1e-9)


@pytest.mark.parametrize("name", ("vmp", "dmp_pp"))
def test_too_short_duration_for_the_canonical_system_is_refused(demo_vp: Demo, name) -> None:
    v = variants.create(name).fit(demo_vp)
    with pytest.raises(ValueError, match=r"use a duration >= 0.1525 s"):
        v.start([0.0, 0.0], [0.9, 0.0], 1e-3)  # VMP passed |y| = 6.6e4 (5e9 at 0.1 ms)
    v.start([0.0, 0.0], [0.9, 0.0], 0.16)
    assert _run(v, 0.004, 200) < 1.0


def test_step_bound_and_substeps() -> None:
    # K = 400, D = 2 sqrt(410): real eigenvalues, bound 1/|lambda_max| = 0.0427 tau
    assert euler_step_bound(400.0, 2 * np.sqrt(410.0), 1.0) == pytest.approx(0.042715, rel=1e-4)
    assert euler_step_bound(300.0, 0.0) == np.inf
    assert euler_substeps(0.004, 0.04) == 1
    assert euler_substeps(0.1, 0.04) == 3


def test_paper_dt_is_not_substepped(demo_vp: Demo) -> None:
    """At the paper's dt the step is one Euler step (bit-identical results)."""
    v = variants.create("dmp_pp").fit(demo_vp)
    assert v._h_max > 0.01
    c = variants.create("dmp").fit(demo_vp)
    c.start([0.0, 0.0], [0.9, 0.0], 1.0)
    assert c._h_max > 0.01


def test_mpc_rejects_dt_beyond_the_stable_range(demo_vp: Demo) -> None:
    v = variants.create("mpc_dmp_pp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    with pytest.raises(ValueError, match=r"stable range \(0, 0.01835\]"):
        v.step(0.2)


@pytest.mark.parametrize("bad", [{"velocity": (float("nan"), 1.0)}, {"slack": (np.nan, 1, 1)}])
def test_mpc_nan_limits_are_refused_at_construction(bad) -> None:
    with pytest.raises(ValueError, match="NaN"):
        variants.create("mpc_dmp_pp", limits=bad)
    with pytest.raises(ValueError, match="NaN"):
        KinematicLimits(np.full((3, 1), np.nan), np.ones((3, 1)), np.zeros((3, 1)))


# ------------------------------------------------------------------ atomic
def _reversing_dmp_pp(demo_vp: Demo) -> variants.Variant:
    v = variants.create("dmp_pp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    v.set_via_points("obstacle", [[0.4, 0.3]])
    for _ in range(1600):
        v.step(0.004)
    v.reverse()
    return v


def test_requests_while_reversing_are_refused_at_the_call(demo_vp: Demo) -> None:
    v = _reversing_dmp_pp(demo_vp)
    goal = v.goal
    with pytest.raises(RuntimeError, match="while reversing"):
        v.set_goal([0.5, 0.5])
    with pytest.raises(RuntimeError, match="while reversing"):
        v.clear_via_points("obstacle")
    with pytest.raises(RuntimeError, match="while reversing"):
        v.set_via_points("other", [[0.1, 0.1]])
    v.step(0.004)  # nothing pending: the reverse motion goes on
    np.testing.assert_array_equal(v.goal, goal)
    assert v.via_point_groups == ("obstacle",)


def test_reverse_with_pending_changes_is_refused(demo_vp: Demo) -> None:
    v = variants.create("dmp_pp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    v.step(0.004)
    v.set_goal([0.8, 0.1])
    with pytest.raises(RuntimeError, match="pending"):
        v.reverse()
    v.step(0.004)
    v.reverse()


class _Failing(variants.Variant):
    name = "failing"
    capabilities = frozenset({"online_goal", "via_points"})

    def _fit(self, demo: Demo) -> None:
        pass

    def _start(self, y0, goal, duration):
        return variants.State(0.0, 0.0, y0, np.zeros_like(y0), np.zeros_like(y0))

    def _step(self, dt, changes):
        raise RuntimeError("hook failed")


def test_a_failing_step_commits_no_change(demo_vp: Demo) -> None:
    v = _Failing().fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 1.0)
    v._active_groups = {"a"}
    v.set_goal([0.5, 0.5])
    v.clear_via_points("a")
    v.set_via_points("b", [[0.1, 0.1]])
    with pytest.raises(RuntimeError, match="hook failed"):
        v.step(0.01)
    np.testing.assert_array_equal(v.goal, [0.9, 0.0])
    assert v.via_point_groups == ("a",)


# ------------------------------------------------------------------ smaller
def test_empty_via_points_for_an_unknown_group_is_a_no_op(demo_vp: Demo) -> None:
    v = variants.create("dmp_pp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    v.set_via_points("nothing", [])
    v.step(0.004)
    assert v.via_point_groups == ()
    with pytest.raises(KeyError):
        v.clear_via_points("nothing")


def test_refit_forgets_the_previous_execution(demo_vp: Demo) -> None:
    v = variants.create("dmp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    t = np.linspace(0.0, 1.0, 101)
    v.fit(Demo(t, np.column_stack([t, t, t])))
    with pytest.raises(RuntimeError, match="start"):
        _ = v.goal


def test_vmp_refuses_a_via_point_at_the_goal_phase(demo_vp: Demo) -> None:
    v = variants.create("vmp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    v.step(0.004)
    with pytest.raises(ValueError, match="min_gap"):
        v.set_via_points("end", [[0.5, 0.3]], phases=[1.0])
    assert v.via_point_groups == ()
    for _ in range(2000):
        st = v.step(0.004)
    np.testing.assert_allclose(st.y, [0.9, 0.0], atol=1e-3)


# --------------------------------------------------------------------------- #
# the longest step
# --------------------------------------------------------------------------- #
def _started(name: str, duration: float = 1.0) -> variants.Variant:
    from dmpbench.variants.checks.suite import synthetic_demo, synthetic_pose_demo

    v = variants.create(name)
    demo = synthetic_pose_demo() if "orientation" in v.capabilities else synthetic_demo(2)
    v.fit(demo)
    v.start(demo.y0, demo.goal, duration)
    return v


@pytest.mark.parametrize("name", variants.available())
@pytest.mark.parametrize("dt", [1e7, 1e18, 1e200])
def test_a_step_beyond_the_longest_is_refused(name: str, dt: float) -> None:
    # Before: dmp_pp step(1e18) returned |y| ~ 1e3-2e16 (the sub-step count overflowed),
    # dmp_pp_pose a NaN quaternion at 1e200, and step(1e7) ran for over a minute.
    v = _started(name)
    before = v.state
    with pytest.raises(ValueError, match=r"exceeds the longest step .* commanded durations"):
        v.step(dt)
    assert v.state is before  # nothing advanced


@pytest.mark.parametrize("name", variants.available())
def test_the_longest_step_is_bounded_in_durations_and_sub_steps(name: str) -> None:
    import time

    from dmpbench.variants.interface import MAX_STEP_DURATIONS

    v = _started(name, duration=1e5)  # long enough that the sub-step bound is the smaller
    assert 0 < v.max_step <= MAX_STEP_DURATIONS * 1e5
    h = getattr(v, "_h_max", None)
    if h is not None and name not in ("mpc_dmp_pp", "mpc_classical"):
        assert v.max_step <= MAX_SUBSTEPS * h * (1 + 1e-12)
    t0 = time.perf_counter()
    with pytest.raises(ValueError):
        v.step(np.nextafter(v.max_step, np.inf))
    try:
        v.step(v.max_step)
    except ValueError as exc:  # the MPC's plant refuses dt beyond its stable Euler step
        assert "stable range" in str(exc)
    assert time.perf_counter() - t0 < 5.0  # was 11 s at dt = 1e6 (DMP++), > 60 s at 1e7


@pytest.mark.parametrize("duration", [0.5, 6.0, 1e4])
def test_dmp_pp_at_its_longest_step_stays_finite(demo_vp: Demo, duration: float) -> None:
    v = variants.create("dmp_pp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], duration)
    st = v.step(v.max_step)
    assert np.all(np.isfinite(st.y)) and float(np.abs(st.y).max()) < 1.0


def test_substep_count_is_bounded_and_never_overflows() -> None:
    assert euler_substeps(MAX_SUBSTEPS * 0.04, 0.04) == MAX_SUBSTEPS
    for dt in (1e6, 1e18, 1e300, float("inf")):
        with pytest.raises(ValueError, match="sub-steps"):
            euler_substeps(dt, 0.04)


@pytest.mark.parametrize("name", ["dmp", "dmp_pp"])
def test_the_compiled_sub_stepping_refuses_what_the_base_class_refuses(
    demo_vp: Demo, name: str
) -> None:
    # The hook called directly (no Variant.step in front): the compiled count still holds.
    v = variants.create(name).fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 1e6)
    with pytest.raises(ValueError, match="MAX_SUBSTEPS"):
        v._step(1e18, variants.Changes())


def test_the_longest_step_follows_a_reverse_motions_duration(demo_vp: Demo) -> None:
    """After ``reverse(duration)`` the bound is that duration's, not the forward one's."""
    v = variants.create("dmp_pp").fit(demo_vp)
    v.start(demo_vp.y0, demo_vp.goal, 20.0)
    for _ in range(5):
        v.step(0.01)
    forward = v.max_step
    v.reverse(0.5)
    assert v.max_step <= 10 * 0.5 < forward
    with pytest.raises(ValueError):
        v.step(6.0)
