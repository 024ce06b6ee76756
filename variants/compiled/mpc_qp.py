"""The compiled part of the kinematic-limits MPC's cycle (docs/method.md §7).

Phase prediction on the horizon, the time regressors, the QP's data and the plant, called by
:class:`dmpbench.variants.kinematic_limits.mpc.KinematicLimitsMPC` and the limited variants.
The scalar settings reach :func:`qp_data` packed by :func:`qp_settings`, whose layout is
private to this module.
"""

from __future__ import annotations

import math

import numpy as np

from ..interface import FloatArray
from .basis import gaussian_rows
from .entry_points import (
    ARRAY1,
    ARRAY2,
    ARRAY3,
    BOOL,
    FLOAT,
    FLOAT_TUPLE5,
    INT,
    INT_ARRAY1,
    INT_ARRAY2,
    signature,
)
from .jit import jit
from .phase import PHASE_S, PHASE_SDDOT, PHASE_SDOT, phase_step

# positions of the scalar settings in the array of :func:`qp_settings`
_C_QVEL, _C_QPOS, _C_REG, _C_FINAL, _C_VIA, _C_VIA_TOL, _C_TOL = 0, 1, 2, 3, 4, 5, 6


def qp_settings(
    *,
    q_vel: float,
    q_pos: float,
    regularization: float,
    final_cost: float,
    via_cost: float,
    via_tol: float,
    final_tol: tuple[float, float, float],
) -> FloatArray:
    """The scalar settings of :func:`qp_data`, packed in the order it reads them."""
    packed = np.empty(_C_TOL + 3)
    packed[_C_QVEL], packed[_C_QPOS], packed[_C_REG] = q_vel, q_pos, regularization
    packed[_C_FINAL], packed[_C_VIA], packed[_C_VIA_TOL] = final_cost, via_cost, via_tol
    packed[_C_TOL : _C_TOL + 3] = final_tol
    return packed


@jit(signatures=(signature(FLOAT, FLOAT, FLOAT, ARRAY1, FLOAT_TUPLE5, ARRAY2),))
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


@jit(signatures=(signature(ARRAY1, FLOAT, FLOAT, ARRAY2),))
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


@jit(
    signatures=(
        signature(
            ARRAY2,
            ARRAY2,
            ARRAY2,
            ARRAY1,
            ARRAY2,
            FLOAT,
            FLOAT,
            FLOAT,
            BOOL,
            ARRAY1,
            FLOAT_TUPLE5,
            ARRAY3,
            ARRAY3,
        ),
    )
)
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
    """The time regressors and targets of this cycle's QP (docs/method.md §7).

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


@jit(
    signatures=(
        signature(
            ARRAY2,
            ARRAY2,
            ARRAY2,
            ARRAY2,
            ARRAY3,
            ARRAY2,
            ARRAY2,
            ARRAY1,
            FLOAT,
            FLOAT,
            FLOAT,
            BOOL,
            BOOL,
            INT,
            ARRAY2,
            ARRAY3,
            ARRAY1,
            ARRAY2,
            INT_ARRAY2,
            ARRAY1,
        ),
    )
)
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
    """This cycle's QP data ``out = [q | l | u | P_x | A_x]`` (docs/method.md §7).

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


@jit(signatures=(signature(ARRAY1, INT, ARRAY1),))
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


@jit(
    signatures=(
        signature(ARRAY2, ARRAY2, ARRAY1, FLOAT, FLOAT, FLOAT, ARRAY1, FLOAT_TUPLE5, ARRAY2),
    )
)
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


@jit(signatures=(signature(ARRAY2, ARRAY2, FLOAT, FLOAT, ARRAY3, INT_ARRAY1),))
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
