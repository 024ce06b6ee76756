"""The dynamic-programming recursions of DTW and the discrete Fréchet distance, compiled.

Used by :mod:`dmpbench.metrics.similarity` (docs/method-metrics.md §2, L2-L3): the same
operations in the same order as ``similaritymeasures``, so the values are the library's
bit for bit.
"""

from __future__ import annotations

import numpy as np

from ..interface import FloatArray
from .entry_points import ARRAY2, signature
from .jit import jit


@jit(signatures=(signature(ARRAY2),))
def dtw_accumulate(c: FloatArray) -> FloatArray:
    """``D_{p,q} = C_{pq} + min(D_{p−1,q}, D_{p,q−1}, D_{p−1,q−1})`` (``similaritymeasures.dtw``).

    The first row and column accumulate ``C`` alone; ``min`` keeps the first of
    equal values, as Python's.
    """
    n, m = c.shape
    d = np.zeros((n, m))
    d[0, 0] = c[0, 0]
    for i in range(1, n):
        d[i, 0] = d[i - 1, 0] + c[i, 0]
    for j in range(1, m):
        d[0, j] = d[0, j - 1] + c[0, j]
    for i in range(1, n):
        for j in range(1, m):
            low = d[i - 1, j]
            if d[i, j - 1] < low:
                low = d[i, j - 1]
            if d[i - 1, j - 1] < low:
                low = d[i - 1, j - 1]
            d[i, j] = c[i, j] + low
    return d


@jit(signatures=(signature(ARRAY2),))
def frechet_accumulate(c: FloatArray) -> float:
    """Discrete Fréchet: ``F_{p,q} = max(min(F_{p−1,q}, F_{p,q−1}, F_{p−1,q−1}), C_{pq})``.

    ``similaritymeasures.frechet_dist``'s recursion (Eiter & Mannila 1994); returns
    ``F`` at the two curves' ends.
    """
    n, m = c.shape
    ca = np.empty((n, m))
    ca[0, 0] = c[0, 0]
    for i in range(1, n):
        ca[i, 0] = c[i, 0] if c[i, 0] > ca[i - 1, 0] else ca[i - 1, 0]
    for j in range(1, m):
        ca[0, j] = c[0, j] if c[0, j] > ca[0, j - 1] else ca[0, j - 1]
    for i in range(1, n):
        for j in range(1, m):
            low = ca[i - 1, j]
            if ca[i, j - 1] < low:
                low = ca[i, j - 1]
            if ca[i - 1, j - 1] < low:
                low = ca[i - 1, j - 1]
            ca[i, j] = c[i, j] if c[i, j] > low else low
    return ca[n - 1, m - 1]
