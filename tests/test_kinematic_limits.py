"""Kinematic limits through the MPC (paper Sec. 4.4, Fig. 6).

See docs/method.md §7 and docs/method-scenarios.md §4.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.scenarios import demos
from dmpbench.scenarios import kinematic_limits as fig6
from dmpbench.scenarios.scenario import get
from dmpbench.variants.checks.suite import synthetic_demo
from dmpbench.variants.kinematic_limits.variants import (
    KinematicLimits,
    MPCFailure,
    MPCSettings,
    horizon_grid,
)

from dmpbench import metrics, variants


@pytest.fixture(scope="module")
def cells():
    sc = get("kinematic_limits")
    return {v: run_cell(sc, v) for v in ("mpc_dmp_pp", "mpc_classical")}


def _within(x: np.ndarray, lo: float, hi: float, tol: float = 0.0) -> bool:
    return bool(np.all(x >= lo - tol) and np.all(x <= hi + tol))


def test_scenario_is_fig6_and_only_limit_variants_apply():
    sc = get("kinematic_limits")
    demo = sc.load_demo()
    assert sc.goal[0] == pytest.approx(demo.goal[0] + 0.3)
    assert sc.dt == 0.002 and "kinematic_limits" in sc.capabilities
    assert "kinematic_limits" in sc.extras["suites"] or "paper" in sc.extras["suites"]
    assert run_cell(sc, "dmp_pp").status == "not_applicable"


def test_dmp_pp_stays_within_hard_limits_passes_via_points_and_reaches_goal(cells):
    cell = cells["mpc_dmp_pp"]
    assert cell.status == "ok", cell.note
    tr, lim = cell.trajectory, KinematicLimits.from_spec(fig6.LIMITS, 1)
    for o, x in enumerate((tr.y, tr.dy, tr.ddy)):
        assert _within(x, lim.hard_lower[o, 0], lim.hard_upper[o, 0]), f"order {o}"
    T = cell.info["duration"]
    for s_v, y_v in fig6.VIA_POINTS:
        k = int(np.argmin(np.abs(tr.t - s_v * T)))
        assert abs(tr.y[k, 0] - y_v) <= 1e-3  # phase error at t_v
    assert abs(tr.y[-1, 0] - cell.scenario.goal[0]) < 1e-3
    assert cell.info["converged"]


@pytest.mark.parametrize("name", ["mpc_dmp_pp", "mpc_classical"])
def test_plant_stays_within_the_hard_limits_and_says_so(cells, name):
    """M14: ``V_hard = 0`` for a feasible MPC run -- for the plant's state, both references."""
    cell = cells[name]
    assert cell.status == "ok" and cell.info["solver_failures"] == 0
    tr, lim = cell.trajectory, KinematicLimits.from_spec(fig6.LIMITS, 1)
    for o, x in enumerate((tr.y, tr.dy, tr.ddy)):
        assert _within(x, lim.hard_lower[o, 0], lim.hard_upper[o, 0]), f"{name}, order {o}"
    hard = metrics.get("limit_violation_hard").fn(cell)  # executed positions' and commanded
    assert hard == {
        f"{kind}{order}": 0.0
        for kind in ("", "commanded.")
        for order in ("pos", "vel", "acc", "max")
    }
    assert cell.info["hard_limit_breaches"] == {"pos": 0, "vel": 0, "acc": 0, "any": 0}
    slack = metrics.get("max_slack").fn(cell)
    for o, key in enumerate(("pos", "vel", "acc")):
        assert slack[key] <= lim.slack[o, 0] + MPCSettings().slack_violation_tol


def test_classical_scaling_uses_the_acceleration_slack_up_to_the_hard_limit(cells):
    """The classical reference asks for more than the soft limit: the MPC pays slack, not V_hard."""
    cell = cells["mpc_classical"]
    peak = float(np.abs(cell.trajectory.ddy).max())
    assert 0.8 + 0.1 < peak <= 1.0  # beyond the soft 0.8, within the hard 1.0
    assert metrics.get("max_slack").fn(cell)["acc"] > 0.1


def test_spec_rows_alone_let_the_executed_acceleration_escape_and_it_is_counted():
    """Without limits at the executed point (deviation 5) the plant breaks the hard box.

    The QP stays feasible (k = 0 pinned and relaxed, k = 1 0.1 s ahead within the
    limits), so only the breach counter and ``V_hard`` reveal it.
    """
    demo = demos.load("demo_data3")
    v = variants.create("mpc_classical", limits=fig6.LIMITS, limit_executed_point=False)
    v.fit(demo)
    v.start(demo.y0, demo.goal + 0.3, demo.duration)
    v.set_via_points(
        "via", np.array([[y] for _, y in fig6.VIA_POINTS]), [s for s, _ in fig6.VIA_POINTS]
    )
    ddy = np.array([v.step(fig6.DT).ddy[0] for _ in range(600)])  # the first 1.2 s
    assert v.info["solver_failures"] == 0
    assert np.abs(ddy).max() > 2.0  # hard limit 1 m/s²
    lim = KinematicLimits.from_spec(fig6.LIMITS, 1)
    outside = int(np.sum((ddy < lim.hard_lower[2, 0]) | (ddy > lim.hard_upper[2, 0])))
    breaches = v.info["hard_limit_breaches"]
    assert breaches["acc"] == breaches["any"] == outside > 0
    assert breaches["pos"] == breaches["vel"] == 0


def test_integrated_violation_on_fig6(cells):
    dmp, cls = cells["mpc_dmp_pp"], cells["mpc_classical"]
    f = metrics.get("limit_violation_integrated").fn
    i_dmp, i_cls = f(dmp), f(cls)
    assert i_cls["acc"] > i_dmp["acc"] > 0.0
    for cell, integ in ((dmp, i_dmp), (cls, i_cls)):
        soft = metrics.get("limit_violation_soft").fn(cell)
        frac = metrics.get("time_outside_soft_limits").fn(cell)
        span = cell.trajectory.t[-1] - cell.trajectory.t[0]
        for key in ("pos", "vel", "acc"):
            # I_o <= V_o * (time outside) and I_o > 0 exactly when the run leaves the box
            assert integ[key] <= soft[key] * (frac[key] * span + 2 * fig6.DT) + 1e-12
            assert (integ[key] > 0) == (frac[key] > 0), key


def test_classical_scaling_saturates_outside_the_soft_limits(cells):
    """Paper Sec. 4.4: the classical reference violates the limits considerably -> saturation."""
    demo = demos.load("demo_data3")
    ref = variants.create("mpc_classical", limits=fig6.LIMITS).fit(demo)
    ref.start(demo.y0, demo.goal + 0.3, demo.duration)
    s = np.linspace(0.0, 1.0, 501)
    pos, vel = ref.reference_generator.reference(s, np.full(s.size, 1.0 / demo.duration))
    assert pos.max() > 2 * 0.72 and np.abs(vel).max() > 2 * 0.55  # twice the hard limits
    dmp, cls = cells["mpc_dmp_pp"], cells["mpc_classical"]
    assert cls.status == "ok", cls.note
    f_cls = metrics.get("time_outside_soft_limits").fn(cls)
    f_dmp = metrics.get("time_outside_soft_limits").fn(dmp)
    assert f_cls["acc"] > 0.3  # acceleration-limited: rides the slack band most of the way
    assert f_cls["any"] > 2 * f_dmp["any"]
    v_cls = metrics.get("limit_violation_soft").fn(cls)
    v_dmp = metrics.get("limit_violation_soft").fn(dmp)
    assert v_cls["acc"] > v_dmp["acc"]


@pytest.mark.parametrize("name", ["mpc_dmp_pp", "mpc_classical"])
def test_limit_metrics_are_consistent(cells, name):
    cell = cells[name]
    hard = metrics.get("limit_violation_hard").fn(cell)
    soft = metrics.get("limit_violation_soft").fn(cell)
    assert hard["max"] == 0.0
    assert soft["max"] == max(soft["pos"], soft["vel"], soft["acc"]) >= hard["max"]


def test_infeasible_limits_raise_a_clear_error_and_the_runner_records_it():
    demo = demos.load("demo_data3")
    goal = demo.goal + 0.3
    v = variants.create("mpc_dmp_pp", limits={"position": (-0.1, 0.3)})
    v.fit(demo)
    with pytest.raises(ValueError, match="outside the hard position limits"):
        v.start(demo.y0, goal, demo.duration)
    # too slow to reach the goal in T_f: the QP becomes infeasible on the way
    slow = {"velocity": (-0.05, 0.05), "slack": (0.0, 0.0, 0.0)}
    v = variants.create("mpc_classical", limits=slow)
    v.fit(demo)
    v.start(demo.y0, goal, demo.duration)
    with pytest.raises(MPCFailure, match="infeasible"):
        for _ in range(int(demo.duration / 0.002)):
            v.step(0.002)
    assert v.info["solver_failures"] == 1
    cell = run_cell(get("kinematic_limits"), "mpc_classical", extra_params={"limits": slow})
    assert cell.status == "failed" and "MPCFailure" in cell.note


def test_qp_is_built_once_and_warm_started():
    demo = demos.load("demo_data3")
    v = variants.create("mpc_classical", limits=fig6.LIMITS)
    v.fit(demo)
    v.start(demo.y0, demo.goal + 0.3, demo.duration)
    v.step(0.002)
    solver = v.mpc._solver
    for _ in range(20):
        v.step(0.002)
    assert v.mpc._solver is solver
    assert v.info["solver_failures"] == 0 and sum(v.info["solver_statuses"].values()) == 21


def test_warm_start_needs_fewer_iterations_than_a_cold_solve():
    """Each cycle starts OSQP from the previous cycle's primal/dual solution."""
    demo = demos.load("demo_data3")
    v = variants.create("mpc_dmp_pp", limits=fig6.LIMITS)
    v.fit(demo)
    v.start(demo.y0, demo.goal + 0.3, demo.duration)
    for _ in range(300):
        v.step(0.002)
    warm = v._iterations[-1]
    solver = v.mpc._solver
    solver.warm_start(x=np.zeros(v.mpc.nx), y=np.zeros(v.mpc.m))  # the same QP, cold
    cold = solver.solve(raise_error=False).info.iter
    assert warm < cold, (warm, cold)
    assert v.info["solver_iterations_median"] < cold


class _MinimumJerkLine:
    """A third reference generator: the straight min-jerk line y0 -> g (via-points ignored)."""

    def fit(self, demo) -> None:
        return None

    def start(self, y0, goal, duration) -> None:
        self.y0, self.goal = np.asarray(y0, float), np.asarray(goal, float)

    def set_goal(self, goal) -> None:
        self.goal = np.asarray(goal, float)

    def add_via_point(self, key, s, y) -> None:
        return None

    def remove_via_point(self, key) -> None:
        return None

    def update(self, dt) -> None:
        return None

    def reference(self, s, sdot):
        u = np.clip(np.asarray(s, float), 0.0, 1.0)[:, None]
        sigma = u**3 * (10 - 15 * u + 6 * u**2)
        dsigma = 30 * u**2 * (1 - u) ** 2 * np.asarray(sdot, float)[:, None]
        return self.y0 + sigma * (self.goal - self.y0), dsigma * (self.goal - self.y0)


def test_any_reference_generator_runs_under_the_limits():
    from dmpbench.variants.kinematic_limits.variants import LimitedVariant

    class MPCLine(LimitedVariant):
        name = "mpc_line_test"
        label = "min-jerk line + MPC"

        def make_reference(self, params):
            return _MinimumJerkLine()

    demo = demos.load("demo_data3")
    v = MPCLine(limits=fig6.LIMITS).fit(demo)
    goal = demo.goal + 0.3
    tr = v.rollout(demo.y0, goal, demo.duration, 0.002)
    lim = KinematicLimits.from_spec(fig6.LIMITS, 1)
    for o, x in enumerate((tr.y, tr.dy, tr.ddy)):
        assert np.all(x >= lim.hard_lower[o] - 1e-9) and np.all(x <= lim.hard_upper[o] + 1e-9)
    assert abs(tr.y[-1, 0] - goal[0]) < 1e-3
    assert v.info["solver_failures"] == 0
    assert v.info["hard_limit_breaches"]["any"] == 0
    assert "mpc_line_test" not in variants.available()  # a local class, not registered


def test_limits_validation():
    with pytest.raises(ValueError, match="unknown limit keys"):
        KinematicLimits.from_spec({"jerk": (-1, 1)}, 1)
    with pytest.raises(ValueError, match="exceeds"):
        KinematicLimits.from_spec({"position": (1.0, 0.0)}, 1)
    with pytest.raises(ValueError, match="slack"):
        KinematicLimits.from_spec({"slack": (-1.0, 0.0, 0.0)}, 1)
    with pytest.raises(ValueError, match="on_failure"):
        variants.create("mpc_dmp_pp", on_failure="ignore")
    lim = KinematicLimits.from_spec(fig6.LIMITS, 1)
    np.testing.assert_allclose(lim.hard_upper[:, 0], [0.72, 0.55, 1.0])


# --------------------------------------------------------------------------- #
# short motions (the conformance suite's regime): see variants/kinematic_limits/variants.py
# --------------------------------------------------------------------------- #
def short_task(n_dof: int = 2):
    demo = synthetic_demo(n_dof)
    y0 = demo.y0 + 0.1
    goal = demo.goal + np.array([0.5, 0.3])[:n_dof]
    return demo, y0, goal


def _run(name: str, dt: float, duration: float, **params):
    demo, y0, goal = short_task()
    v = variants.create(name, **params).fit(demo)
    return v, v.rollout(y0, goal, duration, dt), goal


def test_horizon_grid_resolves_the_kernels_and_keeps_the_spec_grid_for_fig6():
    cfg = MPCSettings()
    assert horizon_grid(cfg, 1 / 5.0) == (10, 0.1, 1.0)  # Fig. 6: 10-point grid unchanged
    dc = 1.0 / (cfg.n_kernels - 1)
    for T in (0.6, 1.0, 2.0):
        H, h, c = horizon_grid(cfg, 1.0 / T)
        assert (H - 1) * h == pytest.approx(0.9)  # same 0.9-s window
        assert h / T <= dc < 0.9 / T / (H - 2)  # the coarsest grid that resolves Δc
        assert c == pytest.approx(h / 0.1)
    assert horizon_grid(MPCSettings(resolve_kernels=False), 1.0) == (10, 0.1, 1.0)
    with pytest.raises(ValueError, match="horizon"):
        MPCSettings(horizon=1)


def test_short_motion_converges_with_dt_and_reaches_the_goal():
    _, coarse, goal = _run("mpc_dmp_pp", 0.01, 1.0)
    v, fine, _ = _run("mpc_dmp_pp", 0.005, 1.0)
    assert v.info["horizon_points"] == 28 and v.info["solver_failures"] == 0
    yf = np.column_stack([np.interp(coarse.t, fine.t, fine.y[:, k]) for k in range(2)])
    scale = np.linalg.norm(goal - coarse.y[0])
    keep = coarse.t <= min(coarse.t[-1], fine.t[-1])
    assert np.abs(coarse.y[keep] - yf[keep]).max() < 0.01 * scale
    assert np.linalg.norm(fine.y[-1] - goal) < 1e-3


def test_sampling_the_spec_grid_on_a_short_motion_is_ill_posed():
    """Without ``resolve_kernels`` the 1-s rollout does not converge as dt is halved."""
    rolls = [
        _run("mpc_dmp_pp", dt, 1.0, resolve_kernels=False, on_failure="record")[1]
        for dt in (0.005, 0.0025)
    ]
    a, b = rolls
    yb = np.column_stack([np.interp(a.t, b.t, b.y[:, k]) for k in range(2)])
    keep = a.t <= min(a.t[-1], b.t[-1])
    assert np.abs(a.y[keep] - yb[keep]).max() > 0.03


def test_final_state_box_is_released_at_the_end_instead_of_failing():
    # 0.6 s at dt = 7 ms: the last cycle before s = 1 is at s = 0.9917
    v, tr, goal = _run("mpc_classical", 0.007, 0.6)
    assert v.info["solver_failures"] == 0
    tail = tr.s >= 1.0
    err = np.linalg.norm(tr.y - goal, axis=1)
    assert tail.sum() > 10 and err[-1] < 0.5 * err[tail][0]  # the tail converges to g
    # only cycles with s < 1 are solved; the tail (s >= 1) is commanded the final state
    assert sum(v.info["solver_statuses"].values()) == int(np.sum(tr.s[:-1] < 1.0))
    with pytest.raises(MPCFailure):
        _run("mpc_classical", 0.007, 0.6, release_boxes=False)


def test_via_point_box_is_released_inside_the_control_period():
    demo, y0, goal = short_task()
    via = 0.5 * (y0 + goal) + 0.2 * np.linalg.norm(goal - y0)
    for release in (True, False):
        v = variants.create("mpc_classical", release_boxes=release).fit(demo)
        v.start(y0, goal, 2.0)

        def run(v=v):
            for k in range(300):
                if k == 20:
                    v.set_goal(demo.goal + np.array([-0.2, 0.4]))
                if k == 30:
                    v.set_via_points("p", via[None, :])
                v.step(0.01)

        if release:
            run()
            assert v.info["solver_failures"] == 0
        else:  # s_v coincides with a cycle: the via box contradicts the pinned state
            with pytest.raises(MPCFailure, match=r"s = 0\.625"):
                run()
