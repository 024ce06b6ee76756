"""The sequential nearest-point search that assigns phases to via-points given without them."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .validation import FloatArray


def search_phases(
    path: Callable[[FloatArray], FloatArray],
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
    path : callable
        ``path(grid (M,)) -> (M, n)``: the curve the points are compared with.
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
        ``d @ K_s^T`` to measure a weight-space difference in task space.

    Returns
    -------
    numpy.ndarray, shape (L,)
        Non-decreasing phases in ``[s_now, 1]``.
    """
    L = points.shape[0]
    phases = np.empty(L)
    lo, hi = min(max(s_now, 0.0), 1.0), 1.0
    for ell in range(L - 1, -1, -1) if backward else range(L):
        grid = np.linspace(hi, lo, n_search) if backward else np.linspace(lo, hi, n_search)
        diff = path(grid) - points[ell]
        if transform is not None:
            diff = transform(diff)
        s = float(grid[int(np.argmin(np.linalg.norm(diff, axis=1)))])
        if backward:
            hi = s
        else:
            lo = s
        phases[ell] = s
    return phases
