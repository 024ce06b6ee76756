"""The sequential nearest-point phase search, compiled (docs/method.md §5.10, §6, §7).

:func:`dmpbench.variants.core.phase_search.search_phases` and
:class:`~dmpbench.variants.core.phase_search.GMPPath` are the Python side; the layouts of
the packed basis and affine map (``B_*``, ``A_*``) are declared here, where they are read.
"""

from __future__ import annotations

import math

import numpy as np

from ..interface import FloatArray
from .basis import gaussian_rows
from .entry_points import ARRAY1, ARRAY2, BOOL, FLOAT, INT, signature
from .jit import jit

#: Indices into the basis vector of :func:`gmp_nearest`: ``h, eps, truncate, s_min, s_max``,
#: whether ``s`` is clipped to ``[s_min, s_max]`` (untruncated basis), then the centres.
B_H, B_EPS, B_TRUNC, B_S_MIN, B_S_MAX, B_CLIP, B_CENTERS = 0, 1, 2, 3, 4, 5, 6


#: Rows of the affine map of :func:`gmp_nearest`: ``shift``, ``offset``, then ``M`` (n rows).
A_SHIFT, A_OFFSET, A_MATRIX = 0, 1, 2


@jit(signatures=(signature(ARRAY2),))
def nearest_row(diff: FloatArray) -> int:
    """The first ``k`` minimising ``||diff[k]||`` (the first NaN norm if any, as ``argmin``)."""
    best, k_best = math.inf, 0
    for k in range(diff.shape[0]):
        acc = 0.0
        for j in range(diff.shape[1]):
            acc += diff[k, j] * diff[k, j]
        d = math.sqrt(acc)
        if d != d:
            return k
        if d < best:
            best, k_best = d, k
    return k_best


@jit(signatures=(signature(ARRAY1, ARRAY1, ARRAY2, ARRAY2, ARRAY2, ARRAY1),))
def gmp_nearest(
    grid: FloatArray,
    basis: FloatArray,
    W: FloatArray,
    affine: FloatArray,
    metric: FloatArray,
    point: FloatArray,
) -> int:
    """:func:`nearest_row` of ``(y(s_k) - point) T`` over the phases ``s_k`` of ``grid``.

    ``y(s) = (W^T phi(s) - shift) M + offset`` with ``phi`` as
    :meth:`GaussianBasis.values` (``basis``: indices ``B_*``) and ``shift``,
    ``offset``, ``M`` the rows ``A_*`` of ``affine``; ``affine`` with no ``M``
    rows (shape (2, n)) means ``M = I``, ``metric`` with no rows means ``T = I``.
    """
    N, n = W.shape
    centers = basis[B_CENTERS:]
    rows = np.empty((3, N))
    v = np.empty(n)
    a = np.empty(n)
    diff = np.empty((grid.shape[0], n))
    use_matrix = affine.shape[0] > A_MATRIX
    use_metric = metric.shape[0] > 0
    for k in range(grid.shape[0]):
        s = grid[k]
        if basis[B_CLIP] != 0.0:
            s = min(max(s, basis[B_S_MIN]), basis[B_S_MAX])
        h, eps, trunc = basis[B_H], basis[B_EPS], basis[B_TRUNC]
        gaussian_rows(s, centers, h, eps, trunc, basis[B_S_MIN], basis[B_S_MAX], 0, rows)
        for j in range(n):
            acc = 0.0
            for i in range(N):
                acc += rows[0, i] * W[i, j]
            v[j] = acc - affine[A_SHIFT, j]
        for j in range(n):
            if use_matrix:
                acc = 0.0
                for i in range(n):
                    acc += v[i] * affine[A_MATRIX + i, j]
            else:
                acc = v[j]
            a[j] = acc + affine[A_OFFSET, j] - point[j]
        for j in range(n):
            if use_metric:
                acc = 0.0
                for i in range(n):
                    acc += a[i] * metric[i, j]
                diff[k, j] = acc
            else:
                diff[k, j] = a[j]
    return nearest_row(diff)


@jit
def linspace_into(start: float, stop: float, out: FloatArray) -> None:
    """``out = numpy.linspace(start, stop, len(out))`` bit for bit (``k step + start``)."""
    num = out.shape[0]
    if num == 1:
        out[0] = start
        return
    step = (stop - start) / (num - 1)
    for k in range(num):
        out[k] = k * step + start
    out[num - 1] = stop


@jit(signatures=(signature(ARRAY1, ARRAY2, ARRAY2, ARRAY2, ARRAY2, FLOAT, INT, BOOL, ARRAY1),))
def gmp_search(
    basis: FloatArray,
    W: FloatArray,
    affine: FloatArray,
    metric: FloatArray,
    points: FloatArray,
    s_now: float,
    n_search: int,
    backward: bool,
    phases: FloatArray,
) -> None:
    """:func:`search_phases` on a :class:`GMPPath` (its arrays), into ``phases`` (L,)."""
    grid = np.empty(n_search)
    lo, hi = s_now, 1.0
    L = points.shape[0]
    for i in range(L):
        ell = L - 1 - i if backward else i
        if backward:
            linspace_into(hi, lo, grid)
        else:
            linspace_into(lo, hi, grid)
        s = grid[gmp_nearest(grid, basis, W, affine, metric, points[ell])]
        if backward:
            hi = s
        else:
            lo = s
        phases[ell] = s
