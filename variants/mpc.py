"""The kinematic-limits QP: a velocity-tracking MPC (paper Sec. 4.4, Fig. 5-6; docs/method.md §7).

A reference generator (DMP++, or the GMP with classical scaling
``y_s = K_s (W^T φ - ŷ_d0) + y_0``, ``K_s = diag((g - y_0)/(ĝ_d - ŷ_d0))``)
gives ``(y_s, ẏ_s)`` on a horizon; the MPC of [21] re-plans every control
cycle the weights ``w`` of a separate truncated GMP (30 kernels, a_h = 1.5,
``ψ < 1e-8`` set to 0) plus one slack per derivative order and DoF::

    min  Σ_k q_v ||φ̇_kᵀ w - ẏ_s(s_k)||² + q_p ||φ_kᵀ w - y_s(s_k)||²   (final state if s_k ≥ 1)
         + N_h σᵀ diag(1e5, 1e2, 1) σ + 1e-6 ||x||²
         + 1e3 (φ(1)ᵀw - g)² + 1e2 (φ̇(1)ᵀw)² + 1e1 (φ̈(1)ᵀw)² + 1e3 Σ_v (φ(s_v)ᵀw - y_v)²
    s.t. lb_o ≤ φ_k^(o)ᵀ w - σ_o ≤ ub_o   (o = pos, vel, acc; k = 1..N_h, e)  soft limits
         |σ_o| ≤ σ̄_o                                                       hard = soft ± σ̄
         |φ^(o)(1)ᵀ w - [g, 0, 0]_o| ≤ (1e-4, 1e-3, 1e-1)_o                   final state (ṡ_d)
         [φ, φ̇, φ̈](s)ᵀ w = [y, ẏ, ÿ]                                         current state
         |φ(s_v)ᵀ w - y_v| ≤ 1e-3, φ̇(s_v)ᵀw, φ̈(s_v)ᵀw within the soft limits (first 3 with s_v ≥ s)

The horizon phases come from the canonical system (eq. (5)) integrated from
the current ``(s, ṡ)`` at 0, 0.1, ..., 0.9 s; ``e`` is the executed point
(phase after one control period ``Δt``, deviation 5).  The sparse QP is built ONCE
per execution; each cycle only the values of ``P``, ``A``, ``q``, ``l``,
``u`` are updated (fixed sparsity: dense kernel rows) and OSQP (eps_abs 1e-3,
eps_rel 1e-5, max_iter 12000) is warm-started from the previous primal/dual
solution.

Plant (docs/method.md §7): ``ÿ = 300 (y_mpc - y) + 60 (ẏ_mpc - ẏ) + ÿ_mpc`` with the MPC
solution at the current ``(s, ṡ, s̈)``, then Euler.  A solver failure
(status other than solved / solved-inaccurate, or a slack beyond its limit by
more than 5e-4) raises :class:`MPCFailure` (default) or, with
``on_failure="record"``, is counted in :attr:`LimitedVariant.info` while the
last feasible plan is kept -- it is never silent.  Every control cycle whose
plant state leaves the hard box is counted too (``info["hard_limit_breaches"]``,
per order and for any order): 0 on Fig. 6 for both references.

Deviations from the formulation of docs/method.md §7 (switches of :class:`MPCSettings`;
``False`` gives that formulation).  Its numbers were made for the 5-s motion of
Fig. 6; on short motions (the conformance suite runs 0.6-2 s) the formulation
as written is ill-posed or infeasible (1-3), and even on Fig. 6 it does not
keep the executed state within the hard limits (4-5):

1. ``resolve_kernels`` (True): the horizon is sampled at the kernel
   resolution.  10 points 0.1 s apart are ``0.1 ṡ_d`` apart in phase, finer
   than the kernel spacing ``Δc = 1/29`` only for ``T_f > 2.9 s``.  For a
   shorter motion the tracking cost does not see the kernels between two
   horizon points, which are then fixed by the 1e-6 regularization alone: the
   plan oscillates between the samples and the rollout depends on ``dt``
   without converging (measured on the suite's 1-s 2-DoF task, DMP++: dt =
   0.01 vs 0.005 differ by up to 8.5 % of the motion, 0.005 vs 0.0025 by 8.9 %).  The 0.9-s
   window is kept and sampled with ``⌈0.9 ṡ_d / Δc⌉ + 1`` points
   (:func:`horizon_grid`; 28 for ``T_f = 1 s``), each point's tracking and
   slack costs weighted by ``h / 0.1`` (a quadrature of the same window, so the
   slack cost stays "×10").  Fig. 6 (``T_f = 5 s``) keeps the 10-point grid.
   Measured after the fix (the suite's check, dt = 0.01 vs 0.005): 0.2-0.4 %
   (DMP++) and 0.3-1.6 % (classical scaling) for ``T_f`` = 0.6-2 s.
2. ``release_boxes`` (True): tolerance boxes already decided by the
   current-state equality are released; their *cost* terms stay, so the plan
   is still pulled to the goal and the via-points.  The final-state box at
   ``s = 1`` is released once ``1 - s < max(Δc, ṡ Δt)``: within the last
   kernel spacing the rows at ``s`` and at ``1`` involve the same few
   (truncated, one-sided) kernels, and the 1e-4 box contradicts the pinned
   state as soon as the plant is off the plan by more than the box (OSQP's
   eps_abs is 1e-3; the Euler step adds ``dt² ÿ / 2``).  Measured: "primal
   infeasible" at s = 0.97-1.0 on 0.6-1 s motions.  A via-point box is
   released once ``s_v`` falls inside the current control period
   (``s_v - s < ṡ Δt``), where its row coincides with the current-state row
   (measured: "maximum iterations" at ``s = s_v`` with the plant 2.8e-3 from
   the point).  Releasing via boxes a whole kernel spacing ahead was tried and
   rejected: Fig. 6 then misses its first via-point by 1.03e-3 (> 1e-3).
   Mid-motion infeasibility (e.g. limits too tight to reach the goal in time)
   is still reported as a failure.
3. Terminal command (always): once ``s >= 1`` the whole horizon lies at or
   past the final phase, where the formulation replaces every target by the final
   state, and the phase-parametrized plan degenerates (``ṡ -> 0`` in the tail
   of eq. (5): the velocity row ``φ' ṡ w = ẏ`` has no solution for ``ẏ ≠ 0``;
   measured: "maximum iterations" at s = 1.006).  The MPC is then not solved
   any more and the plant is commanded the final state ``(g, 0, 0)``.  Limits
   are not enforced on this PD tail; Fig. 6 has converged at ``t = T_f`` and
   never enters it.
4. ``relax_current_limits`` (True): the limit rows of the first horizon point
   (k = 0, the current phase) are widened to contain the current state.  That
   point is pinned by the state equality, so its limit rows cannot change the
   plan: they are either redundant or -- once the plant's PD correction on
   the solver residuals (OSQP's eps_abs = 1e-3) has put the state past a hard
   limit by a few 1e-3 -- make the QP infeasible although the plan could
   recover.  Measured on Fig. 6 (classical scaling, with deviation 5): without
   it 301 of 2500 cycles fail (197 "primal infeasible", 104 "maximum
   iterations"); the plant exceeds the hard acceleration limit by 5.8e-3.
   Relaxing k = 0 is only sound together with deviation 5.
5. ``limit_executed_point`` (True): the limits are also imposed on the plan
   at the executed point ``e``, the phase one control period ahead (the
   canonical system stepped by ``Δt``), where the plant's next state is read
   off the plan (``ÿ = ÿ_mpc(s_e) + PD terms on the solver residuals``).  With
   only the horizon points' limit rows, the executed step lies between k = 0 (pinned to the
   current state, deviation 4) and k = 1 (0.1 s later): nothing bounds the
   executed acceleration, and every re-plan postpones the return into the box
   past k = 1 while only its first 2 ms are executed.  Measured on Fig. 6
   without it (classical scaling): status ok, 0 solver failures, max slack
   0.14, yet the plant's ``|ÿ|`` reaches 4.74 m/s² (hard limit 1.0; 27 % of
   the samples outside) -- one cycle's plan runs from ``ÿ = 4.72`` at k = 0
   to 0.74 at k = 1.  With it: hard violation 0 for both references (max
   ``|ÿ|`` 0.99 with classical scaling, whose acceleration slack then reaches
   0.19 of 0.2), no solver failure.  The point has no cost term.
6. ``eps_dual_inf`` = 1e-10 (OSQP's default is 1e-4).  ``P ⪰ 2e-6 I`` makes
   the QP strictly convex, so it is never dual infeasible; with the default
   threshold OSQP reported spurious "dual infeasible" (directions seen only by
   the 1e-6 regularization) on the suite's 2-s motion.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

from .kernels import GaussianBasis
from .kinematic_limits import KinematicLimits
from .validation import FloatArray

_OK = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


@dataclass(frozen=True)
class MPCSettings:
    """Weights and tolerances of the MPC (docs/method.md §7 / docs/method-scenarios.md §4 defaults).

    ``resolve_kernels``, ``release_boxes``, ``relax_current_limits``,
    ``limit_executed_point`` and ``eps_dual_inf`` are the documented deviations
    of the module docstring.
    """

    n_kernels: int = 30
    kernel_width: float = 1.5
    truncate: float = 1e-8
    horizon: int = 10
    horizon_dt: float = 0.1
    q_pos: float = 0.0
    q_vel: float = 1.0
    slack_cost: tuple[float, float, float] = (1e5, 1e2, 1.0)
    regularization: float = 1e-6
    final_cost: tuple[float, float, float] = (1e3, 1e2, 1e1)
    final_tol: tuple[float, float, float] = (1e-4, 1e-3, 1e-1)
    via_cost: float = 1e3
    via_tol: float = 1e-3
    max_via: int = 3
    eps_abs: float = 1e-3
    eps_rel: float = 1e-5
    max_iter: int = 12000
    slack_violation_tol: float = 5e-4
    eps_dual_inf: float = 1e-10
    polishing: bool = False
    relax_current_limits: bool = True
    limit_executed_point: bool = True
    resolve_kernels: bool = True
    release_boxes: bool = True

    def __post_init__(self) -> None:
        if int(self.horizon) != self.horizon or self.horizon < 2:
            raise ValueError(f"MPC horizon must be an integer >= 2, got {self.horizon!r}")
        if not self.horizon_dt > 0:
            raise ValueError(f"MPC horizon_dt must be > 0, got {self.horizon_dt!r}")


@dataclass
class MPCSolution:
    """One MPC solve: weights ``w`` (N, n), slacks (3, n), OSQP status and wall time."""

    w: FloatArray
    slack: FloatArray
    status: str
    ok: bool
    solve_time: float
    iterations: int


class KinematicLimitsMPC:
    """The QP of the module docstring, built once and updated in place every cycle.

    Parameters
    ----------
    n_dof : int
        Number of DoFs.
    limits : KinematicLimits
        Soft limits and slack bounds.
    sdot_d : float
        Nominal phase speed ``1/T_f`` (for the final-state rows and the horizon grid).
    settings : MPCSettings

    Attributes
    ----------
    horizon : int
        Number of horizon points ``N_h`` actually used (see :func:`horizon_grid`).
    horizon_dt : float
        Their spacing in time [s].
    point_weight : float
        Quadrature weight of each horizon point in the tracking and slack costs.
    """

    def __init__(
        self, n_dof: int, limits: KinematicLimits, sdot_d: float, settings: MPCSettings
    ) -> None:
        self.n = n = int(n_dof)
        self.cfg = cfg = settings
        self.limits = limits
        self.basis = GaussianBasis(cfg.n_kernels, cfg.kernel_width, truncate=cfg.truncate)
        self.horizon, self.horizon_dt, self.point_weight = horizon_grid(cfg, sdot_d)
        N, H, V = cfg.n_kernels, self.horizon, cfg.max_via
        self.N = N
        self.kernel_spacing = 1.0 / (N - 1)
        self.nw = N * n
        self.nx = self.nw + 3 * n  # w, then the slacks σ order-major (column nw + o n + d)
        # row layout per DoF block (all DoFs share the regressors):
        # limits (3 (N_h + 1): per order the N_h horizon points, then the executed point)
        # | final state (3) | current state (3) | via-points (3 V)
        self.n_limit_points = L = H + 1
        self._r_lim, self._r_fin, self._r_cur, self._r_via = 0, 3 * L, 3 * L + 3, 3 * L + 6
        self.rows_per_dof = 3 * L + 6 + 3 * V
        self._r_box = self.rows_per_dof * n  # |σ| <= σ̄ (3n)
        self.m = self._r_box + 3 * n
        self._dense_A = np.zeros((self.m, self.nx))
        self._dense_P = np.zeros((self.nx, self.nx))
        # constant parts: slack columns of the limit rows, slack box rows, slack cost
        for d in range(n):
            base = d * self.rows_per_dof
            for o in range(3):
                self._dense_A[base + o * L : base + (o + 1) * L, self.nw + o * n + d] = -1.0
        for j in range(3 * n):
            self._dense_A[self._r_box + j, self.nw + j] = 1.0
        slack_w = H * self.point_weight * np.repeat(np.asarray(cfg.slack_cost, dtype=float), n)
        self._dense_P[self.nw :, self.nw :] = np.diag(2.0 * (slack_w + cfg.regularization))
        phi1, d1, d2 = self.basis.derivatives(1.0)
        self._final_rows = np.vstack([phi1, d1 * sdot_d, d2 * sdot_d * sdot_d])
        fc = np.asarray(cfg.final_cost, dtype=float)
        self._P_final = self._final_rows.T @ (fc[:, None] * self._final_rows)
        # sparsity: dense kernel blocks, fixed for the whole run
        pattern_A = self._dense_A != 0
        for d in range(n):
            base = d * self.rows_per_dof
            pattern_A[base : base + self.rows_per_dof, d * N : (d + 1) * N] = True
        pattern_P = np.zeros((self.nx, self.nx), dtype=bool)
        for d in range(n):
            pattern_P[d * N : (d + 1) * N, d * N : (d + 1) * N] = True
        pattern_P[self.nw :, self.nw :] = np.eye(3 * n, dtype=bool)
        pattern_P = np.triu(pattern_P)
        self._A_idx = self._csc_index(pattern_A)
        self._P_idx = self._csc_index(pattern_P)
        self._A_csc = sp.csc_matrix(pattern_A.astype(float))
        self._P_csc = sp.csc_matrix(pattern_P.astype(float))
        self._l = np.zeros(self.m)
        self._u = np.zeros(self.m)
        self._q = np.zeros(self.nx)
        sl = limits.slack.ravel()  # order-major, matches the slack columns
        self._l[self._r_box :] = -sl
        self._u[self._r_box :] = sl
        self._solver: osqp.OSQP | None = None
        self.goal = np.zeros(n)

    @staticmethod
    def _csc_index(pattern: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = sp.csc_matrix(pattern.astype(float))
        cols = np.repeat(np.arange(pattern.shape[1]), np.diff(m.indptr))
        return m.indices.copy(), cols

    def regressors(
        self, s: FloatArray, sdot: FloatArray, sddot: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``φ, φ̇, φ̈`` in time at phases ``s`` (M,) with speeds/accelerations (M,)."""
        phi, d1, d2 = self.basis.derivatives(np.asarray(s, dtype=float))
        sd = np.asarray(sdot, dtype=float)[..., None]
        sdd = np.asarray(sddot, dtype=float)[..., None]
        return phi, d1 * sd, d2 * sd * sd + d1 * sdd

    def evaluate(
        self, w: FloatArray, s: float, sdot: float, sddot: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity, acceleration of the planned GMP ``w`` (N, n) at one phase."""
        phi, dphi, ddphi = self.regressors(np.array(s), np.array(sdot), np.array(sddot))
        return phi @ w, dphi @ w, ddphi @ w

    def solve(
        self,
        s_h: FloatArray,
        sdot_h: FloatArray,
        sddot_h: FloatArray,
        ref_pos: FloatArray,
        ref_vel: FloatArray,
        current: tuple[float, float, float, FloatArray, FloatArray, FloatArray],
        via: list[tuple[float, FloatArray]],
        period: float = 0.0,
        executed: tuple[float, float, float] | None = None,
    ) -> MPCSolution:
        """Update the QP for this cycle and solve it (warm-started).

        Parameters
        ----------
        s_h, sdot_h, sddot_h : numpy.ndarray, shape (N_h,)
            Horizon phases, phase speeds and accelerations (``N_h`` = :attr:`horizon`).
        ref_pos, ref_vel : numpy.ndarray, shape (N_h, n)
            Reference position and velocity at the horizon phases.
        current : tuple
            ``(s, ṡ, s̈, y, ẏ, ÿ)`` of the plant now.
        via : list of (s_v, y_v)
            Active via-points with ``s_v >= s`` (at most ``max_via`` are used).
        period : float
            Phase advance ``ṡ Δt`` of this control period.  With
            ``release_boxes`` a via-point box with ``s_v - s < ṡ Δt`` and the
            final-state box once ``1 - s < max(Δc, ṡ Δt)`` are released (their
            cost terms stay; see the module docstring).
        executed : (s, ṡ, s̈), optional
            Phase at the end of this control period, where the plant's next
            state is read off the plan.  With ``limit_executed_point`` the
            limits are imposed there too (module docstring, deviation 5);
            ``None`` leaves those rows inactive.
        """
        cfg, n, N, H = self.cfg, self.n, self.N, self.horizon
        L = self.n_limit_points
        lim = self.limits
        s, sd, sdd, y, dy, ddy = current
        past = s_h >= 1.0
        ref_pos = np.where(past[:, None], self.goal, ref_pos)
        ref_vel = np.where(past[:, None], 0.0, ref_vel)
        if executed is not None and cfg.limit_executed_point:
            ex, use_exec = executed, True
        else:  # inactive rows (±inf bounds) at a dummy phase keep the sparsity fixed
            ex, use_exec = (s_h[0], sdot_h[0], sddot_h[0]), False
        Rp, Rv, Ra = self.regressors(
            np.append(s_h, ex[0]), np.append(sdot_h, ex[1]), np.append(sddot_h, ex[2])
        )
        cp, cv, ca = self.regressors(np.array([s]), np.array([sd]), np.array([sdd]))
        via = sorted(via, key=lambda v: v[0])[: cfg.max_via]
        via_release = period if cfg.release_boxes else 0.0
        final_release = max(self.kernel_spacing, period) if cfg.release_boxes else 0.0
        c = self.point_weight
        Hp, Hv = Rp[:H], Rv[:H]  # the horizon points (the executed point has no cost)
        Pw = (c * cfg.q_vel) * (Hv.T @ Hv) + self._P_final + cfg.regularization * np.eye(N)
        qw = -(c * cfg.q_vel) * (Hv.T @ ref_vel)  # (N, n)
        if cfg.q_pos:
            Pw += (c * cfg.q_pos) * (Hp.T @ Hp)
            qw -= (c * cfg.q_pos) * (Hp.T @ ref_pos)
        qw -= cfg.final_cost[0] * np.outer(self._final_rows[0], self.goal)
        via_rows = []
        for sv, yv in via:
            pv, vv, av = self.regressors(np.array([sv]), np.array([sd]), np.array([0.0]))
            Pw += cfg.via_cost * np.outer(pv[0], pv[0])
            qw -= cfg.via_cost * np.outer(pv[0], yv)
            if sv - s >= via_release:
                via_rows.append((pv[0], vv[0], av[0], yv))
        A, lo, up = self._dense_A, self._l, self._u
        inf = np.inf
        tol = np.asarray(cfg.final_tol) if 1.0 - s >= final_release else np.full(3, inf)
        for d in range(n):
            b = d * self.rows_per_dof
            cols = slice(d * N, (d + 1) * N)
            self._dense_P[cols, cols] = 2.0 * Pw
            self._q[cols] = 2.0 * qw[:, d]
            for o, R in enumerate((Rp, Rv, Ra)):
                r = b + o * L
                A[r : r + L, cols] = R
                lo[r : r + L] = lim.lower[o, d]
                up[r : r + L] = lim.upper[o, d]
                if cfg.relax_current_limits:  # k = 0 is pinned by the state equality
                    x_now = (y, dy, ddy)[o][d]
                    lo[r] = min(lim.lower[o, d], x_now)
                    up[r] = max(lim.upper[o, d], x_now)
                if not use_exec:
                    lo[r + H], up[r + H] = -inf, inf
            f = b + self._r_fin
            A[f : f + 3, cols] = self._final_rows
            target = np.array([self.goal[d], 0.0, 0.0])
            lo[f : f + 3] = target - tol
            up[f : f + 3] = target + tol
            r = b + self._r_cur
            A[r : r + 3, cols] = np.vstack([cp[0], cv[0], ca[0]])
            lo[r : r + 3] = up[r : r + 3] = (y[d], dy[d], ddy[d])
            for j in range(cfg.max_via):
                r = b + self._r_via + 3 * j
                if j < len(via_rows):
                    pv, vv, av, yv = via_rows[j]
                    A[r : r + 3, cols] = np.vstack([pv, vv, av])
                    lo[r : r + 3] = (yv[d] - cfg.via_tol, lim.lower[1, d], lim.lower[2, d])
                    up[r : r + 3] = (yv[d] + cfg.via_tol, lim.upper[1, d], lim.upper[2, d])
                else:
                    A[r : r + 3, cols] = 0.0
                    lo[r : r + 3] = -inf
                    up[r : r + 3] = inf
        Ax = A[self._A_idx]
        Px = self._dense_P[self._P_idx]
        if self._solver is None:
            self._A_csc.data[:] = Ax
            self._P_csc.data[:] = Px
            self._solver = osqp.OSQP()
            self._solver.setup(
                self._P_csc,
                self._q,
                self._A_csc,
                lo,
                up,
                eps_abs=cfg.eps_abs,
                eps_rel=cfg.eps_rel,
                max_iter=cfg.max_iter,
                warm_starting=True,
                polishing=cfg.polishing,
                eps_dual_inf=cfg.eps_dual_inf,
                verbose=False,
            )
        else:
            self._solver.update(q=self._q, l=lo, u=up, Px=Px, Ax=Ax)
        t0 = time.perf_counter()
        res = self._solver.solve(raise_error=False)
        elapsed = time.perf_counter() - t0
        status = res.info.status_val
        ok = status in _OK and res.x is not None and np.all(np.isfinite(res.x))
        x = res.x if ok else np.full(self.nx, np.nan)
        w = x[: self.nw].reshape(n, N).T.copy()
        slack = x[self.nw :].reshape(3, n).copy()
        if ok and np.any(np.abs(slack) > lim.slack + cfg.slack_violation_tol):
            ok = False
            status_name = "slack limit exceeded"
        else:
            status_name = str(res.info.status)
        return MPCSolution(w, slack, status_name, bool(ok), elapsed, int(res.info.iter))


def horizon_grid(settings: MPCSettings, sdot_d: float) -> tuple[int, float, float]:
    """Horizon points ``N_h``, their spacing ``h`` [s] and quadrature weight ``h / h_0``.

    docs/method.md §7: ``N_h = 10`` points ``h_0 = 0.1 s`` apart, a window of
    ``T_h = (N_h - 1) h_0 = 0.9 s``.  With ``resolve_kernels`` the window is
    kept but sampled at least once per kernel spacing ``Δc = 1/(N - 1)`` in
    phase: ``N_h' = ⌈T_h ṡ_d / Δc⌉ + 1`` points ``h = T_h / (N_h' - 1)``
    apart whenever ``ṡ_d h_0 > Δc`` (motions shorter than
    ``h_0 / Δc = 2.9 s`` for 30 kernels), else that 10-point grid unchanged.
    Each point's tracking and slack costs are weighted by ``h / h_0``
    (the same quadrature of the window's time integral as the 10-point grid).
    """
    H, h = int(settings.horizon), float(settings.horizon_dt)
    dc = 1.0 / (settings.n_kernels - 1)
    if settings.resolve_kernels and sdot_d * h > dc:
        span = (H - 1) * h
        H = math.ceil(span * sdot_d / dc - 1e-9) + 1
        h = span / (H - 1)
    return H, h, h / settings.horizon_dt
