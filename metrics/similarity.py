"""Curve similarity between an execution and the demo (docs/method-metrics.md §2, L2-L4).

DTW and the discrete Fréchet distance are ``similaritymeasures``' definitions
(Euclidean point distance): the point distances from scipy's ``cdist`` as the
library computes them, and the library's two dynamic-programming recursions
compiled (:func:`dtw_accumulate`, :func:`frechet_accumulate`; in pure Python they
were about 85 % of a sweep cell's time, docs/performance.md §4), with the same
operations in the same order, so the values are the library's bit for bit.
Curves are point sequences in R^n; the callers in :mod:`dmpbench.metrics.builtin`
pass both curves resampled on the same normalized-time grid
(:func:`dmpbench.metrics.alignment.resample_normalized`), which is what L4
requires (corresponding points, docs/method-metrics.md §2) and keeps L2/L3 at a
fixed, stated cost.
"""

from __future__ import annotations

import numpy as np
import similaritymeasures
from numpy.typing import ArrayLike
from scipy.spatial import distance

from ..variants.compiled.similarity import dtw_accumulate, frechet_accumulate
from ..variants.interface import FloatArray, as_finite_array


def _curve(x: ArrayLike, name: str) -> FloatArray:
    arr = as_finite_array(x, name)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] < 1:
        raise ValueError(f"{name} must have shape (P, n) with P >= 1, got {arr.shape}")
    return arr


def _curves(a: ArrayLike, b: ArrayLike) -> tuple[FloatArray, FloatArray]:
    a, b = _curve(a, "A"), _curve(b, "B")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"curves live in different dimensions: {a.shape[1]} and {b.shape[1]}")
    return a, b


def dtw(a: ArrayLike, b: ArrayLike) -> tuple[float, float]:
    """Dynamic time warping (L2): ``D_{P,Q}`` and ``D_{P,Q} / len(optimal warping path)``.

    The recursion is ``D_{p,q} = C_{pq} + min(D_{p−1,q}, D_{p,q−1}, D_{p−1,q−1})`` with
    ``C_{pq} = ||a_p − b_q||`` (``similaritymeasures.dtw``); the normalized value is
    the average matched distance in metres.
    """
    a, b = _curves(a, b)
    acc = dtw_accumulate(distance.cdist(a, b, metric="euclidean"))
    total = acc[-1, -1]
    path = similaritymeasures.dtw_path(acc)
    return float(total), float(total) / float(len(path))


def frechet(a: ArrayLike, b: ArrayLike) -> float:
    """Discrete Fréchet distance (L3, ``similaritymeasures.frechet_dist``, p = 2) [m]."""
    a, b = _curves(a, b)
    return float(frechet_accumulate(distance.cdist(a, b, metric="minkowski", p=2)))


def _triangle_areas(p0: FloatArray, p1: FloatArray, p2: FloatArray) -> FloatArray:
    """Areas of triangles in R^n: ``½ sqrt(|x|²|y|² − (x·y)²)`` (Lagrange identity)."""
    x, y = p1 - p0, p2 - p0
    xx = (x**2).sum(axis=1)
    yy = (y**2).sum(axis=1)
    xy = (x * y).sum(axis=1)
    return 0.5 * np.sqrt(np.maximum(xx * yy - xy**2, 0.0))


def swept_area(a: ArrayLike, b: ArrayLike) -> float:
    """Swept error area (L4): ``Σ_q Area(quad(a_q, a_{q+1}, b_{q+1}, b_q))`` [m²].

    Each quadrilateral is split into triangles ``(a_q, a_{q+1}, b_{q+1})`` and
    ``(a_q, b_{q+1}, b_q)``.  ``a`` and ``b`` must have the same number of points
    (corresponding samples on one normalized-time grid) and n >= 2.
    """
    a, b = _curves(a, b)
    if a.shape != b.shape:
        raise ValueError(f"SEA needs corresponding samples; got {a.shape} and {b.shape}")
    if a.shape[1] < 2:
        raise ValueError("SEA needs curves in at least 2 dimensions")
    t1 = _triangle_areas(a[:-1], a[1:], b[1:])
    t2 = _triangle_areas(a[:-1], b[1:], b[:-1])
    return float((t1 + t2).sum())
