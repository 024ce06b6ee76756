"""The compiled MPC cycle of the kinematic limits: its equations, packing and solver limits.

No step compiles; the QP data and plan match their equations (docs/method.md §7); inputs
of the wrong shape and limits OSQP cannot take are refused with our own errors.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.scenarios import kinematic_limits as fig6
from dmpbench.variants.kinematic_limits.variants import KinematicLimits

from dmpbench import variants
from tests.test_kinematic_limits import short_task


# --------------------------------------------------------------------------- #
# the compiled cycle (kinematic_limits/mpc.py): equations, packing, no compilation in a step
# --------------------------------------------------------------------------- #
def _compiled_signatures() -> dict[str, int]:
    """Compiled signatures of each compiled function of the MPC cycle (kinematic_limits/mpc.py)."""
    from dmpbench.variants.kinematic_limits import mpc
    from numba.core.registry import CPUDispatcher

    return {k: len(f.signatures) for k, f in vars(mpc).items() if isinstance(f, CPUDispatcher)}


@pytest.mark.parametrize("name", ["mpc_dmp_pp", "mpc_classical"])
def test_no_step_compiles_the_mpc_cycle(name):
    """start() makes the first calls of every compiled function of the cycle (on copies).

    (The reference generator's own compiled functions are its business.)
    """
    demo = demos.load("demo_data3")
    v = variants.create(name, limits=fig6.LIMITS).fit(demo)
    v.start(demo.y0, demo.goal + 0.3, demo.duration)
    v.set_via_points("via", [[y] for _, y in fig6.VIA_POINTS], [s for s, _ in fig6.VIA_POINTS])
    before = _compiled_signatures()
    for k in range(2600):  # to the end, through both via-points and the PD tail (s >= 1)
        if k == 100:
            v.set_goal(demo.goal + 0.25)
        v.step(0.002)
    assert v.state.s > 1.0
    after = _compiled_signatures()
    assert {f: n for f, n in after.items() if n != before.get(f, 0)} == {}


def test_terminal_command_follows_a_changed_goal():
    """Past s = 1 the plant is commanded (g, 0, 0) with the goal in force, not the first one."""
    demo, y0, goal = short_task()
    new_goal = demo.goal + np.array([-0.2, 0.4])
    for name in ("mpc_dmp_pp", "mpc_classical"):
        v = variants.create(name).fit(demo)
        v.start(y0, goal, 1.0)
        for k in range(250):
            if k == 20:
                v.set_goal(new_goal)
            v.step(0.01)
        assert v.state.s > 1.0
        assert np.linalg.norm(v.state.y - new_goal) < 1e-3, name


def test_mpc_qp_data_and_plan_match_their_equations():
    """The compiled QP data against the formulation written in numpy (docs/method.md §7)."""
    from dmpbench.variants.compiled.mpc_qp import predict_phases
    from dmpbench.variants.kinematic_limits.mpc import KinematicLimitsMPC

    demo, y0, goal = short_task()
    v = variants.create("mpc_dmp_pp").fit(demo)
    v.start(y0, goal, 1.0)
    v.set_via_points("p", (0.5 * (y0 + goal))[None, :], [0.6])
    for _ in range(15):
        v.step(0.01)
    mpc: KinematicLimitsMPC = v.mpc
    H, N, n = mpc.horizon, mpc.N, mpc.n
    hz = np.empty((3, H + 1))
    predict_phases(v._phase.x, mpc.horizon_dt, 0.01, hz)
    ref = v.reference_generator.reference(hz[0, :H], hz[1, :H])
    state = v._x.copy()
    via = v._active_vias(float(hz[0, 0]))
    assert via.shape == (1, 1 + n)
    s, sd, sdd = hz[:, 0]
    mpc.prepare(hz, *ref, state, via, sd * 0.01, True)
    # numpy: regressors from the basis' derivatives and the chain rule
    phi, d1, d2 = mpc.basis.derivatives(hz[0])
    Rp, Rv = phi, d1 * hz[1][:, None]
    Ra = d2 * hz[1][:, None] ** 2 + d1 * hz[2][:, None]
    np.testing.assert_allclose(mpc.current_rows, [Rp[0], Rv[0], Ra[0]], rtol=1e-13, atol=0)
    c = mpc.point_weight
    Pw = c * Rv[:H].T @ Rv[:H] + mpc._fin[3:] + mpc.cfg.regularization * np.eye(N)
    pv = mpc.basis.derivatives(np.array([via[0, 0]]))[0][0]
    Pw += mpc.cfg.via_cost * np.outer(pv, pv)
    past = hz[0, :H] >= 1.0  # past the end the targets are the final state
    assert past.any()
    vel = np.where(past[:, None], 0.0, ref[1])
    qw = -c * Rv[:H].T @ vel - mpc.cfg.final_cost[0] * np.outer(mpc._fin[0], mpc.goal)
    qw -= mpc.cfg.via_cost * np.outer(pv, via[0, 1:])
    for d in range(n):
        blk = slice(d * N, (d + 1) * N)
        np.testing.assert_allclose(mpc._W[blk, blk], 2 * Pw, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(mpc._q[blk], 2 * qw[:, d], rtol=1e-12, atol=1e-9)
        b = mpc.nx + d * mpc.rows_per_dof
        L = H + 1
        np.testing.assert_array_equal(mpc._W[b + L : b + 2 * L, blk], Rv)  # velocity limit rows
        r = b + 3 * L + 3  # current state: equality
        assert np.all(mpc._l[r - mpc.nx : r - mpc.nx + 3] == state[:, d])
        assert np.all(mpc._u[r - mpc.nx : r - mpc.nx + 3] == state[:, d])
        r = b + 3 * L + 6  # the via-point's box
        assert mpc._u[r - mpc.nx] - mpc._l[r - mpc.nx] == pytest.approx(2 * mpc.cfg.via_tol)
    # P_x, A_x: the values of the dense matrices in CSC order
    for dense, pattern, values in (
        (mpc._W[: mpc.nx], mpc._P_csc, mpc._Px),
        (mpc._W[mpc.nx :], mpc._A_csc, mpc._Ax),
    ):
        cols = np.repeat(np.arange(pattern.shape[1]), np.diff(pattern.indptr))
        np.testing.assert_array_equal(values, dense[pattern.indices, cols])
    # the public solve() on unpacked inputs gives the variant's data
    out = mpc._out.copy()
    mpc.solve(hz[0, :H], hz[1, :H], hz[2, :H], *ref, (s, sd, sdd, *state), [(0.6, via[0, 1:])],
              period=sd * 0.01, executed=tuple(hz[:, H]))  # fmt: skip
    np.testing.assert_array_equal(mpc._out, out)
    # the plan at one phase
    w = v._w
    y, _, ddy = mpc.evaluate(w, s, sd, sdd)
    np.testing.assert_allclose(y, Rp[0] @ w, rtol=1e-13)
    np.testing.assert_allclose(ddy, Ra[0] @ w, rtol=1e-13)


def test_mpc_refuses_inputs_of_the_wrong_shape():
    demo = demos.load("demo_data3")
    v = variants.create("mpc_classical", limits=fig6.LIMITS).fit(demo)
    v.start(demo.y0, demo.goal + 0.3, demo.duration)
    v.step(0.002)
    mpc = v.mpc
    H = mpc.horizon
    s = np.linspace(0.0, 0.5, H)
    ok = np.zeros((H, 1))
    cur = (0.0, 0.2, 0.0, demo.y0, np.zeros(1), np.zeros(1))
    with pytest.raises(ValueError, match="reference position and velocity"):
        mpc.solve(s, s, s, np.zeros((H, 2)), ok, cur, [])
    with pytest.raises(ValueError, match="horizon phases"):
        mpc.solve(s[:-1], s, s, ok, ok, cur, [])
    with pytest.raises(ValueError, match="plan weights must have shape"):
        mpc.evaluate(np.zeros((3, 1)), 0.1, 0.2, 0.0)

    class _Bad(type(v)):  # a reference of the wrong shape
        def make_reference(self, params):
            ref = super().make_reference(params)
            good = ref.reference
            ref.reference = lambda s_, sd_: tuple(np.hstack([a, a]) for a in good(s_, sd_))
            return ref

    bad = _Bad(limits=fig6.LIMITS).fit(demo)
    bad.start(demo.y0, demo.goal + 0.3, demo.duration)
    with pytest.raises(
        ValueError, match=r"reference position and velocity must have shape \(10, 1\)"
    ):
        bad.step(0.002)


def test_removed_via_points_leave_the_qp():
    """A cleared group's rows are inactive from the next cycle on (and its cost is gone)."""
    demo, y0, goal = short_task()
    v = variants.create("mpc_classical").fit(demo)
    v.start(y0, goal, 2.0)
    v.set_via_points("p", (0.5 * (y0 + goal) + 0.1)[None, :], [0.5])
    for _ in range(5):
        v.step(0.01)
    mpc = v.mpc
    r = 3 * (mpc.horizon + 1) + 6  # the first via-point's rows of DoF 0
    assert np.isfinite(mpc._l[r]) and v.via_point_groups == ("p",)
    v.clear_via_points("p")
    v.step(0.01)
    assert mpc._l[r] == -np.inf and mpc._u[r] == np.inf and v.via_point_groups == ()
    assert v.info["solver_failures"] == 0


INF = float("inf")
#: Bounds OSQP cannot take: it clips |bounds| >= 1e30 (its infinity), so each of these is
#: a lower limit above every value or an upper limit below every value.
UNSOLVABLE = [(INF, INF), (-INF, -INF), (1e30, 1e31), (-1e31, -1e30), (-INF, -1e30)]


@pytest.mark.parametrize("order", ["position", "velocity", "acceleration"])
@pytest.mark.parametrize("pair", UNSOLVABLE, ids=str)
@pytest.mark.parametrize("name", ["mpc_dmp_pp", "mpc_classical"])
def test_limits_osqp_cannot_take_are_our_error_at_construction(name, pair, order, capfd):
    # Before: velocity/acceleration (inf, inf) or (-inf, -inf) reached OSQP's setup, which
    # printed its own error and raised a bare OSQPException: 1 at the first step.
    with pytest.raises(ValueError, match=rf"limits\['{order}'\] has the (lower|upper) limit"):
        variants.create(name, limits={order: pair})
    with pytest.raises(ValueError, match=r"the (lower|upper) limit .* admits no value"):
        KinematicLimits.from_spec({order: pair}, 2)
    assert capfd.readouterr().err == ""


@pytest.mark.parametrize("name", ["mpc_dmp_pp", "mpc_classical"])
def test_unlimited_and_one_sided_limits_still_solve(name):
    demo, y0, goal = short_task()
    for spec in ({"velocity": (-INF, INF)}, {"acceleration": (-1e29, INF)}):
        v = variants.create(name, limits=spec).fit(demo)
        tr = v.rollout(y0, goal, 1.0, 0.01)
        assert np.linalg.norm(tr.y[-1] - goal) < 1e-2


def test_osqp_infinity_is_the_solvers():
    import osqp
    from dmpbench.variants.kinematic_limits.bounds import OSQP_INFINITY

    assert osqp.constant("OSQP_INFTY") == OSQP_INFINITY
