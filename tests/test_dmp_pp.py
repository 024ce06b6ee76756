"""DMP++ against the paper: constraints, recursion = batch, Fig. 1, continuity, reverse."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import Demo, Trajectory
from dmpbench.variants.core.rls import batch_solution

from dmpbench import variants
from tests._demo_shapes import distance_to_polyline, time_normalized_rmse


def overscaling(traj: Trajectory, demo: Demo) -> float:
    """M4: max ||y - y0|| / max ||y_d - y_d0||."""
    num = np.max(np.linalg.norm(traj.y - traj.y[0], axis=1))
    return float(num / np.max(np.linalg.norm(demo.y - demo.y[0], axis=1)))


def residual_correlation(traj: Trajectory, demo: Demo, goal: float, q: int = 500) -> float:
    """M5 alternative: correlation of the residuals about the start-goal line (1 DoF)."""
    u = np.linspace(0.0, 1.0, q)
    T = traj.t[-1]
    y = np.interp(u, traj.t / T, traj.y[:, 0])
    yd = np.interp(u, demo.phase, demo.y[:, 0])
    r = y - (y[0] + u * (goal - y[0]))
    rd = yd - (yd[0] + u * (demo.y[-1, 0] - yd[0]))
    return float(np.corrcoef(r, rd)[0, 1])


# --------------------------------------------------------------- constraints
def test_reference_meets_initial_and_final_state_after_start(demo_3d: Demo) -> None:
    v = variants.create("dmp_pp").fit(demo_3d)
    y0 = demo_3d.y0 + [0.05, -0.02, 0.0]
    g = demo_3d.goal + [0.1, 0.1, 0.0]
    v.start(y0, g, demo_3d.duration)
    pos, vel, acc = v.reference(np.array([0.0, 1.0]))
    np.testing.assert_allclose(pos[0], y0, atol=1e-4)
    np.testing.assert_allclose(pos[1], g, atol=1e-4)
    assert np.abs(vel).max() < 1e-4 and np.abs(acc).max() < 1e-4


def test_active_via_point_is_met_at_its_phase(demo_vp: Demo) -> None:
    v = variants.create("dmp_pp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    v.set_via_points("obstacle", [[0.4, 0.4], [0.6, 0.4]])
    v.set_via_points("fixed", [[0.7, 0.3]], phases=[0.75])
    v.step(0.004)
    phases = v.via_point_phases
    assert 0 < phases["obstacle"][0] <= phases["obstacle"][1] <= 1
    assert phases["fixed"][0] == 0.75
    pos, _, _ = v.reference(phases["obstacle"])
    np.testing.assert_allclose(pos, [[0.4, 0.4], [0.6, 0.4]], atol=1e-3)
    np.testing.assert_allclose(v.reference(0.75)[0], [0.7, 0.3], atol=1e-3)


def _dynamic_run(v: variants.DMPPlusPlus, steps: int, check_every: int | None = None):
    """Fig. 3-like run with goal changes and via-point groups added, moved, removed."""
    dt = 0.004
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    v.set_via_points("obstacle", [[0.4, 0.4], [0.6, 0.4]])
    v.set_via_points("target", [[0.9, 0.24], [0.9, 0.12]])
    errors = []
    for k in range(steps):
        if k == 60:
            v.set_via_points("obstacle", [[0.55, 0.6], [0.75, 0.6]])
        if k == 120:
            v.set_goal([1.15, 0.1])
            v.set_via_points("target", [[1.15, 0.34], [1.15, 0.22]])
        if k == 150:
            v.clear_via_points("obstacle")
        if 160 <= k < 170:
            v.set_goal([1.15 + 0.002 * (k - 160), 0.1])
        v.step(dt)
        if check_every and k % check_every == check_every - 1:
            H, Z, r = v.active_constraints()
            Wb = batch_solution(v.W0_, v.P0_, H, Z, r)
            errors.append(np.abs(Wb - v.weights).max() / np.abs(v.weights).max())
    return errors


def test_recursive_weights_equal_batch_solution(demo_vp: Demo) -> None:
    """Theorem 2 form: the recursion equals the one-shot solution of all active constraints."""
    v = variants.create("dmp_pp", record_constraints=True).fit(demo_vp)
    errors = _dynamic_run(v, 200, check_every=40)
    assert len(errors) == 5
    assert max(errors) < 1e-6


# ------------------------------------------------------------- reproduction
@pytest.mark.parametrize("name", ["dmp", "dmp_pp"])
@pytest.mark.parametrize("demo_name", ["demo_1d", "demo_close", "demo_3d", "demo_vp"])
def test_reproduces_demo_at_its_own_endpoints(name: str, demo_name: str, request) -> None:
    demo = request.getfixturevalue(demo_name)
    # the coarse 6 s vp demo needs finer kernels for DMP++ (next test); 25 elsewhere
    params = {"n_kernels": 60} if (name, demo_name) == ("dmp_pp", "demo_vp") else {}
    v = variants.create(name, **params).fit(demo)
    traj = v.rollout(demo.y0, demo.goal, demo.duration, 0.005)
    assert np.all(time_normalized_rmse(traj, demo, demo.duration) <= 0.01)  # of the range


def test_vp_demo_at_25_kernels_is_limited_by_the_rest_constraints(demo_vp: Demo) -> None:
    """Why DMP++ needs more kernels on the vp demo (measured, not a tuning).

    The 25-kernel LS fit itself reproduces the demo to < 0.05 % of the range, but
    its accelerations at s = 0 and s = 1 are 6-14 % of the demo's peak.  The init
    batch (docs/method.md §5.8) imposes zero velocity and acceleration at both ends, and
    under the acceleration metric P0 (§5.6) the cheapest correction is a smooth,
    global one: RMSE 0.9 % / 2.6 %.  With 60 kernels the correction stays local.
    """
    from dmpbench.variants.core.gmp import GMP

    u = (demo_vp.t - demo_vp.t[0]) / demo_vp.duration
    fit = GMP.fit(demo_vp, n_kernels=25, width=1.5)
    fit_rmse = np.sqrt(np.mean((fit.position(u) - demo_vp.y) ** 2, axis=0)) / np.ptp(demo_vp.y, 0)
    assert np.all(fit_rmse < 5e-4)
    end_acc = np.abs(fit.evaluate(np.array([0.0, 1.0]), 1 / demo_vp.duration, 0.0)[2])
    assert end_acc.max(axis=0).min() > 0.05 * np.abs(demo_vp.ddy).max(axis=0).min()
    rmse = {}
    for n in (25, 60):
        v = variants.create("dmp_pp", n_kernels=n).fit(demo_vp)
        traj = v.rollout(demo_vp.y0, demo_vp.goal, demo_vp.duration, 0.005)
        rmse[n] = time_normalized_rmse(traj, demo_vp, demo_vp.duration)
    assert 0.01 < rmse[25].max() < 0.03
    assert rmse[60].max() < 0.1 * rmse[25].max()


# -------------------------------------------------------------------- Fig. 1
def test_fig1a_close_endpoints(demo_close: Demo) -> None:
    g = demo_close.goal - 0.1
    dmp = (
        variants.create("dmp").fit(demo_close).rollout(demo_close.y0, g, demo_close.duration, 0.005)
    )
    pp = (
        variants.create("dmp_pp")
        .fit(demo_close)
        .rollout(demo_close.y0, g, demo_close.duration, 0.005)
    )
    assert overscaling(dmp, demo_close) > 500  # spec: K_s ≈ 1080, peak ≈ 310
    assert dmp.y.max() == pytest.approx(309.7, rel=0.02)
    assert 0.5 < overscaling(pp, demo_close) <= 1.2
    assert pp.y.max() == pytest.approx(0.2285, rel=0.02)
    assert abs(pp.y[-1, 0] - g[0]) < 1e-3
    assert residual_correlation(pp, demo_close, g[0]) > 0.9


def test_fig1b_goal_at_start(demo_1d: Demo) -> None:
    g = demo_1d.y0
    dmp = variants.create("dmp").fit(demo_1d).rollout(demo_1d.y0, g, demo_1d.duration, 0.005)
    pp = variants.create("dmp_pp").fit(demo_1d).rollout(demo_1d.y0, g, demo_1d.duration, 0.005)
    assert np.abs(dmp.y - g).max() == 0.0 and np.abs(dmp.dy).max() == 0.0  # no motion
    assert np.abs(pp.y - g).max() == pytest.approx(0.286, rel=0.03)  # hump that returns
    assert abs(pp.y[-1, 0] - g[0]) < 1e-3
    assert residual_correlation(pp, demo_1d, g[0]) > 0.9


def test_fig1c_mirroring(demo_1d: Demo) -> None:
    g = -demo_1d.goal
    dmp = variants.create("dmp").fit(demo_1d).rollout(demo_1d.y0, g, demo_1d.duration, 0.005)
    pp = variants.create("dmp_pp").fit(demo_1d).rollout(demo_1d.y0, g, demo_1d.duration, 0.005)
    assert dmp.y.min() == pytest.approx(-0.418, rel=0.02)  # mirrored
    assert residual_correlation(dmp, demo_1d, g[0]) < -0.9
    assert pp.y.max() == pytest.approx(0.162, rel=0.03)  # keeps the upward hump
    assert residual_correlation(pp, demo_1d, g[0]) > 0.85  # measured 0.92
    amplitude = np.ptp(pp.y[:, 0]) / np.ptp(demo_1d.y[:, 0])  # M4
    assert 0.5 < amplitude < 1.5
    assert abs(pp.y[-1, 0] - g[0]) < 1e-3


# ---------------------------------------------------------------- continuity
def _target_jump(name: str, demo: Demo, k_jump: int, dt: float) -> tuple[Trajectory, float]:
    """Roll out with the target moved by +0.3 at step ``k_jump``.

    Returns the trajectory and the largest acceleration step around the jump
    as a multiple of the run's typical (median non-zero) acceleration step.
    """
    v = variants.create(name).fit(demo)
    states = [v.start(demo.y0, demo.goal, demo.duration)]
    for k in range(700):
        if k == k_jump:
            v.set_goal(demo.goal + 0.3)
        states.append(v.step(dt))
    traj = Trajectory.from_states(states)
    dddy = np.abs(np.diff(traj.ddy[:, 0]))
    typical = np.median(dddy[dddy > 0])
    return traj, float(dddy[k_jump - 3 : k_jump + 3].max() / typical)


def test_abrupt_target_jump_keeps_state_continuous(demo_1d: Demo) -> None:
    dt, k_jump = 0.005, 250
    traj, jump = _target_jump("dmp_pp", demo_1d, k_jump, dt)
    assert jump < 3.0  # measured 0.93: no visible step in acceleration
    _, classical_jump = _target_jump("dmp", demo_1d, k_jump, dt)
    assert classical_jump > 100.0  # the classical DMP's acceleration steps (measured ~1600x)
    # velocity and position follow the (bounded) acceleration: no steps either
    assert np.abs(np.diff(traj.dy[:, 0])).max() <= np.abs(traj.ddy[:, 0]).max() * dt * 1.01
    assert abs(traj.y[-1, 0] - (demo_1d.goal[0] + 0.3)) < 1e-3


# ------------------------------------------------------------------- reverse
def test_reverse_retraces_forward_path(demo_vp: Demo) -> None:
    dt = 0.004
    v = variants.create("dmp_pp").fit(demo_vp)
    fwd = [v.start([0.0, 0.0], [0.9, 0.0], 6.0)]
    v.set_via_points("obstacle", [[0.4, 0.4], [0.6, 0.4]])
    for k in range(1600):
        if k == 700:
            v.set_goal([1.0, 0.1])
        fwd.append(v.step(dt))
    rev = [v.reverse()]
    for _ in range(1700):
        rev.append(v.step(dt))
    fwd_y = np.array([s.y for s in fwd])
    rev_y = np.array([s.y for s in rev])
    # every reverse sample lies on the forward path, and it ends at the start
    assert distance_to_polyline(rev_y, fwd_y).max() < 1e-3
    assert np.linalg.norm(rev_y[-1] - fwd_y[0]) < 1e-3


# ------------------------------------------------------------------- options
def test_warm_start_reuses_adapted_weights(demo_vp: Demo) -> None:
    v = variants.create("dmp_pp", warm_start=True).fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    v.set_via_points("obstacle", [[0.5, 0.5]])
    for _ in range(10):
        v.step(0.004)
    adapted = v.weights
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    assert np.abs(v.weights - v.W0_).max() > 1e-3
    cold = variants.create("dmp_pp").fit(demo_vp)
    cold.start([0.0, 0.0], [0.9, 0.0], 6.0)
    assert np.abs(cold.weights - v.W0_).max() < np.abs(adapted - v.W0_).max()


def test_position_metric_and_paper_tolerances_meet_constraints(demo_1d: Demo) -> None:
    for params in ({"metric": "position"}, {"tolerances": "paper"}):
        v = variants.create("dmp_pp", **params).fit(demo_1d)
        traj = v.rollout(demo_1d.y0, demo_1d.goal + 0.2, demo_1d.duration, 0.005)
        assert abs(traj.y[-1, 0] - demo_1d.goal[0] - 0.2) < 1e-3


def test_constraint_residuals_scale_with_epsilon(demo_3d: Demo) -> None:
    """Remark 3/4: ε relaxes the constraints; tighter ε gives smaller end-velocity residuals."""
    g = demo_3d.goal + [-0.5, 0.6, 0.0]
    residual = []
    for eps_v in (1e-7, 1e-9):
        tol = variants.Tolerances(
            (1e-10, eps_v, eps_v), (1e-10, eps_v, eps_v), (1e-7, 1e-7, 1e-6), 1e-8
        )
        v = variants.create("dmp_pp", tolerances=tol).fit(demo_3d)
        v.start(demo_3d.y0, g, demo_3d.duration)
        residual.append(np.abs(v.reference(np.array([0.0, 1.0]))[1]).max())
    assert residual[1] < 0.1 * residual[0]
    assert residual[0] < 1e-3


def test_adapt_to_measured_state(demo_1d: Demo) -> None:
    """A persistent offset of the measured robot state pulls the reference towards it."""
    offsets = []
    for adapt in (False, True):
        v = variants.create("dmp_pp", adapt_to_state=adapt).fit(demo_1d)
        v.start(demo_1d.y0, demo_1d.goal, demo_1d.duration)
        for k in range(200):
            if adapt and k >= 100:
                v.set_measured_state(v.state.y + 0.01, v.state.dy)
            st = v.step(0.005)
        offsets.append(float(v.reference(st.s)[0][0] - st.y[0]))
    assert abs(offsets[0]) < 5e-4  # plain tracking lag of eq. (1)
    assert offsets[0] + 2e-3 < offsets[1] < 0.01
    with pytest.raises(RuntimeError, match="adapt_to_state=True"):
        variants.create("dmp_pp").fit(demo_1d).set_measured_state([0.0], [0.0])


def test_reference_execution_matches_single_batch(demo_3d: Demo) -> None:
    """Fig. 2 mode: one init batch, reference output at s = t/T_f, exact at the end."""
    v = variants.create("dmp_pp", execution="reference").fit(demo_3d)
    g = demo_3d.goal + [-0.5, 0.6, 0.0]
    traj = v.rollout(
        demo_3d.y0, g, demo_3d.duration, 0.005, stopping=variants.StoppingRule(fixed_duration=True)
    )
    assert np.linalg.norm(traj.y[-1] - g) < 1e-6
    z = traj.y[:, 2]
    # case (a) of docs/method-scenarios.md §2: the demo's z-max (+0.2029) is kept
    assert z.max() == pytest.approx(0.2028, abs=2e-3)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"execution": "offline"}, "execution must be"),
        ({"tolerances": "tight"}, "unknown tolerances"),
        ({"metric": "jerk"}, "unknown DMP\\+\\+ metric"),
        ({"stiffness": -1.0}, "stiffness must be > 0"),
        ({"scaling": "weird"}, "unknown scaling"),
        ({"n_kernels": 1}, "n_kernels must be an integer >= 2"),
    ],
)
def test_bad_hyper_parameters(params: dict, message: str, demo_1d: Demo) -> None:
    with pytest.raises(ValueError, match=message):
        variants.create("dmp_pp", **params).fit(demo_1d)


# ------------------------------------------------- order of pending changes
def test_pending_changes_apply_removed_then_cycle_then_added(demo_vp: Demo) -> None:
    """docs/method.md §5.10 order: remove the old group, update with the new target, then search and
    add the new group against the updated reference (Fig. 3's target move)."""
    import copy

    v = variants.create("dmp_pp").fit(demo_vp)
    v.start(np.zeros(2), demo_vp.goal, demo_vp.duration)
    v.set_via_points("target", demo_vp.goal + np.array([[0.0, 0.24], [0.0, 0.12]]))
    for _ in range(300):
        v.step(0.004)
    new_goal = demo_vp.goal + np.array([0.3, 0.1])
    new_points = new_goal + np.array([[0.0, 0.24], [0.0, 0.12]])

    # the same sequence by hand, on a copy, one building block at a time
    manual = copy.deepcopy(v)
    manual._remove_group("target")
    manual._cycle_update(new_goal)
    updated_reference = manual.reference(np.linspace(manual.state.s, 1.0, 200))[0]
    manual._add_group("target", new_points, None)

    # the wrong order: search against the reference that still has the old target
    stale = copy.deepcopy(v)
    stale._remove_group("target")
    stale._add_group("target", new_points, None)

    v.set_via_points("target", new_points)  # user order: via-points first, then the goal
    v.set_goal(new_goal)
    v.step(0.004)
    manual._advance(0.004)

    np.testing.assert_allclose(v.weights, manual.weights, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(v.via_point_phases["target"], manual.via_point_phases["target"])
    assert not np.array_equal(v.via_point_phases["target"], stale.via_point_phases["target"])
    assert np.abs(updated_reference[-1] - new_goal).max() < 1e-4  # searched on the new target
