"""Target reaching (docs/method-metrics.md §1.4, M10)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..variants.interface import FloatArray, as_finite_array
from .alignment import as_samples

#: [M]'s convergence thresholds (docs/method.md §5.11): position [m] and speed [m/s].
POSITION_TOL = 1e-3
VELOCITY_TOL = 5e-3


def final_errors(
    y: ArrayLike, dy: ArrayLike, ddy: ArrayLike, goal: ArrayLike
) -> tuple[float, float, float]:
    """``(||y(t_end) − g||, ||ẏ(t_end)||, ||ÿ(t_end)||)`` (M10, what [M] prints).

    For fixed-length rollouts this is ``||y(T) − g||`` (docs/method-metrics.md §1.4).
    """
    arrs = []
    for a, n in ((y, "y"), (dy, "dy"), (ddy, "ddy")):
        arr = as_finite_array(a, n)
        arrs.append(arr[:, None] if arr.ndim == 1 else arr)
    y, dy, ddy = arrs
    if y.ndim != 2 or y.shape[0] == 0 or dy.shape != y.shape or ddy.shape != y.shape:
        raise ValueError(
            f"y, dy, ddy must share one (M, n) shape, got {y.shape}, {dy.shape}, {ddy.shape}"
        )
    g = as_finite_array(goal, "goal").reshape(-1)
    if g.shape != (y.shape[-1],):
        raise ValueError(f"goal must have shape ({y.shape[-1]},), got {g.shape}")
    return (
        float(np.linalg.norm(y[-1] - g)),
        float(np.linalg.norm(dy[-1])),
        float(np.linalg.norm(ddy[-1])),
    )


def reached_mask(
    y: FloatArray,
    dy: FloatArray,
    goal: FloatArray,
    position_tol: float = POSITION_TOL,
    velocity_tol: float = VELOCITY_TOL,
) -> np.ndarray:
    """Samples with ``||y − g|| < position_tol`` and ``||ẏ|| < velocity_tol``."""
    return (np.linalg.norm(y - goal, axis=1) < position_tol) & (
        np.linalg.norm(dy, axis=1) < velocity_tol
    )


def reaching_time(
    t: ArrayLike,
    y: ArrayLike,
    dy: ArrayLike,
    goal: ArrayLike,
    position_tol: float = POSITION_TOL,
    velocity_tol: float = VELOCITY_TOL,
) -> float:
    """``t_reach = min{t : ||y(τ) − g|| < tol_p and ||ẏ(τ)|| < tol_v for all τ ≥ t}`` (M10).

    Evaluated on the samples: the first sample after the last one violating the
    thresholds.  NaN when the last sample still violates them (never reached).
    """
    t, y = as_samples(t, y, "y")
    _, dy = as_samples(t, dy, "dy")
    g = as_finite_array(goal, "goal").reshape(-1)
    if g.shape != (y.shape[1],):
        raise ValueError(f"goal must have shape ({y.shape[1]},), got {g.shape}")
    ok = reached_mask(y, dy, g, position_tol, velocity_tol)
    if not ok[-1]:
        return math.nan
    bad = np.flatnonzero(~ok)
    return float(t[0] if bad.size == 0 else t[bad[-1] + 1])
