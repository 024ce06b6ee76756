"""Recursive least squares, compiled: one batch of eqs. (12)-(15) (docs/method.md §5.5).

The checked Python entry points are :func:`dmpbench.variants.core.rls.rls_update`,
:func:`~dmpbench.variants.core.rls.rls_update_satisfied` and
:func:`~dmpbench.variants.core.rls.replace_values`; the DMP++ cycle calls these
functions directly.
"""

from __future__ import annotations

import numpy as np

from ..interface import FloatArray
from .entry_points import ARRAY1, ARRAY2, FLOAT, signature
from .jit import jit


@jit
def _solve_small(S: FloatArray, B: FloatArray) -> int:
    """Solve ``S X = B`` in place of ``B`` (m, k) by LU with partial pivoting (``S`` destroyed).

    Returns 0, or ``j + 1`` when the ``j``-th pivot is exactly zero (LAPACK's
    ``info`` of ``dgesv``): ``S`` may be indefinite when constraints are removed.
    """
    m = S.shape[0]
    k = B.shape[1]
    for j in range(m):
        p = j
        for i in range(j + 1, m):
            if abs(S[i, j]) > abs(S[p, j]):
                p = i
        if S[p, j] == 0.0:
            return j + 1
        if p != j:
            for c in range(m):
                t = S[j, c]
                S[j, c] = S[p, c]
                S[p, c] = t
            for c in range(k):
                t = B[j, c]
                B[j, c] = B[p, c]
                B[p, c] = t
        for i in range(j + 1, m):
            f = S[i, j] / S[j, j]
            for c in range(j + 1, m):
                S[i, c] -= f * S[j, c]
            for c in range(k):
                B[i, c] -= f * B[j, c]
    for j in range(m - 1, -1, -1):
        for c in range(k):
            acc = B[j, c]
            for i in range(j + 1, m):
                acc -= S[j, i] * B[i, c]
            B[j, c] = acc / S[j, j]
    return 0


@jit
def symmetric_product(P: FloatArray, x: FloatArray, out: FloatArray) -> None:
    """``out = P x`` for a symmetric ``P``, as ``sum_j x_j P[j, :]``.

    Each entry is summed in the order of ``j`` (the same on every CPU), and the
    row updates vectorise without reassociating any sum.
    """
    for i in range(P.shape[1]):
        out[i] = 0.0
    for j in range(P.shape[0]):
        xj = x[j]
        for i in range(P.shape[1]):
            out[i] += xj * P[j, i]


@jit
def rls_gain(P: FloatArray, H: FloatArray, r: FloatArray, Gt: FloatArray, PHt: FloatArray) -> int:
    """``PH = P H`` and ``G = P H (H^T P H + diag(r))^-1`` (eqs. (12c), (14c)), transposed.

    ``P`` is symmetric (every update keeps it so).

    ``H`` is (N, m); ``Gt`` and ``PHt`` receive ``G^T`` and ``(P H)^T`` (m, N), whose
    rows the downdate reads contiguously.  Returns the ``info`` of the solve (0
    unless the innovation matrix is singular).
    """
    N, m = H.shape
    Ht = np.empty((m, N))
    for j in range(N):
        for k in range(m):
            Ht[k, j] = H[j, k]
    for k in range(m):
        symmetric_product(P, Ht[k], PHt[k])
    S = np.empty((m, m))
    for a in range(m):
        for b in range(m):
            sab = 0.0
            for j in range(N):
                sab += Ht[a, j] * PHt[b, j]
            S[a, b] = sab
        S[a, a] += r[a]
    if m == 1:
        for i in range(N):
            Gt[0, i] = PHt[0, i] / S[0, 0]
        return 0
    for k in range(m):
        for i in range(N):
            Gt[k, i] = PHt[k, i]
    return _solve_small(S, Gt)  # S Gt = (P H)^T


@jit
def rls_downdate(P: FloatArray, Gt: FloatArray, PHt: FloatArray) -> None:
    """``P <- P - G H^T P`` (eqs. (12b), (14b)), kept symmetric: ``P = (Q + Q^T) / 2``."""
    m, N = Gt.shape
    for i in range(N):
        for k in range(m):
            g = Gt[k, i]
            for j in range(N):
                P[i, j] -= g * PHt[k, j]
    for i in range(N):
        for j in range(i + 1, N):
            v = (P[i, j] + P[j, i]) * 0.5
            P[i, j] = v
            P[j, i] = v


@jit(signatures=(signature(ARRAY2, ARRAY2, ARRAY2, ARRAY2, ARRAY1),))
def rls_apply(W: FloatArray, P: FloatArray, H: FloatArray, Z: FloatArray, r: FloatArray) -> int:
    """One batch of eqs. (12)/(14) on ``W`` and ``P`` in place; returns the solve's ``info``."""
    N, m = H.shape
    Gt = np.empty((m, N))
    PHt = np.empty((m, N))
    info = rls_gain(P, H, r, Gt, PHt)
    if info != 0:
        return info
    weights_update(W, H, Z, Gt)
    rls_downdate(P, Gt, PHt)
    return 0


@jit(signatures=(signature(ARRAY2, ARRAY2, ARRAY1),))
def rls_apply_satisfied(P: FloatArray, H: FloatArray, r: FloatArray) -> int:
    """The constraints ``H`` with zero residual: only ``P`` changes (eq. (14b))."""
    N, m = H.shape
    Gt = np.empty((m, N))
    PHt = np.empty((m, N))
    info = rls_gain(P, H, r, Gt, PHt)
    if info == 0:
        rls_downdate(P, Gt, PHt)
    return info


@jit
def satisfied_symmetric(
    P: FloatArray, Ht: FloatArray, r: FloatArray, PHt: FloatArray, Gt: FloatArray, S: FloatArray
) -> int:
    """:func:`rls_apply_satisfied` of three constraints for an exactly symmetric ``P``.

    On the caller's scratch, with the same sums in the same order, so the same bits as
    :func:`rls_apply_satisfied` with ``H = Ht^T`` whenever ``P == P^T`` exactly (every
    update keeps it so, and ``P_0`` is symmetrized when made), but no temporaries and the
    downdate in one pass over contiguous rows: ``Q = P - G H^T P`` and
    ``P <- (Q + Q^T) / 2`` need, for row ``i``, ``Q[i, j] = P[i, j] - sum_k G[k, i] PH[k, j]`` and
    ``Q[j, i] = P[i, j] - sum_k G[k, j] PH[k, i]`` (``P[j, i] = P[i, j]``), each sum in
    the order of ``k``; ``(a + b) / 2`` is the same on both sides of the diagonal, and
    ``(Q[i, i] + Q[i, i]) / 2`` is ``Q[i, i]``.

    Parameters
    ----------
    P : numpy.ndarray, shape (N, N)
        Inverse information matrix, exactly symmetric, updated in place.
    Ht : numpy.ndarray, shape (3, N)
        Regressor rows ``H^T`` of the constraints.
    r : numpy.ndarray, shape (3,)
        Their variances.
    PHt, Gt, S : numpy.ndarray, shapes (3, N), (3, N), (3, 3)
        Scratch: ``(P H)^T``, ``G^T`` and the innovation matrix (overwritten).

    Returns
    -------
    int
        The solve's ``info`` (0 unless the innovation matrix is singular; ``P`` is
        then unchanged).
    """
    m, N = Ht.shape
    if m != 3:
        raise ValueError("satisfied_symmetric takes three constraints")
    weighted_rows(Ht.T, P, 0, PHt)  # PHt = H^T P, each sum over j in order
    # S = H^T P H + diag(r): nine sums in the order of j, side by side
    s00 = s01 = s02 = s10 = s11 = s12 = s20 = s21 = s22 = 0.0
    for j in range(N):
        a0, a1, a2 = Ht[0, j], Ht[1, j], Ht[2, j]
        b0, b1, b2 = PHt[0, j], PHt[1, j], PHt[2, j]
        s00 += a0 * b0
        s01 += a0 * b1
        s02 += a0 * b2
        s10 += a1 * b0
        s11 += a1 * b1
        s12 += a1 * b2
        s20 += a2 * b0
        s21 += a2 * b1
        s22 += a2 * b2
    S[0, 0], S[0, 1], S[0, 2] = s00 + r[0], s01, s02
    S[1, 0], S[1, 1], S[1, 2] = s10, s11 + r[1], s12
    S[2, 0], S[2, 1], S[2, 2] = s20, s21, s22 + r[2]
    for k in range(3):
        for i in range(N):
            Gt[k, i] = PHt[k, i]
    info = _solve_small(S, Gt)
    if info == 0:
        _downdate3(P, Gt, PHt)
    return info


@jit(inline=True)
def weighted_rows(W: FloatArray, T: FloatArray, first: int, out: FloatArray) -> None:
    """``out[j, m] = sum_i T[i, first + m] W[i, j]`` for the ``n`` columns of ``W``.

    Each sum over the kernels ``i`` in order, for all phases ``m`` at once (vectorised over
    them); at 3 DoF the three coordinates side by side, in one pass over the rows of ``T``.
    """
    N = T.shape[0]
    n = W.shape[1]
    M = T.shape[1] - first
    if n == 3:
        y0, y1, y2 = out[0], out[1], out[2]
        for m in range(M):
            y0[m] = 0.0
            y1[m] = 0.0
            y2[m] = 0.0
        for i in range(N):
            w0, w1, w2 = W[i, 0], W[i, 1], W[i, 2]
            row = T[i, first:]
            for m in range(M):
                t = row[m]
                y0[m] += t * w0
                y1[m] += t * w1
                y2[m] += t * w2
    else:
        for j in range(n):
            y = out[j]
            for m in range(M):
                y[m] = 0.0
            for i in range(N):
                w = W[i, j]
                row = T[i, first:]
                for m in range(M):
                    y[m] += row[m] * w


@jit
def _downdate3(P: FloatArray, Gt: FloatArray, PHt: FloatArray) -> None:
    """:func:`satisfied_symmetric`'s downdate for three constraints, row by row.

    Row ``i`` reads only itself (``P[j, i] = P[i, j]``), so it is rewritten in place.
    """
    N = P.shape[0]
    g0, g1, g2 = Gt[0], Gt[1], Gt[2]
    h0, h1, h2 = PHt[0], PHt[1], PHt[2]
    for i in range(N):
        gi0, gi1, gi2 = g0[i], g1[i], g2[i]
        hi0, hi1, hi2 = h0[i], h1[i], h2[i]
        row = P[i]
        for j in range(N):
            a = row[j]
            q_ij = ((a - gi0 * h0[j]) - gi1 * h1[j]) - gi2 * h2[j]
            q_ji = ((a - g0[j] * hi0) - g1[j] * hi1) - g2[j] * hi2
            row[j] = (q_ij + q_ji) * 0.5


@jit(inline=True)  # in rls_apply and rls_apply3: the loops where they were written
def weights_update(W: FloatArray, H: FloatArray, Z: FloatArray, Gt: FloatArray) -> None:
    """``W += G (Z - H^T W)`` (eqs. (12a), (14a)): the residual ``E = Z - H^T W``, then ``G E``."""
    N, m = H.shape
    n = W.shape[1]
    E = np.empty((m, n))
    for k in range(m):
        for d in range(n):
            acc = Z[k, d]
            for j in range(N):
                acc -= H[j, k] * W[j, d]
            E[k, d] = acc
    for i in range(N):
        for d in range(n):
            acc = 0.0
            for k in range(m):
                acc += Gt[k, i] * E[k, d]
            W[i, d] += acc


@jit
def rls_apply3(W: FloatArray, P: FloatArray, H: FloatArray, Z: FloatArray, r: FloatArray) -> int:
    """:func:`rls_apply` of three constraints ``H`` (N, 3) for an exactly symmetric ``P``.

    Its numbers (every update keeps ``P`` exactly symmetric): ``P`` by
    :func:`satisfied_symmetric` (the products in one pass over ``P``, the downdate and its
    symmetrisation in another), then ``W`` by :func:`weights_update` with the gain it
    left in its scratch (eq. (14a) reads the old ``W`` and ``G`` only, not ``P``).
    Returns the solve's ``info`` (``W`` and ``P`` unchanged unless 0).
    """
    N = P.shape[0]
    if H.shape[1] != 3:
        raise ValueError("rls_apply3 takes three constraints")
    work = np.empty((9, N))  # H^T, (P H)^T, G^T
    Ht = work[0:3]
    for j in range(N):
        for k in range(3):
            Ht[k, j] = H[j, k]
    info = satisfied_symmetric(P, Ht, r, work[3:6], work[6:9], np.empty((3, 3)))
    if info == 0:
        weights_update(W, H, Z, work[6:9])
    return info


@jit(signatures=(signature(ARRAY2, ARRAY1, ARRAY1, FLOAT),))
def replace_value(W: FloatArray, Ph: FloatArray, dz: FloatArray, r: float) -> None:
    """``W += P h dz^T / r``: the value of one active constraint moved by ``dz``."""
    for i in range(W.shape[0]):
        for d in range(W.shape[1]):
            W[i, d] += Ph[i] * (dz[d] / r)
