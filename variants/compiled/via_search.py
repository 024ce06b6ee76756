"""DMP++'s backward phase search for a via-point group, compiled (docs/method.md §5.10, §5.10.1).

:func:`search_backward` finds, for each point from the last to the first, the first of
``M`` equally spaced phases nearest to it on the current reference: the phases and
regressors :func:`~.phase_search.gmp_search` gives on the same path, bit for bit.  It
computes those distances exactly only where they can decide the answer: an approximate
evaluation of the kernel sums (:func:`approximate_sums`, recurrences along the phases and
the kernels, 8 ``exp`` per point instead of 3 per phase) gives every distance within
a proven bound (:func:`distance_error_bound`), and only the phases whose approximate
distance is within twice that bound of the smallest are evaluated as the full search
evaluates them (:func:`~.phase_distances.exact_distance`).  Cases outside the bound's
assumptions (a truncated basis, phases outside the centres, exponents beyond the normal
range, values that are not finite or too large) are searched in full.
"""

from __future__ import annotations

import math

import numpy as np

from ..interface import FloatArray
from .dmp_pp_cycle import C_H, C_IDENTITY, C_NEPS, C_SMAX, C_SMIN, C_TRUNC
from .jit import jit
from .phase_distances import exact_distance, full_nearest, task_norms
from .phase_search import linspace_into

#: The unit roundoff of float64, ``2^-53``.
UNIT_ROUNDOFF = 2.0**-53

#: Largest ``|x|`` of an ``exp(x)`` in :func:`approximate_sums`: its values and ratios stay
#: normal numbers (``exp(-700) ~ 1e-304``), so every relative error bound holds.
EXP_RANGE = 700.0

#: Largest magnitude of a weight, point or ``K_s`` entry for the pruned search: a
#: coordinate of a distance stays below ``2 n 1e120``, its square and the bound's product
#: far below the overflow threshold.
MAGNITUDE = 1e60

#: Largest share of the phases evaluated one by one: with more candidates (many near-equal
#: distances) the full search's table, vectorised over the phases, costs less.
MOST_CANDIDATES = 0.25

#: Smallest ``||K_s||_F ||A||`` (the scale of the distances) for the pruned search: below
#: it, values near the subnormal range would round by more than the bound's relative terms.
SMALLEST_SCALE = 1e-140


@jit
def approximate_sums(
    grid: FloatArray,
    centers: FloatArray,
    h: float,
    W: FloatArray,
    eps: float,
    Y: FloatArray,
    work: FloatArray,
) -> bool:
    """``Y[j] ~ sum_i psi_i W[i, j]`` and ``Y[2 n] ~ eps + sum_i psi_i`` on the phases of ``grid``.

    ``psi_i(s) = exp(-h (s - c_i)^2)`` by recurrences, never stored as a table.  With
    ``x_m = grid[0] + m δ - c_K`` (``K = N // 2``, ``δ`` the grid's step) the middle kernel's
    values follow ``psi_K(x_{m+1}) = psi_K(x_m) exp(-h δ (2 x_m + δ))``, each ratio the
    previous one times ``exp(-2 h δ^2)``; its neighbours' ratios to it,
    ``exp(±h Δc (2 x_m ∓ Δc))``, change by ``exp(±2 h Δc δ)`` from phase to phase; then the
    kernels above ``K`` and below it follow, one row of phases at a time, each row the
    previous one times its ratios (each ratio ``q = exp(-2 h Δc^2)`` times the last), summed
    as they come (vectorised over the phases).  Eight ``exp`` in all.  The relative error
    of each value is bounded in docs/method.md §5.10.1.  ``work`` (4, M) is scratch.

    Returns False (``Y`` unspecified) when an exponent would leave ``±EXP_RANGE``.
    """
    N, n = W.shape
    M = grid.shape[0]
    dc = (centers[N - 1] - centers[0]) / (N - 1)
    K = N // 2
    delta = (grid[M - 1] - grid[0]) / (M - 1)
    x0 = grid[0] - centers[K]
    x_max = max(abs(x0), abs(grid[M - 1] - centers[K]))
    reach = 2.0 + dc + abs(delta)  # |2 x + Δc|, |2 x + δ| <= reach for x in [-1, 1]
    if not (
        h * x_max * x_max <= EXP_RANGE
        and h * dc * reach <= EXP_RANGE
        and h * abs(delta) * reach <= EXP_RANGE
    ):
        return False
    start, up, down = work[0], work[1], work[2]  # psi_K, psi_{K+1}/psi_K, psi_{K-1}/psi_K
    p = math.exp(-h * x0 * x0)
    rho = math.exp(-h * delta * (2.0 * x0 + delta))
    gamma = math.exp(-2.0 * h * delta * delta)
    r_up = math.exp(h * dc * (2.0 * x0 - dc))
    r_down = math.exp(-h * dc * (2.0 * x0 + dc))
    b_up = math.exp(2.0 * h * dc * delta)
    b_down = math.exp(-2.0 * h * dc * delta)
    for m in range(M):
        start[m] = p
        up[m] = r_up
        down[m] = r_down
        p *= rho
        rho *= gamma
        r_up *= b_up
        r_down *= b_down
    S = Y[2 * n]
    for m in range(M):
        S[m] = eps + start[m]
    for j in range(n):
        y, w = Y[j], W[K, j]
        for m in range(M):
            y[m] = start[m] * w
    q = math.exp(-2.0 * h * dc * dc)
    _sum_rows(start, up, q, W, K + 1, N, 1, Y, work[3])
    _sum_rows(start, down, q, W, K - 1, -1, -1, Y, work[3])
    return True


@jit
def _sum_rows(
    start: FloatArray,
    ratio: FloatArray,
    q: float,
    W: FloatArray,
    first: int,
    stop: int,
    step: int,
    Y: FloatArray,
    cur: FloatArray,
) -> None:
    """The kernels ``first, first + step, ..`` (to ``stop``) of :func:`approximate_sums`.

    ``cur`` (M,) holds the row of kernel values, from ``start``; ``ratio`` is advanced.
    """
    n = W.shape[1]
    M = cur.shape[0]
    S = Y[2 * n]
    for m in range(M):
        cur[m] = start[m]
    if n == 3:
        y0, y1, y2 = Y[0], Y[1], Y[2]
        for i in range(first, stop, step):
            w0, w1, w2 = W[i, 0], W[i, 1], W[i, 2]
            for m in range(M):
                c = cur[m] * ratio[m]
                cur[m] = c
                ratio[m] *= q
                S[m] += c
                y0[m] += c * w0
                y1[m] += c * w1
                y2[m] += c * w2
    else:
        for i in range(first, stop, step):
            for m in range(M):
                c = cur[m] * ratio[m]
                cur[m] = c
                ratio[m] *= q
                S[m] += c
            for j in range(n):
                y, w = Y[j], W[i, j]
                for m in range(M):
                    y[m] += cur[m] * w


@jit
def kernel_error(N: int, M: int, h: float) -> float:
    """``e_psi``: the relative error of a kernel value, exact table or recurrences (§5.10.1).

    ``(2 M^2 + 2 M N + 2 N^2 + 4 M + 4 N + 8) u + 64 h u``: the roundings of the
    recurrences (quadratic in the number of steps along the phases and the kernels, ``exp``
    within one ulp) and of the exponents and positions (``2 h |s - c| Δ`` for a position
    error ``Δ`` of a few ``u``), with about a third to spare over the derivation.
    """
    u = UNIT_ROUNDOFF
    return (2 * M * M + 2 * M * N + 2 * N * N + 4 * M + 4 * N + 8) * u + 64.0 * h * u


@jit
def distance_scale(W: FloatArray, KsT: FloatArray, identity: bool, point: FloatArray) -> float:
    """``||K_s||_F ||A||`` with ``A_j = max_i |W_ij| + |p_j|``: a bound on every distance.

    ``A_j`` bounds ``|y_j - p_j|`` (``y = W^T phi`` with ``sum phi <= 1``).  NaN when a
    weight, coordinate or (unless ``identity``) ``K_s`` entry is not finite or not below
    :data:`MAGNITUDE`: then the search is not pruned.
    """
    N, n = W.shape
    a2 = 0.0
    bounded = True  # every magnitude finite and below MAGNITUDE (False for NaN)
    for j in range(n):
        w_abs = 0.0
        for i in range(N):
            w = abs(W[i, j])
            bounded = bounded and w < MAGNITUDE
            w_abs = max(w_abs, w)
        a = w_abs + abs(point[j])
        bounded = bounded and abs(point[j]) < MAGNITUDE
        a2 += a * a
    k2 = 0.0  # ||K_s||_F^2
    if identity:
        k2 = float(n)
    else:
        for i in range(n):
            for j in range(n):
                k = KsT[i, j]
                bounded = bounded and abs(k) < MAGNITUDE
                k2 += k * k
    return math.sqrt(k2 * a2) if bounded else math.nan


@jit
def distance_error_bound(scale: float, N: int, n: int, M: int, h: float) -> float:
    """A bound on ``|d~_m - d_m|``: approximate against exact distance (docs/method.md §5.10.1).

    Both the exact table and :func:`approximate_sums` give each ``psi_i`` within a
    relative ``e_psi`` (:func:`kernel_error`) of ``exp(-h (s - c_i)^2)``; the normalised
    values, the products, the differences, the ``K_s`` product and the norm add their
    rounding, each relative to ``scale`` (:func:`distance_scale`).  The bound is twice the
    sum of these terms, plus ``4 sqrt(n 2^-1074)`` for a sum of squares rounded below the
    normal range.
    """
    u = UNIT_ROUNDOFF
    eta = 2.02 * (2.0 * kernel_error(N, M, h) + (2 * N + 3) * u)
    # a sum of squares below the normal range is off by up to n 2^-1075 absolute, its
    # square root by sqrt(n 2^-1075): twice that for each of the two distances
    return 2.0 * 1.01 * scale * (eta + (4 * n + 7) * u) + 4.0 * math.sqrt(n * 2.0**-1074)


@jit
def approximate_distances(
    Y: FloatArray, KsT: FloatArray, identity: bool, point: FloatArray
) -> None:
    """``Y[2 n, m] = ||(Y[:n, m] / Y[2 n, m] - point) K_s^T||``: :func:`distances`' distances
    from the sums of :func:`approximate_sums` (the ``n`` sums divided by ``S``)."""
    n = point.shape[0]
    M = Y.shape[1]
    S = Y[2 * n]  # consumed before task_norms writes the distances there
    for j in range(n):
        y = Y[j]
        pj = point[j]
        for m in range(M):
            y[m] = y[m] / S[m] - pj
    task_norms(Y, n, KsT, identity)


@jit
def nearest_phase(
    start: float,
    stop: float,
    W: FloatArray,
    centers: FloatArray,
    cfg: FloatArray,
    KsT: FloatArray,
    clip: bool,
    point: FloatArray,
    grid: FloatArray,
    T: FloatArray,
    Y: FloatArray,
    regressor: FloatArray,
) -> tuple[int, int]:
    """The first of ``M`` equally spaced phases from ``start`` to ``stop`` nearest to ``point``.

    ``grid`` (M,) receives the phases (:func:`~.phase_search.linspace_into`: the bound
    assumes them equally spaced, as it assumes the basis's centres).  Returns ``(k, c)``:
    ``grid[k]`` is the phase the full search (every phase's distance exact) picks,
    ``regressor`` (N,) receives its ``phi``, and ``c`` phases were evaluated exactly (``M``
    for a full search).  ``T`` (N, M) and ``Y`` (2 n + 1, M) are scratch.
    """
    N, M = T.shape
    linspace_into(start, stop, grid)
    if start == stop:  # M equal phases, equal distances: the full search picks the first
        return full_nearest(
            grid[:1], W, centers, cfg, KsT, clip, point, T[:, :1], Y[:, :1], regressor
        ), 1
    n = W.shape[1]
    identity = cfg[C_IDENTITY] != 0.0
    h, eps = cfg[C_H], cfg[C_NEPS]
    lo, hi = min(grid[0], grid[M - 1]), max(grid[0], grid[M - 1])
    scale = distance_scale(W, KsT, identity, point)  # NaN for unbounded inputs
    pruned = (
        M > 2
        and scale >= SMALLEST_SCALE
        and cfg[C_TRUNC] <= 0.0
        and eps >= 0.0
        and centers[0] <= lo
        and hi <= centers[N - 1]
        and cfg[C_SMIN] <= lo
        and hi <= cfg[C_SMAX]
        and approximate_sums(grid, centers, h, W, eps, Y, T[:4] if N >= 4 else np.empty((4, M)))
    )
    if not pruned:
        return full_nearest(grid, W, centers, cfg, KsT, clip, point, T, Y, regressor), M
    approximate_distances(Y, KsT, identity, point)
    approx = Y[2 * n]
    least = math.inf
    for m in range(M):
        least = min(least, approx[m])
    bound = distance_error_bound(scale, N, n, M, h)
    # candidates: approx <= least + 2 bound (2.2: the sum's own rounding, §5.10.1)
    limit = least + 2.2 * bound
    c = 0
    for m in range(M):
        c += approx[m] <= limit  # False for every m if limit is NaN
    if not 0 < c <= MOST_CANDIDATES * M:  # many near-equal distances: the table is cheaper
        return full_nearest(grid, W, centers, cfg, KsT, clip, point, T, Y, regressor), M
    rows = np.empty((1, N + n))
    best, k_best = math.inf, 0
    for m in range(M):
        if approx[m] <= limit:
            d = exact_distance(grid[m], W, centers, cfg, KsT, identity, point, rows)
            if d < best:
                best, k_best = d, m
                for i in range(N):
                    regressor[i] = rows[0, i]
    if not best < math.inf:  # not reached for bounded inputs (a NaN bound): the full search
        return full_nearest(grid, W, centers, cfg, KsT, clip, point, T, Y, regressor), M
    return k_best, c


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
    the phases :func:`~.phase_search.gmp_search` finds on the same path, bit for bit
    (:func:`nearest_phase`).  ``regressors`` (L, N) receives the kernel values of the
    phases found, ``phi(s_l)`` (:func:`~.basis.gaussian_rows`' numbers).  ``T`` (N, M) and
    ``Y`` (2 n + 1, M) are scratch.
    """
    M = T.shape[1]
    grid = np.empty(M)
    hi = 1.0
    for ell in range(points.shape[0] - 1, -1, -1):
        k, _ = nearest_phase(
            hi, s_now, W, centers, cfg, KsT, clip, points[ell], grid, T, Y, regressors[ell]
        )
        hi = grid[k]
        phases[ell] = hi
