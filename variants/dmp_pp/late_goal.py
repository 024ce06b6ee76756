"""DMP++ goal moves the paper's update cannot follow: a re-timed remainder (docs/method.md §5.13).

The paper's goal update (§5.9) replaces the value of the final-position
constraint.  Late in the motion the current-state constraints accumulated near
``s = 1`` pin the reference there: the replacement then moves the reference's
end only by the fraction ``f = phi(1)^T P phi(1) / eps_f`` of the requested
change, and what it does move it moves through a short stretch of phase,
with a large jump of the commanded acceleration.  After the end (``s = 1``) ``f``
tends to 0 and the goal is no longer followed at all.

The ``"retime"`` policy of :class:`~dmpbench.variants.dmp_pp.primitive.DMPPlusPlus`
predicts both effects before applying the update (:func:`paper_update_effect`)
and, when the update would leave the goal moves undelivered or jolt the acceleration,
re-times the rest of the motion instead: the part of the prior reference
(the demonstration's, not the adapted one) not yet executed, ``s in [s_now, 1]``,
becomes the prior reference of a new
execution over the whole phase ``[0, 1]`` (:func:`remainder_weights`), which
starts from the current state and ends at the new goal, with a duration long
enough to keep its peak acceleration within the demonstrated one
(:func:`retime_duration`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..compiled.jit import jit
from ..core.inputs import FloatArray
from ..core.kernels import GaussianBasis, least_squares_weights
from ..core.rls import rls_update, symmetric_product

#: One batch of constraints ``(H (N, m), Z (m, n), r (m,))`` for :func:`~.rls.rls_update`.
Batch = tuple[FloatArray, FloatArray, FloatArray]

#: The two late-goal policies of DMP++: re-time the remainder, or the paper's update only.
LATE_GOAL_POLICIES = ("retime", "paper")


#: A goal update whose acceleration jump, or the rise it causes in the reference's peak
#: acceleration, exceeds ``(ACCELERATION_MARGIN - 1) * a_ref`` above ``a_ref`` is re-timed.
ACCELERATION_MARGIN = 1.5


#: Verdicts of :func:`paper_update_effect`: the update is applied (``FOLLOWS``) or the
#: remainder is re-timed because it would leave goal moves undelivered, or make the
#: commanded acceleration jump, or raise the reference's peak acceleration ahead.
FOLLOWS, MISS, JUMP, PEAK = 0, 1, 2, 3

#: Indices of ``limits`` in :func:`paper_update_effect`.
LIMIT_EPS_FINAL, LIMIT_TOL, LIMIT_A_REF, LIMIT_P0_MAX = 0, 1, 2, 3


@jit
def _task_norm(v: FloatArray, KsT: FloatArray, identity: bool) -> float:
    """``||K_s v||`` of an ``n``-vector (``v @ K_s^T``; ``||v||`` for ``K_s = I``)."""
    n = v.shape[0]
    acc = 0.0
    for j in range(n):
        x = v[j]
        if not identity:
            x = 0.0
            for i in range(n):
                x += v[i] * KsT[i, j]
        acc += x * x
    return math.sqrt(acc)


@jit
def _peak_rows(A: FloatArray, KsT: FloatArray, identity: bool) -> float:
    """Largest ``||K_s a_j||`` over the rows ``a_j`` of ``A`` (0 for no rows)."""
    peak = 0.0
    for j in range(A.shape[0]):
        peak = max(peak, _task_norm(A[j], KsT, identity))
    return peak


@jit
def paper_update_effect(
    W: FloatArray,
    P: FloatArray,
    phi1: FloatArray,
    dz: FloatArray,
    undelivered: FloatArray,
    cur: FloatArray,
    coeffs: tuple[float, float, float],
    rows: FloatArray,
    row_norm: float,
    KsT: FloatArray,
    identity: bool,
    limits: FloatArray,
    Ph: FloatArray,
    left: FloatArray,
) -> int:
    """Predict the final-position replacement ``W += P phi(1) dz^T / eps_f`` without applying it.

    It moves the reference's end by ``f dz`` with ``f = phi(1)^T P phi(1) / eps_f``
    (so ``(1 - f) dz`` of the move is not delivered), the commanded acceleration
    now by ``c^T [phi; phi'; phi''] P phi(1) dz / eps_f`` and the reference's
    accelerations ahead by ``rows P phi(1) dz / eps_f``.  The update is re-timed
    (docs/method.md §5.13) when

    * ``MISS``: the undelivered part of the goal moves, this one's included,
      exceeds ``tol`` (task space).  Only moves count: a reference end held away
      from the goal by other constraints (a via-point at the end) never triggers;
    * ``JUMP``: the commanded acceleration jumps by more than
      ``(ACCELERATION_MARGIN - 1) * a_ref``;
    * ``PEAK``: the reference's peak acceleration over the rest of the motion
      rises by more than that above ``max(peak before, a_ref)``.  Its rise is at most
      ``max_j ||row_j|| ||P phi(1)|| |K_s dz| / eps_f`` (Cauchy-Schwarz), and
      ``||P phi(1)||^2 <= lambda_max(P_0) phi(1)^T P phi(1)`` because ``P <= P_0``
      (constraints only shrink ``P``; a removal restores an earlier ``P``).  Only
      when that bound exceeds the margin are ``||rows P phi(1)||_2`` (at least
      ``max_j |row_j P phi(1)|``) and then the peaks themselves evaluated.

    Parameters
    ----------
    W, P : numpy.ndarray
        Current weights (N, n) and inverse information matrix (N, N).
    phi1 : numpy.ndarray, shape (N,)
        Kernels at ``s = 1``.
    dz : numpy.ndarray, shape (n,)
        Change of the constraint's value (new minus old goal, weight space).
    undelivered : numpy.ndarray, shape (n,)
        Undelivered part of the earlier moves of this execution (weight space).
    cur : numpy.ndarray, shape (3, N)
        ``[phi; phi'; phi'']`` at the current phase.
    coeffs : tuple of float
        ``c = (K, D sdot + sddot, sdot^2)`` of eq. (1): the commanded acceleration is
        ``c^T cur W`` (before ``K_s``) plus terms that do not depend on ``W``.
    rows, row_norm : numpy.ndarray (M, N), float
        Rows whose products with ``W`` are the reference's accelerations over the
        rest of the motion (``phi'' sdot^2`` on its phases, and the phase tail's
        braking at ``s = 1``), and the largest row norm.
    KsT : numpy.ndarray, shape (n, n)
        ``K_s^T``; ``identity`` says ``K_s = I`` (the products are skipped).
    limits : numpy.ndarray, shape (4,)
        ``(eps_f, tol, a_ref, lambda_max(P_0))`` (indices ``LIMIT_*``): ε of the
        final-position constraint, the largest undelivered goal move accepted, the
        reference's own peak acceleration (at start) and the largest eigenvalue of
        the prior.
    Ph, left : numpy.ndarray, shapes (N,), (n,)
        Outputs: ``P phi(1)`` (reused by the replacement) and the undelivered moves
        after this one, ``undelivered + (1 - f) dz``.

    Returns
    -------
    int
        ``FOLLOWS`` (0), or why to re-time: ``MISS``, ``JUMP`` or ``PEAK``.
    """
    eps_f = limits[LIMIT_EPS_FINAL]
    a_ref = limits[LIMIT_A_REF]
    N = phi1.shape[0]
    n = dz.shape[0]
    symmetric_product(P, phi1, Ph)
    hPh = 0.0
    for i in range(N):
        hPh += phi1[i] * Ph[i]
    keep = 1.0 - hPh / eps_f
    for d in range(n):
        left[d] = undelivered[d] + keep * dz[d]
    margin = (ACCELERATION_MARGIN - 1.0) * a_ref
    if _task_norm(left, KsT, identity) > limits[LIMIT_TOL]:
        return MISS
    step_norm = _task_norm(dz, KsT, identity) / eps_f
    jump = 0.0
    for k in range(3):
        pk = 0.0
        for i in range(N):
            pk += cur[k, i] * Ph[i]
        jump += coeffs[k] * pk
    if abs(jump) * step_norm > margin:
        return JUMP
    M = rows.shape[0]
    bound = row_norm * math.sqrt(limits[LIMIT_P0_MAX] * max(hPh, 0.0)) * step_norm
    if M == 0 or bound <= margin:
        return FOLLOWS
    d_rows = np.empty(M)
    dd = 0.0
    for j in range(M):
        acc = 0.0
        for i in range(N):
            acc += rows[j, i] * Ph[i]
        d_rows[j] = acc
        dd += acc * acc
    if math.sqrt(dd) * step_norm <= margin:  # ||d||_2 >= max_j |d_j|
        return FOLLOWS
    before = np.empty((M, n))
    after = np.empty((M, n))
    for j in range(M):
        for d in range(n):
            acc = 0.0
            for i in range(N):
                acc += rows[j, i] * W[i, d]
            before[j, d] = acc
            after[j, d] = acc + d_rows[j] * (dz[d] / eps_f)
    if _peak_rows(after, KsT, identity) > max(_peak_rows(before, KsT, identity), a_ref) + margin:
        return PEAK
    return FOLLOWS


def remainder_weights(
    basis: GaussianBasis, W: FloatArray, s_from: float, grid: FloatArray
) -> FloatArray:
    """Weights whose reference on ``[0, 1]`` is the current one on ``[s_from, 1]``, stretched.

    ``W_r = argmin sum_j || W_r^T phi(sigma_j) - W^T phi(s_from + sigma_j (1 - s_from)) ||^2``
    on the phases ``grid`` (least squares, as the training of docs/method.md §1).  For
    ``s_from = 1`` the remainder is the constant end point.

    Parameters
    ----------
    basis : GaussianBasis
        The kernels.
    W : numpy.ndarray, shape (N, n)
        Current weights.
    s_from : float
        Phase the remainder starts at, in [0, 1].
    grid : numpy.ndarray, shape (M,)
        Phases ``sigma_j`` in [0, 1] of the fit.

    Returns
    -------
    numpy.ndarray, shape (N, n)
        ``W_r``.
    """
    targets = basis.values(s_from + grid * (1.0 - s_from)) @ W
    return least_squares_weights(basis.values(grid), targets)


def peak_acceleration(ddphi_grid: FloatArray, W: FloatArray, KsT: FloatArray | None) -> float:
    """``max_j || K_s W^T phi''(s_j) ||``: the reference's peak acceleration per unit phase speed².

    Multiplied by ``sdot^2 = 1/T^2`` it is the peak acceleration of a reference
    run at constant phase speed over ``T`` seconds.
    """
    A = np.ascontiguousarray(ddphi_grid @ W)
    n = A.shape[1]
    return float(
        _peak_rows(A, np.eye(n) if KsT is None else np.ascontiguousarray(KsT), KsT is None)
    )


def retime_duration(
    peak_at: Callable[[float], float],
    t_left: float,
    t_max: float,
    a_max: float,
    t_min: float = 0.0,
    iterations: int = 6,
) -> float:
    """The shortest duration (from ``t_left`` up to ``t_max``) whose plan keeps ``a_max``.

    ``peak_at(T)`` is the plan's peak phase acceleration (:func:`peak_acceleration`)
    for a remainder of ``T`` seconds, so ``peak_at(T) / T^2`` is its peak
    acceleration in time.  Starting from ``t_left`` (the nominal time left, or a
    tenth of ``t_max`` after the end), ``T`` is scaled by ``sqrt(peak / a_max)``
    until the plan keeps the bound (the phase-domain plan depends on ``T`` only
    through the initial velocity and acceleration, so this converges in a few
    rounds; it stops after ``iterations`` and never exceeds ``t_max``).

    Parameters
    ----------
    peak_at : callable
        ``T -> peak phase acceleration`` of the plan made for ``T``.
    t_left : float
        Nominal time left of the current motion (0 after its end).
    t_max : float
        Longest duration accepted (the whole motion's).
    a_max : float
        Acceleration bound (the reference's own peak at start).
    t_min : float
        Shortest duration the canonical system accepts
        (:meth:`~dmpbench.variants.core.canonical.CanonicalSystem.shortest_duration`).
    iterations : int
        Most rounds of the scaling.

    Returns
    -------
    float
        The remainder's duration in seconds.
    """
    T = min(max(t_left, 0.1 * t_max, t_min), max(t_max, t_min))
    for _ in range(iterations):
        ratio = peak_at(T) / (T * T * a_max)
        if ratio <= 1.0 + 1e-9 or T >= t_max:
            break
        T = min(T * math.sqrt(ratio) * 1.02, t_max)  # 2 % margin: the plan shifts with T
    return T


def plan_remainder(
    basis: GaussianBasis,
    W: FloatArray,
    P0: FloatArray,
    s_now: float,
    grid: FloatArray,
    endpoints: Callable[[float], Batch],
    via: list[Batch],
    ddphi_grid: FloatArray,
    KsT: FloatArray | None,
    timing: tuple[float, float, float, float],
) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    """The re-timed remainder of a DMP++ motion (docs/method.md §5.13).

    Parameters
    ----------
    basis, W, P0 : GaussianBasis, numpy.ndarray, numpy.ndarray
        Kernels, the prior weights of the current execution (``W_0``, or the
        previous remainder's ``W_r``: not the adapted weights, whose past goals and
        via-points must not outlive their removal) and the prior ``P_0``.
    s_now : float
        Current phase (clamped to [0, 1]).
    grid : numpy.ndarray
        Phases of the remainder's fit (:func:`remainder_weights`).
    endpoints : callable
        ``sdot -> batch`` of the init constraints (current state at 0, goal at 1)
        for a phase speed ``sdot``.
    via : list of batches
        The via-point constraints not yet passed, at their mapped phases.
    ddphi_grid : numpy.ndarray, shape (M, N)
        ``phi''`` on the prior grid (for the plan's peak acceleration).
    KsT : numpy.ndarray or None
        ``K_s^T`` (None for ``K_s = I``).
    timing : tuple of float
        ``(t_left, t_max, a_ref, t_min)`` of :func:`retime_duration`.

    Returns
    -------
    tuple
        ``(W_r, W, P, T)``: the remainder's prior weights, the weights and ``P``
        after its constraints, and its duration.
    """
    W_r = remainder_weights(basis, W, min(max(s_now, 0.0), 1.0), grid)

    def plan(T: float) -> tuple[FloatArray, FloatArray]:
        Wp, Pp = W_r.copy(), P0.copy()
        rls_update(Wp, Pp, *endpoints(1.0 / T))
        for batch in via:
            rls_update(Wp, Pp, *batch)
        return Wp, Pp

    t_left, t_max, a_ref, t_min = timing
    T = retime_duration(
        lambda T: peak_acceleration(ddphi_grid, plan(T)[0], KsT), t_left, t_max, a_ref, t_min
    )
    W_new, P_new = plan(T)
    return W_r, W_new, P_new, T
