"""Via-point errors (M9) on polylines with known distances."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmpbench.metrics import viapoints
from dmpbench.scenarios.scenario import Event


def test_closest_approach_to_a_polyline() -> None:
    t = np.array([0.0, 1.0, 2.0])
    y = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    d, tc, at_end = viapoints.closest_approach(t, y, [0.5, 0.2])
    assert d == pytest.approx(0.2)
    assert tc == pytest.approx(0.5)
    assert not at_end
    d, tc, _ = viapoints.closest_approach(t, y, [1.3, 0.25])  # beside the second segment
    assert d == pytest.approx(0.3)
    assert tc == pytest.approx(1.25)
    d, tc, at_end = viapoints.closest_approach(t, y, [2.0, 1.0])  # beyond the end
    assert (d, tc, at_end) == (pytest.approx(1.0), 2.0, True)


def test_closest_approach_between_samples_is_exact() -> None:
    """A coarse polyline through the point between two samples gives 0, not a sample gap."""
    t = np.linspace(0, 1, 3)
    y = np.column_stack([t, t])
    d, _, _ = viapoints.closest_approach(t, y, [0.3, 0.3])
    assert d == pytest.approx(0.0, abs=1e-15)


def test_closest_approach_validates_dimension() -> None:
    with pytest.raises(ValueError, match="via-point"):
        viapoints.closest_approach([0.0, 1.0], np.zeros((2, 2)), [0.0, 0.0, 0.0])


def test_schedule_from_events() -> None:
    events = [
        Event(0.0, "via_points", group="obstacle", points=((0.4, 0.4), (0.6, 0.4))),
        Event(0.0, "via_points", group="target", points=((0.9, 0.24),), phases=(0.7,)),
        Event(1.8, "via_points", group="obstacle", points=((0.55, 0.6), (0.75, 0.6))),
        Event(3.0, "goal", goal=(1.15, 0.1)),
        Event(4.0, "clear_via_points", group="target"),
    ]
    sched = viapoints.schedule(events)
    got = [(v.group, v.index, v.point, v.t_on, v.t_off, v.phase) for v in sched]
    assert got == [
        ("obstacle", 0, (0.4, 0.4), 0.0, 1.8, None),
        ("obstacle", 1, (0.6, 0.4), 0.0, 1.8, None),
        ("target", 0, (0.9, 0.24), 0.0, 4.0, 0.7),
        ("obstacle", 0, (0.55, 0.6), 1.8, math.inf, None),
        ("obstacle", 1, (0.75, 0.6), 1.8, math.inf, None),
    ]


def _straight_run():
    """Along x at unit speed for 4 s: y(t) = (t, 0)."""
    t = np.linspace(0.0, 4.0, 401)
    return t, np.column_stack([t, np.zeros_like(t)])


def test_via_point_on_and_beside_the_path() -> None:
    t, y = _straight_run()
    vias = [
        viapoints.ViaPoint("a", 0, (1.234, 0.0), None, 0.0),
        viapoints.ViaPoint("a", 1, (2.5, 0.003), None, 0.0),
    ]
    errs = viapoints.via_point_errors(t, y, vias)
    assert [e.counted for e in errs] == [True, True]
    assert errs[0].distance == pytest.approx(0.0, abs=1e-12)
    assert errs[1].distance == pytest.approx(0.003)
    assert errs[1].t_closest == pytest.approx(2.5)


def test_a_via_point_displaced_before_being_reached_is_not_counted() -> None:
    t, y = _straight_run()
    old = viapoints.ViaPoint("o", 0, (3.0, 0.5), None, 0.0, t_off=2.0)  # still ahead at t = 2
    new = viapoints.ViaPoint("o", 0, (3.0, 0.01), None, 2.0)
    errs = viapoints.via_point_errors(t, y, [old, new])
    assert errs[0].counted is False
    assert errs[0].t_closest == pytest.approx(2.0)
    assert errs[1].counted is True
    assert errs[1].distance == pytest.approx(0.01)


def test_a_via_point_passed_before_its_displacement_is_counted() -> None:
    t, y = _straight_run()
    passed = viapoints.ViaPoint("o", 0, (1.0, 0.02), None, 0.0, t_off=2.0)
    (err,) = viapoints.via_point_errors(t, y, [passed])
    assert err.counted is True
    assert err.distance == pytest.approx(0.02)


def test_the_path_before_activation_does_not_count() -> None:
    t, y = _straight_run()
    late = viapoints.ViaPoint("v", 0, (1.0, 0.0), None, t_on=2.0)  # passed before it existed
    (err,) = viapoints.via_point_errors(t, y, [late])
    assert err.distance == pytest.approx(1.0)


def test_phase_error_with_an_explicit_phase() -> None:
    t, y = _straight_run()
    s = t / 4.0
    via = viapoints.ViaPoint("v", 0, (2.0, 0.1), 0.5, 0.0)  # s = 0.5 at t = 2 -> y = (2, 0)
    (err,) = viapoints.via_point_errors(t, y, [via], s)
    assert err.phase_error == pytest.approx(0.1)
    lag = viapoints.ViaPoint("v", 0, (2.0, 0.0), 0.6, 0.0)  # at s = 0.6 the path is at x = 2.4
    (err,) = viapoints.via_point_errors(t, y, [lag], s)
    assert err.phase_error == pytest.approx(0.4)
    assert err.distance == pytest.approx(0.0, abs=1e-12)


def test_phase_time_conventions() -> None:
    t = np.linspace(0, 1, 11)
    assert viapoints.phase_time(t, t, 0.35) == pytest.approx(0.35)
    assert viapoints.phase_time(t, 1 - t, 0.5) is None  # decaying phase variable
    assert viapoints.phase_time(t, 0.5 * t, 0.9) is None  # never reached
    overshoot = np.minimum(t * 1.2, 1.05)
    assert viapoints.phase_time(t, overshoot, 0.6) == pytest.approx(0.5)


def test_a_far_point_with_a_local_distance_minimum_is_not_counted() -> None:
    """The distance to (0.5, 2) dips on a small bump at t = 1; a later bump passes closer."""
    t = np.linspace(0.0, 4.0, 401)
    bumps = 0.8 * np.exp(-((t - 1.0) ** 2) / 0.05) + 1.8 * np.exp(-((t - 3.0) ** 2) / 0.05)
    y = np.column_stack([t / 2, bumps])
    far = viapoints.ViaPoint("g", 0, (0.5, 2.0), None, 0.0, t_off=2.0)
    (err,) = viapoints.via_point_errors(t, y, [far])
    assert err.t_closest == pytest.approx(1.0, abs=0.05)  # interior minimum while active
    assert err.distance == pytest.approx(1.2, abs=1e-3)
    assert err.counted is False  # ...but the robot had not reached it


def test_a_known_phase_decides_whether_a_point_was_reached() -> None:
    t, y = _straight_run()
    s = t / 4.0
    behind = viapoints.ViaPoint("o", 0, (1.0, 0.02), 0.25, 0.0, t_off=2.0)  # s = 0.25 at t = 1
    ahead = viapoints.ViaPoint("o", 1, (1.0, 0.02), 0.75, 0.0, t_off=2.0)  # s = 0.75 at t = 3
    errs = viapoints.via_point_errors(t, y, [behind, ahead], s)
    assert [e.counted for e in errs] == [True, False]
    assert errs[0].phase_error == pytest.approx(0.02)
    assert errs[1].phase_error is None  # its phase came after it was displaced
