"""DMP++'s via-point events, compiled: a group removed, a group searched and placed
(docs/method.md §5.10; docs/performance.md §4.2).

:class:`~dmpbench.variants.dmp_pp.via_placement.ViaPointPlacement` calls these on the event
cycles (a via-point group set or moved).  They compute what the Python path of the same
equations computed, bit for bit, in one call each:

* :func:`remove_group`: the downdate of a group's constraints with ``-eps`` (eq. (14));
* :func:`add_searched_group`: the backward phase search (:func:`~.via_search.search_backward`,
  the numbers of :func:`~.phase_search.gmp_search`), the placement rule (points at an end
  of their interval left out, the group refused when it would raise the reference's peak
  acceleration over the rest of the motion above the limit) and, when placed, the group's
  one constraint batch, applied by adopting the update the placement rule predicted.

The peak acceleration is the largest ``||K_s W^T phi''(s_j)|| sdot^2`` over the prior
grid's phases ``s_j >= s``, with ``W`` the weights after the update; it is summed here in
another order than numpy's product of the Python path, so it may differ from it in the
last bits, and a peak within :data:`NEAR_LIMIT` of the limit is left to the caller
(:data:`UNDECIDED`), which decides it as the Python path does.
"""

from __future__ import annotations

import numpy as np

from ..interface import FloatArray
from .dmp_pp_cycle import C_IDENTITY
from .entry_points import ARRAY1, ARRAY2, FLOAT, INT, signature
from .jit import jit
from .phase_distances import task_norms
from .rls import rls_apply, rls_apply3, weighted_rows
from .via_search import search_backward

#: :func:`add_searched_group` results besides the number of points placed (>= 0): the group
#: is refused (its peak acceleration is above the limit), or the peak is too near the limit
#: for another summation order to decide it (nothing changed).
REFUSED, UNDECIDED = -1, -2

#: Relative distance of a peak acceleration from the limit below which
#: :func:`add_searched_group` leaves the verdict to the caller.  Two summation orders
#: differ by up to about ``N eps sum|terms|``, usually ~1e-15 of the peak; only a sum with
#: heavy cancellation could differ by more (docs/method.md §5.10).
NEAR_LIMIT = 1e-9


@jit
def _peak_after(
    W: FloatArray, table: FloatArray, first: int, KsT: FloatArray, identity: bool
) -> float:
    """``max_j ||K_s W^T phi''(s_j)||`` over the columns ``j >= first`` of ``table`` (N, G).

    The sums of :func:`~.late_goal.task_norm` (over the coordinates, in order) for all
    columns at once, then the maximum in the order of the columns.
    """
    n = W.shape[1]
    M = table.shape[1] - first
    if M <= 0:
        return 0.0
    A = np.empty((2 * n + 1, M))  # W^T phi'', its K_s image, the norms (zeroed by rows)
    weighted_rows(W, table, first, A)
    task_norms(A, n, KsT, identity)
    dist = A[2 * n]
    peak = 0.0
    for m in range(M):
        peak = max(peak, dist[m])
    return peak


@jit(signatures=(signature(ARRAY2, ARRAY2, ARRAY2, ARRAY2, ARRAY1),))
def remove_group(W: FloatArray, P: FloatArray, H: FloatArray, Z: FloatArray, r: FloatArray) -> int:
    """Remove the constraints ``(H, Z, r)`` added earlier: eq. (14) with ``-r``.

    Returns the solve's ``info`` (0 unless the innovation matrix is singular).
    """
    m = r.shape[0]
    minus = np.empty(m)
    for k in range(m):
        minus[k] = -r[k]
    if m == 3:  # the usual group: the symmetric three-constraint batch, the same bits
        return rls_apply3(W, P, H, Z, minus)
    return rls_apply(W, P, H, Z, minus)


@jit(
    signatures=(
        signature(
            ARRAY2,
            ARRAY2,
            ARRAY1,
            ARRAY1,
            ARRAY2,
            ARRAY2,
            ARRAY2,
            ARRAY2,
            ARRAY1,
            ARRAY1,
            ARRAY1,
            FLOAT,
            INT,
            FLOAT,
            FLOAT,
            FLOAT,
        ),
    )
)
def add_searched_group(
    W: FloatArray,
    P: FloatArray,
    centers: FloatArray,
    cfg: FloatArray,
    KsT: FloatArray,
    zw: FloatArray,
    table: FloatArray,
    T: FloatArray,
    phases: FloatArray,
    inside: FloatArray,
    H: FloatArray,
    s: float,
    clip: int,
    eps_via: float,
    sd: float,
    limit: float,
) -> int:
    """A via-point group without phases: search, place and add it (docs/method.md §5.10).

    ``zw`` (L, n) are the points in weight space, ``s`` the current phase (searched from
    ``min(max(s, 0), 1)``).  Writes the searched phases to ``phases`` (L,), 1.0 or 0.0 to
    ``inside`` (L,) for the points strictly inside their search interval, and the
    regressors ``phi(s_l)`` of these ``k`` points to ``H[:N*k]`` (as an (N, k) array).  The
    group's peak acceleration after its update, ``peak sd^2`` over the prior grid's phases
    ``s_j >= s`` (``table`` (N + 1, G): ``phi''(s_j)`` in the columns, the phases in the last
    row), is compared with ``limit``; a group within it is added to ``W`` and ``P`` with ε
    ``eps_via`` per point (the update the prediction made, adopted).  ``T`` (N + 2 n + 1, M)
    is the search's scratch; ``clip`` (0 or 1): the basis is untruncated (phases clipped).

    Returns
    -------
    int
        ``k`` (the points added; 0 when none is inside), :data:`REFUSED`,
        :data:`UNDECIDED` (nothing changed) or ``-(info + 2)`` of a singular solve.
    """
    L, n = zw.shape
    N = W.shape[0]
    identity = cfg[C_IDENTITY] != 0.0
    s_now = min(max(s, 0.0), 1.0)
    regressors = np.empty((L, N))
    search_backward(W, centers, cfg, KsT, zw, s_now, clip != 0, T[:N], T[N:], phases, regressors)
    k = 0
    for ell in range(L):
        upper = phases[ell + 1] if ell + 1 < L else 1.0
        inside[ell] = 1.0 if s_now < phases[ell] < upper else 0.0
        k += int(inside[ell])
    if k == 0:
        return 0
    Hk = H[: N * k].reshape((N, k))
    Zk = np.empty((k, n))
    rk = np.full(k, eps_via)
    c = 0
    for ell in range(L):
        if inside[ell] != 0.0:
            for i in range(N):
                Hk[i, c] = regressors[ell, i]
            for j in range(n):
                Zk[c, j] = zw[ell, j]
            c += 1
    W2 = W.copy()  # the prediction, adopted when the group is placed
    P0 = P.copy()  # P is downdated in place, and restored if the group is not placed
    if k == 3:  # the usual group: the symmetric three-constraint batch, the same bits
        info = rls_apply3(W2, P, Hk, Zk, rk)
    else:
        info = rls_apply(W2, P, Hk, Zk, rk)
    if info != 0:  # (P unchanged)
        return -(info + 2)
    G = table.shape[1]
    first = 0  # numpy.searchsorted(grid, s): the first grid phase >= s
    while first < G and table[N, first] < s:
        first += 1
    if s != s:
        first = G
    peak = _peak_after(W2, table[:N], first, KsT, identity) * sd * sd
    verdict = k
    if abs(peak - limit) <= NEAR_LIMIT * limit:
        verdict = UNDECIDED
    elif not peak <= limit:  # NaN refused, as by the Python path
        verdict = REFUSED
    if verdict < 0:
        P[:, :] = P0
    else:
        W[:, :] = W2
    return verdict
