"""The recursive least-squares update primitive (paper eqs. (12)-(15), docs/method.md §5.5).

Given a batch of ``m`` constraints with regressor columns ``H`` (N, m), target
values ``Z`` (m, n) and variances ``r`` (m,) (``r > 0`` adds a constraint,
``r = -eps`` removes one added earlier with ``+eps``)::

    S = H^T P H + diag(r)                       (m x m)
    G = P H S^-1                                (eqs. (12c), (14c))
    W <- W + G (Z - H^T W)                      (eqs. (12a), (14a))
    P <- P - G H^T P                            (eqs. (12b), (14b))

One ``P`` (N, N) is shared by all DoFs.  Processing constraints in several
batches or in one gives the same result (RLS with block-diagonal R, paper
Theorems 2 and 5); :func:`batch_solution` is the one-batch form used to check it.
"""

from __future__ import annotations

import numpy as np

from ..compiled.jit import jit
from ..interface import FloatArray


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


@jit
def rls_apply(W: FloatArray, P: FloatArray, H: FloatArray, Z: FloatArray, r: FloatArray) -> int:
    """One batch of eqs. (12)/(14) on ``W`` and ``P`` in place; returns the solve's ``info``."""
    N, m = H.shape
    n = W.shape[1]
    Gt = np.empty((m, N))
    PHt = np.empty((m, N))
    info = rls_gain(P, H, r, Gt, PHt)
    if info != 0:
        return info
    E = np.empty((m, n))  # residual Z - H^T W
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
    rls_downdate(P, Gt, PHt)
    return 0


@jit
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
def replace_value(W: FloatArray, Ph: FloatArray, dz: FloatArray, r: float) -> None:
    """``W += P h dz^T / r``: the value of one active constraint moved by ``dz``."""
    for i in range(W.shape[0]):
        for d in range(W.shape[1]):
            W[i, d] += Ph[i] * (dz[d] / r)


def _raise_singular(info: int) -> None:
    if info != 0:
        raise np.linalg.LinAlgError(f"singular innovation matrix S in the RLS update (info={info})")


def rls_update(W: FloatArray, P: FloatArray, H: FloatArray, Z: FloatArray, r: FloatArray) -> None:
    """Apply one batch of constraints to ``W`` (N, n) and ``P`` (N, N) in place.

    Parameters
    ----------
    W : numpy.ndarray, shape (N, n)
        Weights, updated in place.
    P : numpy.ndarray, shape (N, N)
        Inverse information matrix, updated in place (kept symmetric).
    H : numpy.ndarray, shape (N, m)
        Regressor columns of the constraints.
    Z : numpy.ndarray, shape (m, n)
        Constraint values.
    r : numpy.ndarray, shape (m,)
        Per-constraint variances (negative to remove a constraint).

    Raises
    ------
    numpy.linalg.LinAlgError
        If the innovation matrix ``H^T P H + diag(r)`` is singular.
    TypeError, ValueError
        If ``W`` or ``P`` is not a writable C-contiguous float64 array, or a shape
        does not match (the compiled code does not check bounds).
    """
    N, n = _in_place(W, "W", 2).shape
    _in_place(P, "P", 2)
    Hc, Zc, rc = _c(H), _c(Z), _c(r)
    m = _shaped(Hc, "H", (N, -1)).shape[1]
    _shaped(P, "P", (N, N))
    _shaped(Zc, "Z", (m, n))
    _shaped(rc, "r", (m,))
    _raise_singular(rls_apply(W, P, Hc, Zc, rc))


def rls_update_satisfied(P: FloatArray, H: FloatArray, r: FloatArray) -> None:
    """Add constraints the weights already meet (``Z = H^T W``): only ``P`` changes.

    With a zero residual eq. (14a) leaves ``W`` as it is; this is the case of
    DMP++'s current-state constraints, valued with the current weights.
    ``P``, ``H`` and ``r`` are checked as in :func:`rls_update`.
    """
    N = _in_place(P, "P", 2).shape[0]
    Hc, rc = _c(H), _c(r)
    _shaped(P, "P", (N, N))
    m = _shaped(Hc, "H", (N, -1)).shape[1]
    _shaped(rc, "r", (m,))
    _raise_singular(rls_apply_satisfied(P, Hc, rc))


def replace_values(
    W: FloatArray,
    P: FloatArray,
    h: FloatArray,
    dz: FloatArray,
    r: float,
    Ph: FloatArray | None = None,
) -> None:
    """Change the value of one active constraint ``(h, z, r)`` to ``z + dz``, in place.

    Removing the constraint (``r -> -r``) and adding it back with the new value
    leaves ``P`` unchanged and moves the weights by ``P h dz^T / r``
    (information form of Theorems 2 and 5: ``P^-1`` keeps the term
    ``h h^T / r`` and only the data term ``h z^T / r`` changes).  This is the
    downdate/update pair of eqs. (12)-(15) for the final position in one exact
    rank-1 step, without the cancellation of a near-singular downdate.
    ``Ph`` is ``P h`` when the caller has computed it already.  Shapes and ``W``
    are checked as in :func:`rls_update`.
    """
    N, n = _in_place(W, "W", 2).shape
    Phc = _shaped(_c(P @ h if Ph is None else Ph), "P h", (N,))
    replace_value(W, Phc, _shaped(_c(dz), "dz", (n,)), float(r))


def _in_place(a: FloatArray, name: str, ndim: int) -> FloatArray:
    """``a`` itself, if the compiled code can update it in place (else a clear error)."""
    if not isinstance(a, np.ndarray) or a.dtype != np.float64:
        got = getattr(a, "dtype", type(a).__name__)
        raise TypeError(f"{name} must be a float64 numpy array (updated in place), got {got}")
    if a.ndim != ndim or not a.flags.c_contiguous or not a.flags.writeable:
        raise ValueError(
            f"{name} must be a writable C-contiguous array with {ndim} dimensions, "
            f"got shape {a.shape}"
        )
    return a


def _shaped(a: FloatArray, name: str, shape: tuple[int, ...]) -> FloatArray:
    """``a`` if its shape is ``shape`` (-1: any length), else ``ValueError`` naming both."""
    if a.ndim != len(shape) or any(w not in (-1, g) for g, w in zip(a.shape, shape, strict=True)):
        dims = ["m" if w == -1 else str(w) for w in shape]
        want = f"({dims[0]},)" if len(dims) == 1 else "(" + ", ".join(dims) + ")"
        raise ValueError(f"{name} must have shape {want}, got {a.shape}")
    return a


def _c(a: FloatArray) -> FloatArray:
    """``a`` as a C-contiguous float64 array (one compiled specialisation per rank)."""
    return np.ascontiguousarray(a, dtype=np.float64)


def batch_solution(
    W0: FloatArray, P0: FloatArray, H: FloatArray, Z: FloatArray, r: FloatArray
) -> FloatArray:
    """Weights of the one-shot solution with every constraint at once (Theorem 2, eq. (35)).

    ``W = W0 + P0 H (R + H^T P0 H)^-1 (Z - H^T W0)``.
    """
    S = H.T @ P0 @ H + np.diag(r)
    return W0 + P0 @ H @ np.linalg.solve(S, Z - H.T @ W0)
