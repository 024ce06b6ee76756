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

from ..compiled.rls import replace_value, rls_apply, rls_apply_satisfied
from ..interface import FloatArray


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
