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

from ..compiled.jit import jit
from ..core.canonical import PHASE_S, PHASE_SDDOT, PHASE_SDOT, phase_step
from ..core.inputs import FloatArray, integer
from ..core.kernels import GaussianBasis, gaussian_rows
from .bounds import KinematicLimits

_OK = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
#: Indices of the scalar settings in :attr:`KinematicLimitsMPC._cfg` (see :func:`qp_data`).
_C_QVEL, _C_QPOS, _C_REG, _C_FINAL, _C_VIA, _C_VIA_TOL, _C_TOL = 0, 1, 2, 3, 4, 5, 6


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
        for name in ("n_kernels", "horizon", "max_via", "max_iter"):  # the int fields
            object.__setattr__(self, name, integer(getattr(self, name), f"MPC setting '{name}'"))
        if self.horizon < 2:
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


# --------------------------------------------------------------------------- #
# the compiled cycle: phase prediction, regressors, the QP's data, the plant
# --------------------------------------------------------------------------- #
@jit
def time_rows(
    s: float,
    sdot: float,
    sddot: float,
    centers: FloatArray,
    basis: tuple[float, float, float, float, float],
    out: FloatArray,
) -> None:
    """``out`` (3, N) = ``φ, φ̇ = φ' ṡ, φ̈ = φ'' ṡ² + φ' s̈`` at one phase (docs/method.md §1, §7).

    Outside ``[s_min, s_max]`` ``φ`` is the first/last unit vector and ``φ̇ = φ̈ = 0``.

    Parameters
    ----------
    s, sdot, sddot : float
        Phase, phase speed and phase acceleration.
    centers : numpy.ndarray, shape (N,)
        Kernel centres.
    basis : tuple of float
        ``(h, eps, truncate, s_min, s_max)`` of the kernels (:func:`~.kernels.gaussian_rows`).
    out : numpy.ndarray, shape (3, N)
        Receives the rows.
    """
    h, eps, truncate, s_min, s_max = basis
    gaussian_rows(s, centers, h, eps, truncate, s_min, s_max, 2, out)
    for j in range(centers.shape[0]):
        d1 = out[1, j]
        out[2, j] = out[2, j] * sdot * sdot + d1 * sddot
        out[1, j] = d1 * sdot


@jit
def predict_phases(x: FloatArray, h: float, dt: float, out: FloatArray) -> None:
    """Horizon phases from the canonical-system state ``x`` (eq. (5), ``phase_step``).

    ``out[:, k] = (s, ṡ, s̈)`` after ``k`` steps of ``h`` for ``k < H`` (``k = 0``
    is the current phase), and ``out[:, H]`` after one control period ``dt``
    (the executed point); ``x`` is left unchanged.

    Parameters
    ----------
    x : numpy.ndarray
        :attr:`~.canonical.CanonicalSystem.x` of the running phase.
    h : float
        Horizon spacing [s].
    dt : float
        Control period [s].
    out : numpy.ndarray, shape (3, H + 1)
        Receives ``(s, ṡ, s̈)`` per column.
    """
    H = out.shape[1] - 1
    p = x.copy()
    for k in range(H):
        if k > 0:
            phase_step(p, h)
        out[0, k], out[1, k], out[2, k] = p[PHASE_S], p[PHASE_SDOT], p[PHASE_SDDOT]
    p[:] = x
    phase_step(p, dt)
    out[0, H], out[1, H], out[2, H] = p[PHASE_S], p[PHASE_SDOT], p[PHASE_SDDOT]


@jit
def qp_regressors(
    hz: FloatArray,
    ref_pos: FloatArray,
    ref_vel: FloatArray,
    goal: FloatArray,
    via: FloatArray,
    s: float,
    sdot: float,
    sddot: float,
    use_exec: bool,
    centers: FloatArray,
    basis: tuple[float, float, float, float, float],
    R: FloatArray,
    refs: FloatArray,
) -> None:
    """The time regressors and targets of this cycle's QP (module docstring; docs/method.md §7).

    ``R`` (3, N_h + 2 + max_via, N) receives :func:`time_rows` at the horizon phases
    ``hz[:, k]`` (``k < N_h``), at the executed point ``hz[:, N_h]`` (the first
    horizon point when ``use_exec`` is false), at the current phase
    ``(s, ṡ, s̈)`` (index ``N_h + 1``) and at the via-point phases ``via[v, 0]``
    with ``(ṡ, 0)`` (index ``N_h + 2 + v``).  ``refs`` (2, N_h, n) = the
    reference position and velocity, replaced by ``(g, 0)`` where ``s_k >= 1``.
    """
    H = ref_pos.shape[0]
    N = centers.shape[0]
    rows = np.empty((3, N))
    for k in range(H + 2 + via.shape[0]):
        if k <= H:
            kk = k if (k < H or use_exec) else 0
            time_rows(hz[0, kk], hz[1, kk], hz[2, kk], centers, basis, rows)
        elif k == H + 1:
            time_rows(s, sdot, sddot, centers, basis, rows)
        else:
            time_rows(via[k - H - 2, 0], sdot, 0.0, centers, basis, rows)
        for o in range(3):
            for j in range(N):
                R[o, k, j] = rows[o, j]
    for k in range(H):
        past = hz[0, k] >= 1.0
        for d in range(goal.shape[0]):
            refs[0, k, d] = goal[d] if past else ref_pos[k, d]
            refs[1, k, d] = 0.0 if past else ref_vel[k, d]


@jit
def qp_data(
    HvHv: FloatArray,
    HvV: FloatArray,
    HpHp: FloatArray,
    HpY: FloatArray,
    R: FloatArray,
    state: FloatArray,
    via: FloatArray,
    goal: FloatArray,
    s: float,
    via_release: float,
    final_release: float,
    use_exec: bool,
    relax_current: bool,
    max_via: int,
    fin: FloatArray,
    limits: FloatArray,
    cfg: FloatArray,
    W: FloatArray,
    idx: np.ndarray,
    out: FloatArray,
) -> None:
    """This cycle's QP data ``out = [q | l | u | P_x | A_x]`` (module docstring; docs/method.md §7).

    From the regressors ``R`` of :func:`qp_regressors` and the products of the
    horizon's rows ``H_v = R[1, :N_h]``, ``H_p = R[0, :N_h]`` with themselves
    and the targets (``HvHv = H_vᵀ H_v``, ``HvV = H_vᵀ ẏ_s``, ``HpHp``, ``HpY``),
    the cost's kernel block per DoF is ``P_w = c q_v H_vᵀH_v + P_final + ρ I
    + c q_p H_pᵀH_p + Σ_v c_v φ(s_v) φ(s_v)ᵀ`` and ``q_w = -c q_v H_vᵀ ẏ_s
    - c q_p H_pᵀ y_s - c_g φ(1) gᵀ - Σ_v c_v φ(s_v) y_vᵀ`` (entering as
    ``P = 2 P_w``, ``q = 2 q_w``).  The rows per DoF (limits at the ``N_h + 1``
    points per order, final state, current state ``state`` (3, n) = ``(y, ẏ, ÿ)``,
    up to ``max_via`` via-points ``via`` (k, 1 + n) rows ``[s_v, y_v]`` sorted
    by phase; a via box released once ``s_v - s < via_release``, the final box
    once ``1 - s < final_release``) go into ``A`` with their bounds.

    ``W`` ((n_x + m), n_x) holds the dense ``P`` over ``A`` (their fixed slack
    parts, and the slack box bounds in ``out``, are left as they are); ``P_x``
    and ``A_x`` are ``W`` gathered at ``idx`` (2, nnz): the CSC order of the
    sparsity patterns.  ``fin`` (3 + N, N) is ``[φ, φ̇, φ̈](1)`` over
    ``P_final``; ``cfg`` holds ``c q_v, c q_p, ρ, c_g, c_v, via_tol, final_tol (3)``
    (``c`` the quadrature weight of a horizon point); ``limits`` (2, 3, n) the
    soft lower and upper limits per order.
    """
    H = R.shape[1] - 2 - max_via  # R: horizon, executed point, current phase, max_via points
    L = H + 1
    N = R.shape[2]
    n = goal.shape[0]
    nx = W.shape[1]
    m = W.shape[0] - nx
    rows_per_dof = 3 * L + 6 + 3 * max_via
    inf = np.inf
    cqv, cqp, reg = cfg[_C_QVEL], cfg[_C_QPOS], cfg[_C_REG]
    cg, cv, vtol = cfg[_C_FINAL], cfg[_C_VIA], cfg[_C_VIA_TOL]
    Pw = np.empty((N, N))
    qw = np.empty((N, n))
    for i in range(N):
        for j in range(N):
            Pw[i, j] = cqv * HvHv[i, j] + fin[3 + i, j] + (reg if i == j else 0.0)
        for d in range(n):
            qw[i, d] = -cqv * HvV[i, d]
    if cqp != 0.0:
        for i in range(N):
            for j in range(N):
                Pw[i, j] += cqp * HpHp[i, j]
            for d in range(n):
                qw[i, d] -= cqp * HpY[i, d]
    for i in range(N):
        for d in range(n):
            qw[i, d] -= cg * (fin[0, i] * goal[d])
    n_via = via.shape[0]
    kept = np.empty(max(n_via, 1), dtype=np.int64)  # via-points whose box is still imposed
    n_kept = 0
    for v in range(n_via):
        kv = L + 1 + v
        for i in range(N):
            pi = R[0, kv, i]
            for j in range(N):
                Pw[i, j] += cv * (pi * R[0, kv, j])
            for d in range(n):
                qw[i, d] -= cv * (pi * via[v, 1 + d])
        if via[v, 0] - s >= via_release:
            kept[n_kept] = v
            n_kept += 1
    q, lo, up = out[:nx], out[nx : nx + m], out[nx + m : nx + 2 * m]
    tol_on = 1.0 - s >= final_release
    for d in range(n):
        b = nx + d * rows_per_dof  # the DoF's first row of A in W
        c0 = d * N
        for i in range(N):
            for j in range(N):
                W[c0 + i, c0 + j] = 2.0 * Pw[i, j]
            q[c0 + i] = 2.0 * qw[i, d]
        for o in range(3):  # limits at the horizon points and the executed point
            r = b + o * L
            lo_o, up_o = limits[0, o, d], limits[1, o, d]
            for k in range(L):
                for j in range(N):
                    W[r + k, c0 + j] = R[o, k, j]
                lo[r - nx + k] = lo_o
                up[r - nx + k] = up_o
            if relax_current:  # k = 0 is pinned by the state equality
                x_now = state[o, d]
                lo[r - nx] = min(lo_o, x_now)
                up[r - nx] = max(up_o, x_now)
            if not use_exec:
                lo[r - nx + H] = -inf
                up[r - nx + H] = inf
        r = b + 3 * L  # final state
        for o in range(3):
            for j in range(N):
                W[r + o, c0 + j] = fin[o, j]
            target = goal[d] if o == 0 else 0.0
            tol = cfg[_C_TOL + o] if tol_on else inf
            lo[r - nx + o] = target - tol
            up[r - nx + o] = target + tol
        r = b + 3 * L + 3  # current state
        for o in range(3):
            for j in range(N):
                W[r + o, c0 + j] = R[o, L, j]
            lo[r - nx + o] = state[o, d]
            up[r - nx + o] = state[o, d]
        for jv in range(max_via):
            r = b + 3 * L + 6 + 3 * jv
            if jv < n_kept:
                v = kept[jv]
                for o in range(3):
                    for j in range(N):
                        W[r + o, c0 + j] = R[o, L + 1 + v, j]
                yv = via[v, 1 + d]
                lo[r - nx], up[r - nx] = yv - vtol, yv + vtol
                for o in range(1, 3):
                    lo[r - nx + o] = limits[0, o, d]
                    up[r - nx + o] = limits[1, o, d]
            else:
                for o in range(3):
                    for j in range(N):
                        W[r + o, c0 + j] = 0.0
                    lo[r - nx + o] = -inf
                    up[r - nx + o] = inf
    base = nx + 2 * m
    for k in range(idx.shape[1]):
        out[base + k] = W[idx[0, k], idx[1, k]]


@jit
def solution_check(x: FloatArray, nw: int, bound: FloatArray) -> int:
    """Check an OSQP solution ``x``: 0 if admissible, 1 if not finite, 2 if a slack is too large.

    Parameters
    ----------
    x : numpy.ndarray, shape (n_x,)
        OSQP's primal solution: the weights, then the slacks ``σ`` (order-major).
    nw : int
        Number of weights.
    bound : numpy.ndarray, shape (3 n,)
        ``σ̄`` plus the tolerance, flattened like ``σ``: ``|σ| <= bound`` is admissible.

    Returns
    -------
    int
    """
    for k in range(x.shape[0]):
        if not math.isfinite(x[k]):
            return 1
    for k in range(bound.shape[0]):
        if abs(x[nw + k]) > bound[k]:
            return 2
    return 0


@jit
def plant_euler(
    state: FloatArray,
    cmd: FloatArray,
    phase: FloatArray,
    dt: float,
    kp: float,
    kd: float,
    centers: FloatArray,
    basis: tuple[float, float, float, float, float],
    rows: FloatArray,
) -> bool:
    """Euler step of the plant and the phase (docs/method.md §7), in place.

    ``ÿ = K_p (y_mpc - y) + K_d (ẏ_mpc - ẏ) + ÿ_mpc`` with the command ``cmd``
    (3, n) = ``(y_mpc, ẏ_mpc, ÿ_mpc)``; ``y += dt ẏ``, ``ẏ += dt ÿ`` in
    ``state`` (3, n); the phase state steps by ``dt``
    (:func:`~.canonical.phase_step`).  Returns whether the new phase has
    ``s < 1``, and then ``rows`` (3, N) = :func:`time_rows` there.
    """
    for d in range(state.shape[1]):
        y, dy = state[0, d], state[1, d]
        ddy = kp * (cmd[0, d] - y) + kd * (cmd[1, d] - dy) + cmd[2, d]
        state[0, d] = y + dt * dy
        state[1, d] = dy + dt * ddy
    phase_step(phase, dt)
    if phase[PHASE_S] >= 1.0:
        return False
    time_rows(phase[PHASE_S], phase[PHASE_SDOT], phase[PHASE_SDDOT], centers, basis, rows)
    return True


@jit
def plant_finish(
    state: FloatArray,
    cmd: FloatArray,
    kp: float,
    kd: float,
    hard: FloatArray,
    breaches: np.ndarray,
) -> None:
    """``ÿ = K_p (y_mpc - y) + K_d (ẏ_mpc - ẏ) + ÿ_mpc`` at the new state; count a hard-box breach.

    ``state`` (3, n) gets its ``ÿ`` from the command ``cmd`` (3, n) at the new
    phase; a state outside the hard box ``hard`` (2, 3, n) increments
    ``breaches`` per order and (index 3) once for any order.
    """
    n = state.shape[1]
    for d in range(n):
        state[2, d] = kp * (cmd[0, d] - state[0, d]) + kd * (cmd[1, d] - state[1, d]) + cmd[2, d]
    out = False
    for o in range(3):
        bad = False
        for d in range(n):
            if state[o, d] < hard[0, o, d] or state[o, d] > hard[1, o, d]:
                bad = True
        if bad:
            breaches[o] += 1
            out = True
    if out:
        breaches[3] += 1


class KinematicLimitsMPC:
    """The QP of the module docstring, built once and updated in place every cycle.

    Each cycle's data (``q``, ``l``, ``u`` and the values of ``P`` and ``A``) are
    computed by :meth:`prepare` (the compiled :func:`qp_regressors` and
    :func:`qp_data` around two BLAS products) and handed to OSQP with
    ``update(q=..., l=..., u=..., Px=..., Ax=...)``; OSQP is warm-started from
    the previous primal/dual solution.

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
        nx, m = self.nx, self.m
        # the dense P over A (qp_data writes their kernel blocks; the slack parts are fixed)
        self._W = np.zeros((nx + m, nx))
        P, A = self._W[:nx], self._W[nx:]
        # constant parts: slack columns of the limit rows, slack box rows, slack cost
        for d in range(n):
            base = d * self.rows_per_dof
            for o in range(3):
                A[base + o * L : base + (o + 1) * L, self.nw + o * n + d] = -1.0
        for j in range(3 * n):
            A[self._r_box + j, self.nw + j] = 1.0
        slack_w = H * self.point_weight * np.repeat(np.asarray(cfg.slack_cost, dtype=float), n)
        P[self.nw :, self.nw :] = np.diag(2.0 * (slack_w + cfg.regularization))
        phi1, d1, d2 = self.basis.derivatives(1.0)
        final_rows = np.vstack([phi1, d1 * sdot_d, d2 * sdot_d * sdot_d])
        fc = np.asarray(cfg.final_cost, dtype=float)
        self._fin = np.vstack([final_rows, final_rows.T @ (fc[:, None] * final_rows)])
        # sparsity: dense kernel blocks, fixed for the whole run
        pattern_A = A != 0
        for d in range(n):
            base = d * self.rows_per_dof
            pattern_A[base : base + self.rows_per_dof, d * N : (d + 1) * N] = True
        pattern_P = np.zeros((nx, nx), dtype=bool)
        for d in range(n):
            pattern_P[d * N : (d + 1) * N, d * N : (d + 1) * N] = True
        pattern_P[self.nw :, self.nw :] = np.eye(3 * n, dtype=bool)
        pattern_P = np.triu(pattern_P)
        P_rows, P_cols = self._csc_index(pattern_P)
        A_rows, A_cols = self._csc_index(pattern_A)
        # where P_x and A_x are read from W, in CSC order
        self._idx = np.array(
            [np.concatenate([P_rows, nx + A_rows]), np.concatenate([P_cols, A_cols])]
        )
        self._A_csc = sp.csc_matrix(pattern_A.astype(float))
        self._P_csc = sp.csc_matrix(pattern_P.astype(float))
        # the cycle's data [q | l | u | P_x | A_x], written by qp_data; the solver gets views
        nP = P_rows.size
        self._out = np.zeros(nx + 2 * m + nP + A_rows.size)
        self._q = self._out[:nx]
        self._l = self._out[nx : nx + m]
        self._u = self._out[nx + m : nx + 2 * m]
        self._Px = self._out[nx + 2 * m : nx + 2 * m + nP]
        self._Ax = self._out[nx + 2 * m + nP :]
        sl = limits.slack.ravel()  # order-major, matches the slack columns
        self._l[self._r_box :] = -sl
        self._u[self._r_box :] = sl
        self._slack_bound = sl + cfg.slack_violation_tol
        self._limits = np.stack([limits.lower, limits.upper])
        c = self.point_weight
        self._cfg = np.array(
            [c * cfg.q_vel, c * cfg.q_pos, cfg.regularization, cfg.final_cost[0], cfg.via_cost,
             cfg.via_tol, *cfg.final_tol],
            dtype=float,
        )  # fmt: skip
        b = self.basis
        self._basis = (float(b.h), b.normalizer_eps, b.params[3], b.s_min, b.s_max)
        # time regressors of prepare(): horizon points, executed point, current phase, via-points
        self._R = np.zeros((3, H + 2 + V, N))
        self._refs = np.zeros((2, H, n))
        self._solver: osqp.OSQP | None = None
        self.goal = np.zeros(n)

    @property
    def current_rows(self) -> FloatArray:
        """Time regressors ``[φ, φ̇, φ̈]`` (3, N) at the current phase of the last :meth:`prepare`."""
        return self._R[:, self.horizon + 1]

    @staticmethod
    def _csc_index(pattern: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = sp.csc_matrix(pattern.astype(float))
        cols = np.repeat(np.arange(pattern.shape[1]), np.diff(m.indptr))
        return m.indices.copy(), cols

    def regressors(
        self, s: FloatArray, sdot: FloatArray, sddot: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``φ, φ̇, φ̈`` in time at phases ``s`` (M,) with speeds/accelerations (M,).

        Returns
        -------
        tuple of numpy.ndarray
            Each (M, N) (compiled :func:`time_rows` per phase).
        """
        s, sdot, sddot = np.broadcast_arrays(
            *(np.asarray(a, dtype=float) for a in (s, sdot, sddot))
        )
        out = np.empty((s.size, 3, self.N))
        for k, (sk, vk, ak) in enumerate(zip(s.ravel(), sdot.ravel(), sddot.ravel(), strict=True)):
            time_rows(float(sk), float(vk), float(ak), self.basis.centers, self._basis, out[k])
        shape = (*s.shape, self.N)
        return out[:, 0].reshape(shape), out[:, 1].reshape(shape), out[:, 2].reshape(shape)

    def evaluate(
        self, w: FloatArray, s: float, sdot: float, sddot: float
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity, acceleration of the planned GMP ``w`` (N, n) at one phase.

        Raises
        ------
        ValueError
            Unless ``w`` has shape (N, n).
        """
        w = np.asarray(w, dtype=float)
        if w.shape != (self.N, self.n):
            raise ValueError(f"plan weights must have shape {(self.N, self.n)}, got {w.shape}")
        rows = np.empty((3, self.N))
        time_rows(float(s), float(sdot), float(sddot), self.basis.centers, self._basis, rows)
        out = self.command(w, rows)
        return out[0], out[1], out[2]

    @staticmethod
    def command(w: FloatArray, rows: FloatArray, out: FloatArray | None = None) -> FloatArray:
        """``[φᵀ w, φ̇ᵀ w, φ̈ᵀ w]`` (3, n): the plan ``w`` (N, n) at time regressors ``rows`` (3, N).

        Three vector-matrix products (BLAS), one per order, into ``out`` if given.
        """
        if out is None:
            out = np.empty((3, w.shape[1]))
        for o in range(3):
            np.matmul(rows[o], w, out=out[o])
        return out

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

        Raises
        ------
        ValueError
            If an array does not have the shape given above.
        """
        H, n = self.horizon, self.n
        hz = np.empty((3, H + 1))
        for k, a in enumerate((s_h, sdot_h, sddot_h)):
            a = np.asarray(a, dtype=float)
            if a.shape != (H,):
                raise ValueError(f"horizon phases must have shape ({H},), got {a.shape}")
            hz[k, :H] = a
            hz[k, H] = a[0] if executed is None else executed[k]
        s, sd, sdd, y, dy, ddy = current
        state = np.empty((3, n))
        for o, a in enumerate((y, dy, ddy)):
            state[o] = a  # broadcasts a scalar for n = 1; a wrong length raises
        self.prepare(
            hz, ref_pos, ref_vel, state, self.via_array(via), period, executed is not None,
            (float(s), float(sd), float(sdd)),
        )  # fmt: skip
        return self.solve_prepared()

    def via_array(self, via: list[tuple[float, FloatArray]]) -> FloatArray:
        """The via-point rows ``[s_v, y_v]`` the QP uses: the first ``max_via`` by phase.

        Parameters
        ----------
        via : list of (s_v, y_v)
            Active via-points (``y_v`` of shape (n,)).

        Returns
        -------
        numpy.ndarray, shape (k, 1 + n)
        """
        chosen = sorted(via, key=lambda v: v[0])[: self.cfg.max_via]
        out = np.empty((len(chosen), 1 + self.n))
        for k, (sv, yv) in enumerate(chosen):
            out[k, 0] = sv
            out[k, 1:] = yv
        return out

    def prepare(
        self,
        hz: FloatArray,
        ref_pos: FloatArray,
        ref_vel: FloatArray,
        state: FloatArray,
        via: FloatArray,
        period: float,
        has_executed: bool,
        phase: tuple[float, float, float] | None = None,
    ) -> None:
        """Compute this cycle's QP data for :meth:`solve_prepared`.

        The regressors (:func:`qp_regressors`), the products ``H_vᵀ H_v`` and
        ``H_vᵀ ẏ_s`` of the horizon's velocity rows (and the position ones if
        ``q_pos > 0``), the data (:func:`qp_data`).  The products are numpy's
        (BLAS): OSQP's result is sensitive to their last bits, and these are
        the ones the formulation was validated with.

        Parameters
        ----------
        hz : numpy.ndarray, shape (3, N_h + 1)
            ``(s, ṡ, s̈)`` at the horizon points, then at the executed point
            (:func:`predict_phases`).
        ref_pos, ref_vel : array_like, shape (N_h, n)
            Reference position and velocity at the horizon phases.
        state : numpy.ndarray, shape (3, n)
            The plant's ``(y, ẏ, ÿ)`` now.
        via : numpy.ndarray, shape (k, 1 + n)
            :meth:`via_array` of the active via-points.
        period : float
            Phase advance ``ṡ Δt`` of this control period (see :meth:`solve`).
        has_executed : bool
            Whether ``hz[:, -1]`` is the executed point (else its rows are inactive).
        phase : (s, ṡ, s̈), optional
            The current phase (default: the first horizon point ``hz[:, 0]``).

        Raises
        ------
        ValueError
            If an array does not have the shape given above (the compiled
            functions do not check indices).
        """
        cfg, H, n = self.cfg, self.horizon, self.n
        ref_pos = np.ascontiguousarray(ref_pos, dtype=float)
        ref_vel = np.ascontiguousarray(ref_vel, dtype=float)
        if ref_pos.shape != (H, n) or ref_vel.shape != (H, n):
            raise ValueError(
                f"reference position and velocity must have shape {(H, n)}, "
                f"got {ref_pos.shape} and {ref_vel.shape}"
            )
        if hz.shape != (3, H + 1) or state.shape != (3, n):
            raise ValueError(f"need phases (3, {H + 1}) and a state (3, {n}), got {hz.shape}, "
                             f"{state.shape}")  # fmt: skip
        if via.ndim != 2 or via.shape[1] != 1 + n or via.shape[0] > cfg.max_via:
            raise ValueError(
                f"via-point rows must be (k <= {cfg.max_via}, {1 + n}), got {via.shape}"
            )
        s, sd, sdd = (float(hz[0, 0]), float(hz[1, 0]), float(hz[2, 0])) if phase is None else phase
        use_exec = bool(has_executed and cfg.limit_executed_point)
        R, refs = self._R, self._refs
        qp_regressors(
            hz, ref_pos, ref_vel, self.goal, via, s, sd, sdd, use_exec, self.basis.centers,
            self._basis, R, refs,
        )  # fmt: skip
        Hv = R[1, :H]
        HvHv, HvV = Hv.T @ Hv, Hv.T @ refs[1]
        if cfg.q_pos:
            Hp = R[0, :H]
            HpHp, HpY = Hp.T @ Hp, Hp.T @ refs[0]
        else:
            HpHp, HpY = HvHv, HvV  # not read (q_pos = 0)
        release = cfg.release_boxes
        qp_data(
            HvHv, HvV, HpHp, HpY, R, state, via, self.goal, s,
            period if release else 0.0,
            max(self.kernel_spacing, period) if release else 0.0,
            use_exec, bool(cfg.relax_current_limits), int(cfg.max_via),
            self._fin, self._limits, self._cfg, self._W, self._idx, self._out,
        )  # fmt: skip

    def solve_prepared(self) -> MPCSolution:
        """Hand the data of :meth:`prepare` to OSQP and solve (warm-started).

        The first call sets the solver up; later ones
        ``update(q=..., l=..., u=..., Px=..., Ax=...)`` it (fixed sparsity).
        """
        cfg, n, N = self.cfg, self.n, self.N
        if self._solver is None:
            self._A_csc.data[:] = self._Ax
            self._P_csc.data[:] = self._Px
            self._solver = osqp.OSQP()
            self._solver.setup(
                self._P_csc,
                self._q,
                self._A_csc,
                self._l,
                self._u,
                eps_abs=cfg.eps_abs,
                eps_rel=cfg.eps_rel,
                max_iter=cfg.max_iter,
                warm_starting=True,
                polishing=cfg.polishing,
                eps_dual_inf=cfg.eps_dual_inf,
                verbose=False,
            )
        else:
            self._solver.update(q=self._q, l=self._l, u=self._u, Px=self._Px, Ax=self._Ax)
        t0 = time.perf_counter()
        res = self._solver.solve(raise_error=False)
        elapsed = time.perf_counter() - t0
        status = res.info.status_val
        x = res.x
        ok = status in _OK and x is not None
        check = solution_check(x, self.nw, self._slack_bound) if ok else 1
        if check == 1:
            ok = False
            x = np.full(self.nx, np.nan)
        w = x[: self.nw].reshape(n, N).T.copy()
        slack = x[self.nw :].reshape(3, n).copy()
        if check == 2:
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
