"""DMP++ leaves out via-points with searched phases that the remaining path cannot meet.

docs/method.md §5.10, "Via-points the remaining path cannot meet": a point whose backward
search ends at its interval's end (the current phase, the goal's phase 1 or the next
point's phase) is not added, and a group whose points would raise the reference's peak
acceleration over the rest of the motion above ``VIA_ACCELERATION_LIMIT a_ref`` is
refused.  Before this rule, the churn below (one 6 s execution, goal and groups replaced
every 50 cycles on average) reached |y| = 4.7e2 to 2.6e33 m within 10^5 cycles.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.dmp_pp import via_placement
from dmpbench.variants.dmp_pp.primitive import DMPPlusPlus, ViaPointsLeftOut
from dmpbench.variants.dmp_pp.via_groups import inside_search
from dmpbench.variants.pose import DMPPlusPlusPose
from hypothesis import given, settings
from hypothesis import strategies as st

DT = 0.004


@settings(max_examples=60, deadline=None)
@given(
    s_now=st.floats(0.0, 1.0),
    fractions=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=6),
)
def test_inside_search_keeps_exactly_the_phases_strictly_inside_their_interval(
    s_now: float, fractions: list[float]
) -> None:
    phases = np.sort(s_now + np.array(fractions) * (1.0 - s_now))
    keep = inside_search(phases, s_now)
    upper = np.append(phases[1:], 1.0)
    for ell, kept in enumerate(keep):
        assert kept == (s_now < phases[ell] < upper[ell])


def test_inside_search_clamps_the_current_phase_after_the_end() -> None:
    """After the end (s > 1) every searched phase is 1: nothing can be met."""
    assert not inside_search(np.array([1.0, 1.0]), 1.0013).any()


def _midway() -> DMPPlusPlus:
    """DMP++ on ``vp`` at a sixth of its 6 s motion (s = 1/6, y near the start)."""
    v = DMPPlusPlus().fit(demos.load("vp"))
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    for _ in range(250):
        v.step(DT)
    return v


@pytest.mark.parametrize(
    ("points", "kept"),
    [
        ([[-0.3, -0.3]], []),  # behind the robot: nearest at the current phase
        ([[1.4, 0.0]], []),  # beyond the goal: nearest at s = 1
        ([[0.6, 0.4], [0.6, 0.4]], [1]),  # the first point shares its successor's phase
        ([[0.4, 0.3], [0.6, 0.4]], [0, 1]),  # along the path: both placed
    ],
)
def test_points_the_remaining_path_cannot_meet_are_left_out(
    points: list[list[float]], kept: list[int]
) -> None:
    v = _midway()
    s = v.state.s
    before = v.weights
    v.set_via_points("g", points)
    if len(kept) < len(points):  # said, not silent: which points, and why
        left = sorted(set(range(len(points))) - set(kept))
        with pytest.warns(ViaPointsLeftOut, match=re.escape(f"'g': points {left} left out")):
            v.step(DT)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("error", ViaPointsLeftOut)
            v.step(DT)
    assert v.via_point_indices["g"].tolist() == kept
    phases = v.via_point_phases["g"]
    assert phases.size == len(kept) and np.all((phases > s) & (phases < 1.0))
    assert v.via_point_groups == ("g",)  # the group stays listed
    if not kept:  # nothing added: the weights move only by the state constraints
        assert np.abs(v.weights - before).max() < 1e-6
    v.clear_via_points("g")
    v.step(DT)
    assert v.via_point_groups == ()


@pytest.mark.filterwarnings("ignore::dmpbench.variants.dmp_pp.primitive.ViaPointsLeftOut")
def test_a_group_that_would_exceed_the_acceleration_limit_is_refused(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The same group is placed under the default limit and refused under a tiny one."""
    points = [[0.4, 0.3], [0.6, 0.4]]
    v = _midway()
    v.set_via_points("g", points)
    v.step(DT)
    assert v.via_point_indices["g"].tolist() == [0, 1]
    monkeypatch.setattr(via_placement, "VIA_ACCELERATION_LIMIT", 0.5)
    w = _midway()
    w.set_via_points("g", points)
    w.step(DT)
    assert w.via_point_indices["g"].size == 0


def test_explicit_phases_are_never_left_out() -> None:
    """The rule applies to searched phases only: given phases are the caller's (Fig. 6)."""
    v = _midway()
    s = v.state.s
    v.set_via_points("g", [[-0.3, -0.3], [1.4, 0.0]], [s + 0.1, 1.0])
    v.step(DT)
    assert v.via_point_indices["g"].tolist() == [0, 1]


@pytest.mark.filterwarnings("ignore::dmpbench.variants.dmp_pp.primitive.ViaPointsLeftOut")
def test_the_pose_variant_gives_orientation_only_the_placed_points() -> None:
    """Orientation shares the position's phases, so it takes the same points."""
    from dmpbench.scenarios import scenario as scenarios

    scn = scenarios.get("pose_packing")
    v = DMPPlusPlusPose().fit(scn.load_demo())
    y0, goal = np.array(scn.y0), np.array(scn.goal)
    v.start(y0, goal, scn.duration)
    for _ in range(100):
        v.step(scn.dt)
    behind = y0.copy()
    behind[:3] -= 0.2
    ahead = goal.copy()
    ahead[2] += 0.1
    v.set_via_points("g", [behind, ahead])
    v.step(scn.dt)
    assert v.position_variant.via_point_indices["g"].tolist() == [1]
    assert v.orientation_variant.inner.via_point_phases["g"].size == 1
    v.clear_via_points("g")
    v.step(scn.dt)
    v.set_via_points("h", [behind])  # every point refused: orientation has no group
    v.step(scn.dt)
    v.clear_via_points("h")
    v.step(scn.dt)
    assert v.via_point_groups == ()


def _churn(rate: float, seed: int, cycles: int = 100_000) -> tuple[np.ndarray, float, float]:
    """One execution at the demo's own duration (6 s) with goal and group churn.

    Returns the targets (start, goals, via-points), the largest |y| component and |dy|.
    """
    rng = np.random.default_rng(seed)
    v = DMPPlusPlus().fit(demos.load("vp"))
    start = np.zeros(2)
    v.start(start, [0.5, 0.5], 6.0)
    targets = [start, np.array([0.5, 0.5])]
    y_lo, y_hi, dy_max = np.full(2, np.inf), np.full(2, -np.inf), 0.0
    for _ in range(cycles):
        if rng.random() < rate:
            goal = rng.uniform(-0.5, 1.0, 2)
            v.set_goal(goal)
            targets.append(goal)
        if rng.random() < rate:
            points = rng.uniform(-0.5, 1.0, (int(rng.integers(1, 4)), 2))
            v.set_via_points("ab"[int(rng.integers(2))], points)
            targets.extend(points)
        state = v.step(DT)
        y_lo, y_hi = np.minimum(y_lo, state.y), np.maximum(y_hi, state.y)
        dy_max = max(dy_max, float(np.linalg.norm(state.dy)))
    hull = np.array(targets)
    out = max(float(np.max(hull.min(axis=0) - y_lo)), float(np.max(y_hi - hull.max(axis=0))))
    return hull, out, dy_max


#: Largest distance (m) each churn may leave the bounding box of its targets, and the largest
#: speed (m/s); docs/method.md §5.10, "Long executions at the demo's duration".  Measured over
#: seeds 0-3 (slow) and 0-5 (fast): 0.16-0.89 m and 0.89-2.0 m, at most 2.1 and 2.6 m/s.
SLOW_CHURN_MARGIN, FAST_CHURN_MARGIN, CHURN_SPEED = 1.0, 2.5, 3.0


@pytest.mark.filterwarnings("ignore::dmpbench.variants.dmp_pp.primitive.ViaPointsLeftOut")
@pytest.mark.parametrize(
    ("rate", "seed", "margin"),
    [(0.002, 1, SLOW_CHURN_MARGIN), (0.02, 3, FAST_CHURN_MARGIN)],
    ids=["slow", "fast"],
)
def test_churn_at_the_demo_duration_stays_bounded(rate: float, seed: int, margin: float) -> None:
    """10^5 cycles; a goal move and a group every 1/rate cycles on average.

    Before the placement rule the same runs left the box by 5.4 m (slow, seed 1; 3.9-10.8 m
    over seeds 0-3) and 3.4e2 m (fast, seed 3; 4e21-2e33 m for the other seeds 0-5), at up
    to 28 m/s and 4e33 m/s.  The 0.25 m of the 400 s churn
    (``tests/test_dmp_pp_late_goal.py``) is not met at 6 s: still open (docs/method.md §5.10).
    """
    _, out, dy_max = _churn(rate, seed)
    assert out <= margin, out  # measured 0.89 m (slow) and 0.89 m (fast)
    assert dy_max <= CHURN_SPEED, dy_max  # measured 2.08 and 2.29 m/s
