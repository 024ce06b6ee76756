"""Temporal scaling: a new duration replays the demo's path f times slower (eq. (1), tau = T_f).

With the canonical system and the dynamics scaled by the execution duration, a
rollout over ``f * T_d`` follows the demo's path in normalized time, with
velocities divided by ``f`` (and accelerations by ``f**2``).
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import Demo

from dmpbench import variants
from tests._demo_shapes import time_normalized_rmse


@pytest.mark.parametrize("name", ["dmp", "dmp_rot", "dmp_bio_plus", "dmp_pp", "vmp"])
@pytest.mark.parametrize("factor", [0.5, 2.0])
def test_a_new_duration_rescales_time_only(name: str, factor: float, demo_1d: Demo) -> None:
    v = variants.create(name).fit(demo_1d)
    duration = factor * demo_1d.duration
    traj = v.rollout(demo_1d.y0, demo_1d.goal, duration, 0.0025)
    assert np.all(time_normalized_rmse(traj, demo_1d, duration) <= 0.01)
    peak_speed = np.abs(traj.dy).max() * factor
    assert peak_speed == pytest.approx(np.abs(demo_1d.dy).max(), rel=0.03)
