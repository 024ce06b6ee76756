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
from scipy.linalg import lapack

from .base import FloatArray

_gesv = lapack.dgesv  # LU solve; S may be indefinite when constraints are removed


def _gain(P: FloatArray, H: FloatArray, r: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``G = P H (H^T P H + diag(r))^-1`` and ``P H`` (eqs. (12c), (14c))."""
    PH = P @ H
    S = H.T @ PH
    m = S.shape[0]
    S.flat[:: m + 1] += r
    if m == 1:
        return PH / S[0, 0], PH
    _, _, Gt, info = _gesv(S, PH.T)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular innovation matrix S in the RLS update (info={info})")
    return Gt.T, PH


def _downdate_covariance(P: FloatArray, G: FloatArray, PH: FloatArray) -> None:
    """``P <- P - G H^T P`` (eqs. (12b), (14b)), kept symmetric."""
    P -= G @ PH.T
    P += P.T
    P *= 0.5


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
    """
    G, PH = _gain(P, H, r)
    W += G @ (Z - H.T @ W)
    _downdate_covariance(P, G, PH)


def rls_update_satisfied(P: FloatArray, H: FloatArray, r: FloatArray) -> None:
    """Add constraints the weights already meet (``Z = H^T W``): only ``P`` changes.

    With a zero residual eq. (14a) leaves ``W`` as it is; this is the case of
    DMP++'s current-state constraints, valued with the current weights.
    """
    G, PH = _gain(P, H, r)
    _downdate_covariance(P, G, PH)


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
    ``Ph`` is ``P h`` when the caller has computed it already.
    """
    W += np.outer(P @ h if Ph is None else Ph, dz / r)


def batch_solution(
    W0: FloatArray, P0: FloatArray, H: FloatArray, Z: FloatArray, r: FloatArray
) -> FloatArray:
    """Weights of the one-shot solution with every constraint at once (Theorem 2, eq. (35)).

    ``W = W0 + P0 H (R + H^T P0 H)^-1 (Z - H^T W0)``.
    """
    S = H.T @ P0 @ H + np.diag(r)
    return W0 + P0 @ H @ np.linalg.solve(S, Z - H.T @ W0)
