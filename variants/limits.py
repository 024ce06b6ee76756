"""Kinematic limits through a velocity-tracking MPC (paper Sec. 4.4, Fig. 5-6; spec variants.md §7).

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

Plant (spec §7): ``ÿ = 300 (y_mpc - y) + 60 (ẏ_mpc - ẏ) + ÿ_mpc`` with the MPC
solution at the current ``(s, ṡ, s̈)``, then Euler.  A solver failure
(status other than solved / solved-inaccurate, or a slack beyond its limit by
more than 5e-4) raises :class:`MPCFailure` (default) or, with
``on_failure="record"``, is counted in :attr:`LimitedVariant.info` while the
last feasible plan is kept -- it is never silent.  Every control cycle whose
plant state leaves the hard box is counted too (``info["hard_limit_breaches"]``,
per order and for any order): 0 on Fig. 6 for both references.

Deviations from spec §7 (switches of :class:`MPCSettings`; ``False`` gives the
spec's formulation).  The spec's numbers were made for the 5-s motion of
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
   past the final phase, where the spec replaces every target by the final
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
   the spec's rows alone the executed step lies between k = 0 (pinned to the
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
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
import osqp
import scipy.sparse as sp

from .base import (
    Changes,
    Demo,
    FloatArray,
    State,
    StoppingRule,
    Variant,
    store_params,
)
from .canonical import CanonicalSystem
from .dmp_pp import DMPPlusPlus
from .gmp import GMP
from .kernels import GaussianBasis
from .scaling import make_scaling

ORDERS = ("position", "velocity", "acceleration")
_OK = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)


class MPCFailure(RuntimeError):
    """The kinematic-limits MPC found no admissible solution (infeasible limits, slack overrun)."""

    def __init__(self, message: str, status: str, t: float) -> None:
        super().__init__(message)
        self.status = status
        self.t = t


# --------------------------------------------------------------------------- #
# limits
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class KinematicLimits:
    """Soft limits and slack bounds per order (rows: position, velocity, acceleration).

    Attributes
    ----------
    lower, upper : numpy.ndarray, shape (3, n)
        Soft limits (``±inf`` where unlimited).
    slack : numpy.ndarray, shape (3, n)
        Slack bound ``σ̄``: the hard limits are ``lower - σ̄`` and ``upper + σ̄``.
    """

    lower: FloatArray
    upper: FloatArray
    slack: FloatArray

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any] | KinematicLimits | None, n: int) -> KinematicLimits:
        """Build from a mapping of ``(lower, upper)`` per order and ``"slack": (σp, σv, σa)``.

        Keys: ``"position"``, ``"velocity"``, ``"acceleration"``, ``"slack"``.

        Missing orders are unlimited; bounds may be scalars or per-DoF sequences.

        Raises
        ------
        ValueError
            For unknown keys, lower > upper or a negative slack.
        """
        if isinstance(spec, KinematicLimits):
            return spec
        spec = dict(spec or {})
        unknown = set(spec) - {*ORDERS, "slack"}
        if unknown:
            raise ValueError(f"unknown limit keys {sorted(unknown)}; use {[*ORDERS, 'slack']}")
        lo = np.full((3, n), -np.inf)
        hi = np.full((3, n), np.inf)
        for o, key in enumerate(ORDERS):
            if key in spec:
                pair = spec[key]
                if len(pair) != 2:
                    raise ValueError(f"limits['{key}'] must be (lower, upper), got {pair!r}")
                lo[o] = np.broadcast_to(np.asarray(pair[0], dtype=float), (n,))
                hi[o] = np.broadcast_to(np.asarray(pair[1], dtype=float), (n,))
        slack = np.zeros((3, n))
        if "slack" in spec:
            s = np.asarray(spec["slack"], dtype=float)
            if s.shape[0] != 3:
                raise ValueError(f"limits['slack'] needs 3 values (pos, vel, acc), got {s.shape}")
            slack[:] = s.reshape(3, -1) if s.ndim == 2 else s[:, None]
        if np.any(lo > hi):
            raise ValueError("a lower kinematic limit exceeds its upper limit")
        if np.any(slack < 0) or not np.all(np.isfinite(slack)):
            raise ValueError("slack limits must be finite and >= 0")
        return cls(lo, hi, slack)

    @property
    def hard_lower(self) -> FloatArray:
        """``lower - slack``."""
        return self.lower - self.slack

    @property
    def hard_upper(self) -> FloatArray:
        """``upper + slack``."""
        return self.upper + self.slack


# --------------------------------------------------------------------------- #
# the MPC
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class MPCSettings:
    """Weights and tolerances of the MPC (spec §7 / scenarios.md §4 defaults).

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
    """Horizon points ``N_h``, their spacing ``h`` [s] and quadrature weight ``h / h_spec``.

    Spec §7: ``N_h = 10`` points ``h_spec = 0.1 s`` apart, a window of
    ``T_h = (N_h - 1) h_spec = 0.9 s``.  With ``resolve_kernels`` the window is
    kept but sampled at least once per kernel spacing ``Δc = 1/(N - 1)`` in
    phase: ``N_h' = ⌈T_h ṡ_d / Δc⌉ + 1`` points ``h = T_h / (N_h' - 1)``
    apart whenever ``ṡ_d h_spec > Δc`` (motions shorter than
    ``h_spec / Δc = 2.9 s`` for 30 kernels), else the spec grid unchanged.
    Each point's tracking and slack costs are weighted by ``h / h_spec``
    (the same quadrature of the window's time integral as the spec's grid).
    """
    H, h = int(settings.horizon), float(settings.horizon_dt)
    dc = 1.0 / (settings.n_kernels - 1)
    if settings.resolve_kernels and sdot_d * h > dc:
        span = (H - 1) * h
        H = math.ceil(span * sdot_d / dc - 1e-9) + 1
        h = span / (H - 1)
    return H, h, h / settings.horizon_dt


# --------------------------------------------------------------------------- #
# reference generators
# --------------------------------------------------------------------------- #
class ReferenceGenerator(Protocol):
    """What the limits MPC needs from a reference (spec §7: only ``y_s`` and ``ẏ_s``)."""

    def fit(self, demo: Demo) -> None: ...
    def start(self, y0: FloatArray, goal: FloatArray, duration: float) -> None: ...
    def set_goal(self, goal: FloatArray) -> None: ...
    def add_via_point(self, key: str, s: float, y: FloatArray) -> None: ...
    def remove_via_point(self, key: str) -> None: ...
    def update(self, dt: float) -> None: ...
    def reference(self, s: FloatArray, sdot: FloatArray) -> tuple[FloatArray, FloatArray]: ...


class DMPPlusPlusReference:
    """DMP++ (spec §5) as reference; via-points enter with their known phase (spec §5.10)."""

    def __init__(self, **params: Any) -> None:
        self.dmp = DMPPlusPlus(**params)

    def fit(self, demo: Demo) -> None:
        self.dmp.fit(demo)

    def start(self, y0: FloatArray, goal: FloatArray, duration: float) -> None:
        self.dmp.start(y0, goal, duration)

    def set_goal(self, goal: FloatArray) -> None:
        self.dmp.set_goal(goal)

    def add_via_point(self, key: str, s: float, y: FloatArray) -> None:
        self.dmp.set_via_points(key, y[None, :], [s])

    def remove_via_point(self, key: str) -> None:
        self.dmp.clear_via_points(key)

    def update(self, dt: float) -> None:
        """Per-cycle DMP++ update (goal, via-points, current state; spec §5.9)."""
        self.dmp.step(dt)

    def reference(self, s: FloatArray, sdot: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``y_s(s)`` and ``ẏ_s(s; ṡ)`` with the current weights."""
        pos, vel_s, _ = self.dmp.reference(s, sdot=1.0)
        return pos, vel_s * np.asarray(sdot)[:, None]


class ClassicalScalingReference:
    """GMP with classical scaling ``y_s = K_s (W^T φ - ŷ_d0) + y_0`` (spec §7); no via-points."""

    def __init__(self, n_kernels: int = 25, kernel_width: float = 1.5) -> None:
        self.n_kernels, self.kernel_width = int(n_kernels), float(kernel_width)
        self.scaling = make_scaling("classical")

    def fit(self, demo: Demo) -> None:
        self.gmp = GMP.fit(demo, self.n_kernels, self.kernel_width)

    def start(self, y0: FloatArray, goal: FloatArray, duration: float) -> None:
        self.y0 = y0.copy()
        self.set_goal(goal)

    def set_goal(self, goal: FloatArray) -> None:
        """``K_s = diag((g - y_0)/(ĝ_d - ŷ_d0))`` with the learned endpoints."""
        self.KsT = self.scaling.matrix(self.gmp.goal - self.gmp.y0, goal - self.y0).T.copy()

    def add_via_point(self, key: str, s: float, y: FloatArray) -> None:
        return None  # ignored: only the MPC enforces via-points (spec §7)

    def remove_via_point(self, key: str) -> None:
        return None

    def update(self, dt: float) -> None:
        return None

    def reference(self, s: FloatArray, sdot: FloatArray) -> tuple[FloatArray, FloatArray]:
        phi, d1, _ = self.gmp.basis.derivatives(s)
        pos = (phi @ self.gmp.W - self.gmp.y0) @ self.KsT + self.y0
        vel = (d1 @ self.gmp.W) @ self.KsT * np.asarray(sdot)[:, None]
        return pos, vel


# --------------------------------------------------------------------------- #
# the executable variants
# --------------------------------------------------------------------------- #
@dataclass
class _Via:
    s: float
    y: FloatArray
    active: bool = False


class LimitedVariant(Variant):
    """Reference generator + kinematic-limits MPC + plant, as one :class:`Variant`.

    Each :meth:`step`: apply goal/via-point changes, activate via-points whose
    phase is within ``lookahead`` seconds (``s_v - lookahead/T_f ≤ s ≤ s_v``),
    update the reference, solve the MPC on the horizon (while ``s < 1``; the
    final state is commanded afterwards), then integrate the plant
    ``ÿ = K_p (y_mpc - y) + K_d (ẏ_mpc - ẏ) + ÿ_mpc`` (Euler) and the canonical system.

    :attr:`info` reports the solver statistics (failures, statuses, the
    largest ``|σ|`` per order and DoF, solve times) and
    ``hard_limit_breaches``: the number of control cycles whose plant state
    ``(y, ẏ, ÿ)`` left the hard limits, per order and for any order.  It is 0
    whenever the QP enforces the limits at the executed point (deviation 5 of
    the module docstring); the PD tail after ``s >= 1`` (deviation 3) is
    counted as well.

    Parameters
    ----------
    limits : mapping or KinematicLimits, optional
        ``{"position": (lo, hi), "velocity": ..., "acceleration": ..., "slack": (σp, σv, σa)}``;
        unlimited when omitted.
    lookahead : float
        Via-point activation time ahead of its phase [s] (1.0, spec §7).
    plant_gains : (float, float)
        ``K_p, K_d`` of the plant (300, 60).
    d1, d2, k2 : float
        Canonical system gains (30, 100, 2000).
    on_failure : {"raise", "record"}
        Raise :class:`MPCFailure`, or count the failure and keep the last plan.
    reference_params : dict, optional
        Keywords of the reference generator.
    **mpc : Any
        Overrides of :class:`MPCSettings` fields.
    """

    capabilities: ClassVar[frozenset[str]] = frozenset(
        {"online_goal", "via_points", "kinematic_limits"}
    )
    requires: ClassVar[frozenset[str]] = frozenset({"kinematic_limits"})
    stopping = StoppingRule(extra_time=0.0)

    def __init__(
        self,
        limits: Mapping[str, Any] | KinematicLimits | None = None,
        lookahead: float = 1.0,
        plant_gains: tuple[float, float] = (300.0, 60.0),
        d1: float = 30.0,
        d2: float = 100.0,
        k2: float = 2000.0,
        on_failure: str = "raise",
        reference_params: Mapping[str, Any] | None = None,
        **mpc: Any,
    ) -> None:
        super().__init__()
        store_params(self, locals())
        if on_failure not in ("raise", "record"):
            raise ValueError(f"on_failure must be 'raise' or 'record', got {on_failure!r}")
        unknown = set(mpc) - set(MPCSettings.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown MPC settings {sorted(unknown)}")
        self.limits_spec = limits
        self.lookahead = float(lookahead)
        self.Kp, self.Kd = (float(g) for g in plant_gains)
        self.settings = MPCSettings(**mpc)
        self.on_failure = on_failure
        self._gains = (float(d1), float(d2), float(k2))
        self.reference_generator = self.make_reference(dict(reference_params or {}))

    def make_reference(self, params: dict[str, Any]) -> ReferenceGenerator:
        """The reference generator behind the MPC, built from ``reference_params``.

        The extension point: any object with the :class:`ReferenceGenerator`
        methods works; subclass :class:`LimitedVariant` (give it a ``name``) and
        override this to put another movement generator under the same limits.
        """
        raise NotImplementedError(f"{type(self).__name__} must implement make_reference")

    @property
    def info(self) -> dict[str, Any]:
        """Solver statistics of the running execution (for ``CellResult.info``)."""
        times = np.asarray(self._solve_times) if getattr(self, "_solve_times", None) else None
        out: dict[str, Any] = {
            "solver_failures": int(getattr(self, "_failures", 0)),
            "solver_statuses": dict(getattr(self, "_statuses", {})),
            "max_slack": getattr(self, "_max_slack", np.zeros(0)).tolist(),
            "horizon_points": int(self.mpc.horizon) if hasattr(self, "mpc") else 0,
            "hard_limit_breaches": dict(
                zip(
                    ("pos", "vel", "acc", "any"),
                    getattr(self, "_breaches", np.zeros(4, dtype=int)).tolist(),
                    strict=True,
                )
            ),
        }
        if times is not None:
            out["solve_time_median_s"] = float(np.median(times))
            out["solve_time_p99_s"] = float(np.percentile(times, 99))
            out["solver_iterations_median"] = float(np.median(self._iterations))
        return out

    # ---------------------------------------------------------------- hooks
    def _fit(self, demo: Demo) -> None:
        self.reference_generator.fit(demo)

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        n = y0.shape[0]
        self.limits_ = KinematicLimits.from_spec(self.limits_spec, n)
        if np.any(y0 < self.limits_.hard_lower[0]) or np.any(y0 > self.limits_.hard_upper[0]):
            raise ValueError(f"start {y0} lies outside the hard position limits")
        self._check_goal(goal)
        self.reference_generator.start(y0, goal, duration)
        self._phase = CanonicalSystem(*self._gains)
        self._phase.reset(duration)
        self._pred = CanonicalSystem(*self._gains)
        self._pred.reset(duration)
        self.mpc = KinematicLimitsMPC(n, self.limits_, 1.0 / duration, self.settings)
        self.mpc.goal = goal.copy()
        self._vias: dict[str, list[_Via]] = {}
        self._y, self._dy, self._ddy = y0.copy(), np.zeros(n), np.zeros(n)
        self._t = 0.0
        self._w: FloatArray | None = None
        self._solve_times: list[float] = []
        self._iterations: list[int] = []
        self._failures = 0
        self._statuses: dict[str, int] = {}
        self._max_slack = np.zeros((3, n))
        self._breaches = np.zeros(4, dtype=int)  # cycles outside the hard box: pos, vel, acc, any
        self._hard_lo, self._hard_hi = self.limits_.hard_lower, self.limits_.hard_upper
        return State(0.0, 0.0, y0.copy(), self._dy.copy(), self._ddy.copy())

    def _check_goal(self, goal: FloatArray) -> None:
        lim = self.limits_
        if np.any(goal < lim.hard_lower[0]) or np.any(goal > lim.hard_upper[0]):
            raise ValueError(
                f"goal {goal} lies outside the hard position limits "
                f"[{lim.hard_lower[0]}, {lim.hard_upper[0]}]: the MPC is infeasible"
            )

    def _horizon(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        H, h = self.mpc.horizon, self.mpc.horizon_dt
        p = self._pred
        p.s, p.sdot, p.sddot = self._phase.s, self._phase.sdot, self._phase.sddot
        s, sd, sdd = np.empty(H), np.empty(H), np.empty(H)
        for k in range(H):
            if k:
                p.step(h)
            s[k], sd[k], sdd[k] = p.s, p.sdot, p.sddot
        return s, sd, sdd

    def _executed_phase(self, dt: float) -> tuple[float, float, float]:
        """``(s, ṡ, s̈)`` after this control period: where the plant's next state is commanded."""
        p = self._pred
        p.s, p.sdot, p.sddot = self._phase.s, self._phase.sdot, self._phase.sddot
        p.step(dt)
        return p.s, p.sdot, p.sddot

    def _search(self, points: FloatArray) -> FloatArray:
        """Forward sequential nearest-point phase search on the reference (60 samples)."""
        lo = min(self._phase.s, 1.0)
        out = np.empty(points.shape[0])
        for j, y in enumerate(points):
            grid = np.linspace(lo, 1.0, 60)
            pos, _ = self.reference_generator.reference(grid, np.full(60, self._phase.sdot_d))
            lo = float(grid[int(np.argmin(np.linalg.norm(pos - y, axis=1)))])
            out[j] = lo
        return out

    def _apply_changes(self, changes: Changes) -> None:
        ref = self.reference_generator
        if changes.goal is not None:
            self._check_goal(changes.goal)
            ref.set_goal(changes.goal)
            self.mpc.goal = changes.goal.copy()
        for name in changes.removed:
            for j, v in enumerate(self._vias.pop(name, [])):
                if v.active:
                    ref.remove_via_point(f"{name}#{j}")
        for name, (pts, phases) in changes.added.items():
            ph = self._search(pts) if phases is None else phases
            self._vias[name] = [_Via(float(s), y.copy()) for s, y in zip(ph, pts, strict=True)]

    def _step(self, dt: float, changes: Changes) -> State:
        self._apply_changes(changes)
        ph = self._phase
        s, sd, sdd = ph.s, ph.sdot, ph.sddot
        ahead = self.lookahead * ph.sdot_d
        ref = self.reference_generator
        active: list[tuple[float, FloatArray]] = []
        for name, vias in self._vias.items():
            for j, v in enumerate(vias):
                if not v.active and v.s - ahead <= s <= v.s:
                    ref.add_via_point(f"{name}#{j}", v.s, v.y)
                    v.active = True
                if v.active and v.s >= s:
                    active.append((v.s, v.y))
        ref.update(dt)
        if s < 1.0:
            self._plan(s, sd, sdd, active, dt)
        ym, dym, ddym = self._command(s, sd, sdd)
        ddy = self.Kp * (ym - self._y) + self.Kd * (dym - self._dy) + ddym
        self._y = self._y + dt * self._dy
        self._dy = self._dy + dt * ddy
        ph.step(dt)
        self._t += dt
        ym, dym, ddym = self._command(ph.s, ph.sdot, ph.sddot)
        self._ddy = self.Kp * (ym - self._y) + self.Kd * (dym - self._dy) + ddym
        self._count_breaches()
        return State(self._t, ph.s, self._y.copy(), self._dy.copy(), self._ddy.copy())

    def _count_breaches(self) -> None:
        """Count this cycle in ``info["hard_limit_breaches"]`` if the plant left the hard box."""
        lo, hi, out = self._hard_lo, self._hard_hi, False
        for o, x in enumerate((self._y, self._dy, self._ddy)):
            if np.any(x < lo[o]) or np.any(x > hi[o]):
                self._breaches[o] += 1
                out = True
        self._breaches[3] += out

    def _plan(
        self, s: float, sd: float, sdd: float, active: list[tuple[float, FloatArray]], dt: float
    ) -> None:
        """Re-solve the MPC from the plant's state at ``(s, ṡ, s̈)``; keep the plan if it fails."""
        s_h, sd_h, sdd_h = self._horizon()
        pos, vel = self.reference_generator.reference(s_h, sd_h)
        sol = self.mpc.solve(
            s_h,
            sd_h,
            sdd_h,
            pos,
            vel,
            (s, sd, sdd, self._y, self._dy, self._ddy),
            active,
            period=sd * dt,
            executed=self._executed_phase(dt),
        )
        self._solve_times.append(sol.solve_time)
        self._iterations.append(sol.iterations)
        self._statuses[sol.status] = self._statuses.get(sol.status, 0) + 1
        if sol.ok:
            self._w = sol.w
            self._max_slack = np.maximum(self._max_slack, np.abs(sol.slack))
            return
        self._failures += 1
        if self.on_failure == "raise" or self._w is None:
            raise MPCFailure(
                f"{self.name}: kinematic-limits MPC failed at t = {self._t:.4g} s "
                f"(s = {s:.4g}): OSQP status '{sol.status}' -- limits infeasible?",
                sol.status,
                self._t,
            )

    def _command(self, s: float, sd: float, sdd: float) -> tuple[FloatArray, ...]:
        """``(y_mpc, ẏ_mpc, ÿ_mpc)``: the plan at ``(s, ṡ, s̈)``; the final state once ``s >= 1``."""
        if s >= 1.0:
            g = self.mpc.goal
            return g, np.zeros_like(g), np.zeros_like(g)
        assert self._w is not None
        return self.mpc.evaluate(self._w, s, sd, sdd)


class MPCDMPPlusPlus(LimitedVariant):
    """DMP++ feeding the kinematic-limits MPC (paper Fig. 5, blue curve of Fig. 6)."""

    name = "mpc_dmp_pp"
    label = "DMP++ + MPC"

    def make_reference(self, params: dict[str, Any]) -> ReferenceGenerator:
        return DMPPlusPlusReference(**params)


class MPCClassical(LimitedVariant):
    """GMP with classical scaling feeding the kinematic-limits MPC (mustard curve of Fig. 6)."""

    name = "mpc_classical"
    label = "DMP (classical scaling) + MPC"

    def make_reference(self, params: dict[str, Any]) -> ReferenceGenerator:
        return ClassicalScalingReference(**params)
