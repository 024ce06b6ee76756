"""Per-step computation cost."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..variants.interface import as_finite_array


def step_time_stats(step_times: ArrayLike) -> dict[str, float]:
    """Median, 99th percentile and mean of the per-step wall times, in microseconds.

    Parameters
    ----------
    step_times : array_like, shape (K,)
        Wall time of each control step [s].

    Raises
    ------
    ValueError
        If there are no step times or any is negative.
    """
    st = as_finite_array(step_times, "step_times").reshape(-1)
    if st.size == 0:
        raise ValueError("no step times recorded")
    if np.any(st < 0):
        raise ValueError("step times must be >= 0")
    us = st * 1e6
    return {
        "median": float(np.median(us)),
        "p99": float(np.percentile(us, 99)),
        "mean": float(us.mean()),
    }
