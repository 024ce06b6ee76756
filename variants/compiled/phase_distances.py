"""The distances of DMP++'s phase search, computed exactly (docs/method.md §5.10, §5.10.1).

The numbers every search must reproduce: the kernel table of a grid of phases
(:func:`kernel_table`), the task-space distances of its columns (:func:`distances`), the
first-minimiser rule (:func:`first_nearest`), one phase's distance by the same operations
(:func:`exact_distance`), and the full search that evaluates every phase
(:func:`full_nearest`).  :mod:`.via_search` calls them for the phases that can win.
"""

from __future__ import annotations

import math

import numpy as np

from ..interface import FloatArray
from .basis import gaussian_recurrence, gaussian_rows
from .dmp_pp_cycle import C_H, C_IDENTITY, C_NEPS, C_SMAX, C_SMIN, C_TRUNC
from .jit import jit
from .rls import weighted_rows


@jit
def kernel_table(
    grid: FloatArray, centers: FloatArray, cfg: FloatArray, clip: bool, T: FloatArray
) -> None:
    """``T[:, k] = phi(grid[k])`` (N, M): :func:`~.basis.gaussian_rows` of order 0, column-wise.

    The same operations per value (``psi`` by :func:`~.basis.gaussian_recurrence`, then
    truncation, ``S = eps + sum psi``, ``phi = psi / S``), with the sums over the kernels of
    all phases in one loop over rows, which vectorises over the phases: each column is the
    same whatever the other columns.  ``clip``: the phase is clipped to ``[s_min, s_max]``
    first (an untruncated basis).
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
def distances(
    T: FloatArray, W: FloatArray, KsT: FloatArray, identity: bool, point: FloatArray, Y: FloatArray
) -> None:
    """``Y[2 n, k] = ||(W^T T[:, k] - point) K_s^T||`` for every column of ``T`` (N, M).

    ``Y`` (2 n + 1, M) holds the products and differences on the way.  Each product is
    summed over the kernels in order, each norm over the coordinates, as
    :func:`~.phase_search.gmp_nearest` does, for all columns at once (vectorised over them).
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


@jit
def first_nearest(dist: FloatArray) -> int:
    """The first ``k`` minimising ``dist[k]`` (the first NaN if any: ``nearest_row``'s rule)."""
    best, k_best = math.inf, 0
    for m in range(dist.shape[0]):
        d = dist[m]
        if d != d:
            return m
        if d < best:
            best, k_best = d, m
    return k_best


@jit
def exact_distance(
    s: float,
    W: FloatArray,
    centers: FloatArray,
    cfg: FloatArray,
    KsT: FloatArray,
    identity: bool,
    point: FloatArray,
    rows: FloatArray,
) -> float:
    """The distance :func:`distances` gives the phase ``s``, with ``rows[0] = phi(s)``.

    ``phi`` by :func:`~.basis.gaussian_rows` (the operations of a column of
    :func:`kernel_table`, for ``s`` in ``[s_min, s_max]``), then each sum in the order of
    :func:`~.rls.weighted_rows` and :func:`task_norms`.  ``rows`` is (1, N).
    """
    N, n = W.shape
    gaussian_rows(
        s, centers, cfg[C_H], cfg[C_NEPS], cfg[C_TRUNC], cfg[C_SMIN], cfg[C_SMAX], 0, rows
    )
    a = rows[0, N:]  # the differences y - point
    for j in range(n):
        y = 0.0
        for i in range(N):
            y += rows[0, i] * W[i, j]
        a[j] = y - point[j]
    total = 0.0
    for j in range(n):
        if identity:
            x = a[j]
        else:
            x = 0.0
            for i in range(n):
                x += a[i] * KsT[i, j]
        total += x * x
    return math.sqrt(total)


@jit
def full_nearest(
    grid: FloatArray,
    W: FloatArray,
    centers: FloatArray,
    cfg: FloatArray,
    KsT: FloatArray,
    clip: bool,
    point: FloatArray,
    T: FloatArray,
    Y: FloatArray,
    regressor: FloatArray,
) -> int:
    """The first phase of ``grid`` nearest to ``point``, every distance exact (the reference)."""
    n = W.shape[1]
    kernel_table(grid, centers, cfg, clip, T)
    distances(T, W, KsT, cfg[C_IDENTITY] != 0.0, point, Y)
    k = first_nearest(Y[2 * n])
    for i in range(T.shape[0]):
        regressor[i] = T[i, k]
    return k
