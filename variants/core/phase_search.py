"""The sequential nearest-point search that assigns phases to via-points given without them.

:func:`search_phases` runs the sequential search (docs/method.md §5.10, §6, §7)
on a path that is either a callable sampled in numpy (any reference) or a
:class:`GMPPath`, a GMP ``W^T phi(s)`` under an affine map whose samples and
distances are computed in one compiled call per via-point
(:func:`gmp_nearest`).  Either way the first minimiser is picked by the
compiled rule of :func:`nearest_row`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..compiled.phase_search import (
    A_MATRIX,
    A_OFFSET,
    A_SHIFT,
    gmp_nearest,
    gmp_search,
    nearest_row,
)
from .inputs import FloatArray
from .kernels import GaussianBasis


class GMPPath:
    """A GMP path ``y(s) = (W^T phi(s) - shift) M + offset`` searched in compiled code.

    Distances to a point ``p`` are ``||(y(s) - p) T||``.

    Parameters
    ----------
    basis : GaussianBasis
        The kernels of ``phi``.
    W : numpy.ndarray, shape (N, n)
        The weights.
    shift, offset : numpy.ndarray, shape (n,), optional
        Subtracted before and added after ``M`` (default 0).
    matrix : numpy.ndarray, shape (n, n), optional
        ``M`` (default: the identity, not multiplied).
    metric : numpy.ndarray, shape (n, n), optional
        ``T``, applied to the differences (default: the identity, not multiplied).
    """

    def __init__(
        self,
        basis: GaussianBasis,
        W: FloatArray,
        shift: FloatArray | None = None,
        matrix: FloatArray | None = None,
        offset: FloatArray | None = None,
        metric: FloatArray | None = None,
    ) -> None:
        centers, h, eps, trunc = basis.params
        if np.ndim(W) != 2 or np.shape(W)[0] != basis.n_kernels:
            raise ValueError(
                f"GMPPath: W must have shape ({basis.n_kernels}, n), got {np.shape(W)}"
            )
        n = W.shape[1]
        self.basis = np.concatenate(
            [[h, eps, trunc, basis.s_min, basis.s_max, float(basis.truncate is None)], centers]
        )
        self.W = np.ascontiguousarray(W, dtype=float)
        self.affine = np.zeros((A_MATRIX + (0 if matrix is None else n), n))
        if shift is not None:
            self.affine[A_SHIFT] = shift
        if offset is not None:
            self.affine[A_OFFSET] = offset
        if matrix is not None:
            self.affine[A_MATRIX:] = matrix
        self.metric = np.zeros((0, n)) if metric is None else np.ascontiguousarray(metric, float)
        for name, a, want in (
            ("shift", shift, (n,)),
            ("offset", offset, (n,)),
            ("matrix", matrix, (n, n)),
            ("metric", metric, (n, n)),
        ):
            if a is not None and np.shape(a) != want:
                raise ValueError(f"GMPPath: {name} must have shape {want}, got {np.shape(a)}")

    def nearest(self, grid: FloatArray, point: FloatArray) -> int:
        """Index of the first phase of ``grid`` nearest to ``point`` (:func:`gmp_nearest`)."""
        return int(gmp_nearest(grid, self.basis, self.W, self.affine, self.metric, point))


def search_phases(
    path: Callable[[FloatArray], FloatArray] | GMPPath,
    points: FloatArray,
    s_now: float,
    n_search: int,
    backward: bool = False,
    transform: Callable[[FloatArray], FloatArray] | None = None,
) -> FloatArray:
    """Phases of ``points`` by a sequential search on sampled phases (docs/method.md §5.10, §6, §7).

    Forward (VMP, the limits MPC): for ``l = 1..L`` the phase ``s_l`` is the
    first minimiser of ``||path(s_k) - y_l||`` over ``n_search`` phases from
    ``s_lo`` up to 1, then ``s_lo <- s_l`` (initially the current phase).
    Backward (DMP++, [M]): for ``l = L..1`` over ``n_search`` phases from
    ``s_hi`` down to the current phase (first minimiser from ``s_hi``), then
    ``s_hi <- s_l`` (initially 1).  Either way the phases are ordered like the
    points.

    Parameters
    ----------
    path : callable or GMPPath
        ``path(grid (M,)) -> (M, n)``: the curve the points are compared with;
        a :class:`GMPPath` is sampled and compared in compiled code.
    points : numpy.ndarray, shape (L, n)
        The points, in traversal order, in the coordinates of ``path``.
    s_now : float
        Current phase (clamped to [0, 1]).
    n_search : int
        Samples per search.
    backward : bool
        Search from the last point backwards (see above).
    transform : callable, optional
        Applied to the differences ``path - y_l`` (M, n) before the norm, e.g.
        ``d @ K_s^T`` to measure a weight-space difference in task space (a
        callable ``path`` only; a :class:`GMPPath` has its ``metric``).

    Returns
    -------
    numpy.ndarray, shape (L,)
        Non-decreasing phases in ``[s_now, 1]``.

    Raises
    ------
    ValueError
        If a ``transform`` is given with a :class:`GMPPath`.
    """
    compiled = isinstance(path, GMPPath)
    if compiled and transform is not None:
        raise ValueError("search_phases: a GMPPath takes its metric, not a transform")
    pts = np.ascontiguousarray(points, dtype=float)
    L = pts.shape[0]
    phases = np.empty(L)
    lo, hi = min(max(s_now, 0.0), 1.0), 1.0
    if int(n_search) != n_search or n_search < 1:
        raise ValueError(f"search_phases: n_search must be an integer >= 1, got {n_search!r}")
    if isinstance(path, GMPPath):  # the whole sequential search in one compiled call
        p = path
        n = p.W.shape[1]
        if pts.ndim != 2 or pts.shape[1] != n:
            raise ValueError(f"search_phases: points must have shape (L, {n}), got {pts.shape}")
        gmp_search(p.basis, p.W, p.affine, p.metric, pts, lo, n_search, backward, phases)
        return phases
    for ell in range(L - 1, -1, -1) if backward else range(L):
        grid = np.linspace(hi, lo, n_search) if backward else np.linspace(lo, hi, n_search)
        diff = path(grid) - pts[ell]
        if transform is not None:
            diff = transform(diff)
        k = nearest_row(np.ascontiguousarray(diff, dtype=float))
        s = float(grid[k])
        if backward:
            hi = s
        else:
            lo = s
        phases[ell] = s
    return phases
