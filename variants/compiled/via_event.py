"""DMP++'s via-point events, compiled: a group removed, a group searched and placed
(docs/method.md §5.10; docs/performance.md §4.2).

:class:`~dmpbench.variants.dmp_pp.via_placement.ViaPointPlacement` calls these on the event
cycles (a via-point group set or moved).  They compute what the Python path of the same
equations computed, bit for bit, in one call each:

* :func:`remove_group`: the downdate of a group's constraints with ``-eps`` (eq. (14));
* :func:`add_searched_group`: the backward phase search (:func:`search_backward`, the
  numbers of :func:`~.phase_search.gmp_search`, with the kernel values of every searched
  phase tabulated so that the products vectorise), the placement rule (points at an end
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

import math

import numpy as np

from ..interface import FloatArray
from .basis import gaussian_recurrence
from .dmp_pp_cycle import (
    C_H,
    C_IDENTITY,
    C_NEPS,
    C_SMAX,
    C_SMIN,
    C_TRUNC,
)
from .entry_points import ARRAY1, ARRAY2, FLOAT, INT, signature
from .jit import jit
from .phase_search import linspace_into
from .rls import rls_apply, rls_apply3, weighted_rows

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
def _kernel_table(
    grid: FloatArray, centers: FloatArray, cfg: FloatArray, clip: bool, T: FloatArray
) -> None:
    """``T[:, k] = phi(grid[k])`` (N, M): :func:`~.basis.gaussian_rows` of order 0, column-wise.

    The same operations per value (``psi`` by :func:`~.basis.gaussian_recurrence`, then
    truncation, ``S = eps + sum psi``, ``phi = psi / S``), with the sums over the kernels of
    all phases in one loop over rows, which vectorises over the phases.  ``clip``: the
    phase is clipped to ``[s_min, s_max]`` first (an untruncated basis).
    """
    N, M = T.shape
    h, eps, trunc = cfg[C_H], cfg[C_NEPS], cfg[C_TRUNC]
    s_min, s_max = cfg[C_SMIN], cfg[C_SMAX]
    dc = (centers[N - 1] - centers[0]) / (N - 1)
    q = math.exp(-2.0 * h * dc * dc)
    S = np.empty(M)
    outside = False
    for m in range(M):
        s = grid[m]
        if clip:
            s = min(max(s, s_min), s_max)
        S[m] = eps
        if s < s_min or s > s_max:
            outside = True
            S[m] = -1.0  # marks a unit-vector column
            for i in range(N):
                T[i, m] = 0.0
            continue
        gaussian_recurrence(s, centers, h, q, T[:, m])  # psi of this phase, its column
    if trunc > 0.0:  # psi >= 0 is never below a truncation of 0
        for i in range(N):
            row = T[i]
            for m in range(M):
                if row[m] < trunc:
                    row[m] = 0.0
    for i in range(N):
        row = T[i]
        for m in range(M):
            S[m] += row[m]
    for i in range(N):
        row = T[i]
        for m in range(M):
            row[m] = row[m] / S[m]
    if outside:
        for m in range(M):
            if S[m] < 0.0:
                for i in range(N):
                    T[i, m] = 0.0
                T[0 if grid[m] < s_min else N - 1, m] = 1.0


@jit(inline=True)
def task_norms(Y: FloatArray, n: int, KsT: FloatArray, identity: bool) -> None:
    """``Y[2 n, m] = ||K_s y_m||`` of the columns ``y_m`` of ``Y[:n]`` (``Y[n:2n]``: scratch).

    ``x_j = sum_i y_i KsT[i, j]`` from 0.0 (as :func:`~.late_goal.task_norm` sums it),
    then the squares summed over the coordinates in order and the square roots.
    """
    M = Y.shape[1]
    if not identity:
        for j in range(n):
            x = Y[n + j]
            for m in range(M):
                x[m] = 0.0
            for i in range(n):
                y = Y[i]
                c = KsT[i, j]
                for m in range(M):
                    x[m] += y[m] * c
    dist = Y[2 * n]
    for m in range(M):
        dist[m] = 0.0
    for j in range(n):
        x = Y[j] if identity else Y[n + j]
        for m in range(M):
            dist[m] += x[m] * x[m]
    for m in range(M):  # vectorised (sqrt is correctly rounded)
        dist[m] = math.sqrt(dist[m])


@jit
def _nearest(
    T: FloatArray, W: FloatArray, KsT: FloatArray, identity: bool, point: FloatArray, Y: FloatArray
) -> int:
    """The first ``k`` minimising ``||(W^T T[:, k] - point) K_s^T||`` (``nearest_row``'s rule).

    ``Y`` (2 n + 1, M) is scratch.  Each product is summed over the kernels in order, each
    norm over the coordinates, as :func:`~.phase_search.gmp_nearest` does, for all phases
    at once (vectorised over them).
    """
    M = T.shape[1]
    n = W.shape[1]
    weighted_rows(W, T, 0, Y)
    for j in range(n):
        y = Y[j]
        pj = point[j]
        for m in range(M):
            y[m] = y[m] - pj
    task_norms(Y, n, KsT, identity)
    dist = Y[2 * n]
    best, k_best = math.inf, 0
    for m in range(M):
        d = dist[m]
        if d != d:
            return m
        if d < best:
            best, k_best = d, m
    return k_best


@jit
def search_backward(
    W: FloatArray,
    centers: FloatArray,
    cfg: FloatArray,
    KsT: FloatArray,
    points: FloatArray,
    s_now: float,
    clip: bool,
    T: FloatArray,
    Y: FloatArray,
    phases: FloatArray,
    regressors: FloatArray,
) -> None:
    """DMP++'s backward phase search (docs/method.md §5.10) into ``phases`` (L,).

    For ``l = L..1`` the first nearest of ``M = T.shape[1]`` phases from ``s_hi`` down to
    ``s_now`` (``s_hi = 1``, then the phase found), distances in task space (``K_s``):
    the phases :func:`~.phase_search.gmp_search` finds on the same path, bit for bit.
    ``regressors`` (L, N) receives the kernel values of the phases found, ``phi(s_l)``
    (the table's column: :func:`~.basis.gaussian_rows`' numbers).  ``T`` (N, M) and
    ``Y`` (2 n + 1, M) are scratch.
    """
    N, M = T.shape
    grid = np.empty(M)
    identity = cfg[C_IDENTITY] != 0.0
    hi = 1.0
    for ell in range(points.shape[0] - 1, -1, -1):
        linspace_into(hi, s_now, grid)
        _kernel_table(grid, centers, cfg, clip, T)
        k = _nearest(T, W, KsT, identity, points[ell], Y)
        hi = grid[k]
        phases[ell] = hi
        for i in range(N):
            regressors[ell, i] = T[i, k]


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
