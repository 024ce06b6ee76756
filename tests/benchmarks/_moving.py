"""Moved copies of a point, made before the counted calls of the DMP++ cycle benchmarks."""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np


def moved(point: np.ndarray, span: float) -> Iterator[np.ndarray]:
    """An endless cycle of 997 new arrays: ``point`` moved by up to ``span`` along (1, -1, 0.5).

    Made before the counted calls, so that a cycle counts ``set_goal`` (or
    ``set_via_points``) and ``step``, not the benchmark's own array arithmetic
    (counted: 5,100-5,300 instructions per cycle for a goal, 7,700 for the (3, 3)
    via-points).  Each array is a fresh object, as a new target from a perception
    pipeline would be.
    """
    direction = np.resize([1.0, -1.0, 0.5], point.shape[-1])
    offsets = np.linspace(0.0, span, 997)[:, None] * direction
    return itertools.cycle([point + offset for offset in offsets])
