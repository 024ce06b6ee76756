"""The prediction of DMP++'s goal update late in the motion, compiled (docs/method.md §5.13).

:mod:`dmpbench.variants.dmp_pp.late_goal` re-times the remainder when
:func:`paper_update_effect` says the paper's update would not follow the goal.
"""

from __future__ import annotations

import math

import numpy as np

from ..interface import FloatArray
from .entry_points import ARRAY2, BOOL, signature
from .jit import jit
from .rls import symmetric_product

#: A goal update whose acceleration jump, or the rise it causes in the reference's peak
#: acceleration, exceeds ``(ACCELERATION_MARGIN - 1) * a_ref`` above ``a_ref`` is re-timed.
ACCELERATION_MARGIN = 1.5

#: Unit roundoff of float64: :func:`paper_update_effect`'s sufficient bounds carry
#: ``(4 N + 16) u`` of slack, above the rounding error of their sums of ``N`` products and
#: the few products after them, so that a bound computed in floating point never rounds
#: below the rise it bounds.
UNIT_ROUNDOFF = 2.0**-53


#: Verdicts of :func:`paper_update_effect`: the update is applied (``FOLLOWS``) or the
#: remainder is re-timed because it would leave goal moves undelivered, or make the
#: commanded acceleration jump, or raise the reference's peak acceleration ahead.
FOLLOWS, MISS, JUMP, PEAK = 0, 1, 2, 3


#: Indices of ``limits`` in :func:`paper_update_effect`.
LIMIT_EPS_FINAL, LIMIT_TOL, LIMIT_A_REF = 0, 1, 2


@jit
def task_norm(v: FloatArray, KsT: FloatArray, identity: bool) -> float:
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


@jit(signatures=(signature(ARRAY2, ARRAY2, BOOL),))
def peak_rows(A: FloatArray, KsT: FloatArray, identity: bool) -> float:
    """Largest ``||K_s a_j||`` over the rows ``a_j`` of ``A`` (0 for no rows)."""
    peak = 0.0
    for j in range(A.shape[0]):
        peak = max(peak, task_norm(A[j], KsT, identity))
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
      ``max_j ||row_j|| ||P phi(1)|| |K_s dz| / eps_f`` (Cauchy-Schwarz), ``O(N)``
      once ``P phi(1)`` is known.  Only when that bound exceeds the margin are
      ``||rows P phi(1)||_2`` (at least ``max_j |row_j P phi(1)|``) and then the
      peaks themselves evaluated.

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
    limits : numpy.ndarray, shape (3,)
        ``(eps_f, tol, a_ref)`` (indices ``LIMIT_*``): ε of the final-position
        constraint, the largest undelivered goal move accepted and the reference's
        own peak acceleration (at start).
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
    if task_norm(left, KsT, identity) > limits[LIMIT_TOL]:
        return MISS
    step_norm = task_norm(dz, KsT, identity) / eps_f
    jump = 0.0
    for k in range(3):
        pk = 0.0
        for i in range(N):
            pk += cur[k, i] * Ph[i]
        jump += coeffs[k] * pk
    if abs(jump) * step_norm > margin:
        return JUMP
    M = rows.shape[0]
    ph2 = 0.0
    for i in range(N):
        ph2 += Ph[i] * Ph[i]
    # the two bounds below are tight (Cauchy-Schwarz, ||d||_2 >= max |d_j|), so they get
    # slack against their own rounding: a tie with the margin goes to the full check
    slack = 1.0 + (4.0 * N + 16.0) * UNIT_ROUNDOFF
    if M == 0 or row_norm * math.sqrt(ph2) * step_norm * slack <= margin:
        return FOLLOWS
    d_rows = np.empty(M)
    dd = 0.0
    for j in range(M):
        acc = 0.0
        for i in range(N):
            acc += rows[j, i] * Ph[i]
        d_rows[j] = acc
        dd += acc * acc
    if math.sqrt(dd) * step_norm * slack <= margin:  # ||d||_2 >= max_j |d_j|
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
    if peak_rows(after, KsT, identity) > max(peak_rows(before, KsT, identity), a_ref) + margin:
        return PEAK
    return FOLLOWS
