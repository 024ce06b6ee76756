"""The registered computation-cost metric of a cell: wall time per control step."""

from __future__ import annotations

import numpy as np

from ...scenarios.scenario import CellResult
from .. import timing
from ..registry import NotApplicable, metric


@metric(
    "us_per_step",
    "median, 99th percentile and mean wall time per control step",
    "µs",
    timing=True,
)
def us_per_step(cell: CellResult) -> dict[str, float]:
    """Per-step wall-time statistics."""
    st = np.asarray(cell.step_times, dtype=float).reshape(-1)
    if st.size == 0:
        raise NotApplicable("no step times recorded")
    return timing.step_time_stats(st)
