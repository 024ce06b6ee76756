"""Target reaching (M10), jerk (M12) and event continuity (M11) with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmpbench.metrics import reaching, smoothness
from hypothesis import given, settings
from hypothesis import strategies as st


# --------------------------------------------------------------------------- M10
def test_final_errors_are_the_last_sample_norms() -> None:
    y = np.array([[0.0, 0.0], [1.0, 1.0]])
    dy = np.array([[0.0, 0.0], [0.3, 0.4]])
    ddy = np.array([[0.0, 0.0], [0.0, -2.0]])
    pos, vel, acc = reaching.final_errors(y, dy, ddy, goal=[1.0, 1.5])
    assert (pos, vel, acc) == (pytest.approx(0.5), pytest.approx(0.5), pytest.approx(2.0))


def test_final_errors_validate_shapes() -> None:
    with pytest.raises(ValueError, match="goal"):
        reaching.final_errors(np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 2)), [0.0])
    with pytest.raises(ValueError, match="share one"):
        reaching.final_errors(np.zeros((3, 2)), np.zeros((2, 2)), np.zeros((3, 2)), [0, 0])


def test_reaching_time_of_an_exponential_approach() -> None:
    """||y - g|| = e^{-t}, ||dy|| = e^{-t}: the position threshold binds at t = ln(1000)."""
    dt = 1e-3
    t = np.arange(0.0, 10.0, dt)
    y = (2.0 + np.exp(-t))[:, None]
    dy = -np.exp(-t)[:, None]
    t_reach = reaching.reaching_time(t, y, dy, goal=[2.0])
    assert t_reach == pytest.approx(math.log(1000.0), abs=dt)


def test_reaching_time_waits_for_the_last_violation() -> None:
    t = np.arange(6) * 0.1
    y = np.array([1.0, 0.0, 0.0, 0.5, 0.0, 0.0])[:, None]  # leaves the goal at t = 0.3
    dy = np.zeros_like(y)
    assert reaching.reaching_time(t, y, dy, [0.0]) == pytest.approx(0.4)
    assert reaching.reaching_time(t, np.zeros_like(y), dy, [0.0]) == 0.0


def test_reaching_time_is_nan_when_never_reached_or_still_moving() -> None:
    t = np.linspace(0, 1, 11)
    y = np.zeros((11, 1))
    assert math.isnan(reaching.reaching_time(t, y + 0.01, y, [0.0]))
    moving = np.full((11, 1), 0.01)  # at the goal but faster than 5e-3 m/s
    assert math.isnan(reaching.reaching_time(t, y, moving, [0.0]))


# --------------------------------------------------------------------------- M12
def _sine(A: float, w: float, n: int = 4001):
    t = np.linspace(0.0, 2 * np.pi / w, n)
    y = A * np.sin(w * t)[:, None]
    dy = A * w * np.cos(w * t)[:, None]
    ddy = -A * w**2 * np.sin(w * t)[:, None]
    return t, y, dy, ddy


def test_jerk_of_a_sine_period() -> None:
    """y = A sin(wt) on one period: j = -A w^3 cos(wt), J = pi A^2 w^5."""
    A, w = 0.3, 2.0
    t, y, _, ddy = _sine(A, w)
    j = smoothness.jerk_profile(t, ddy)
    np.testing.assert_allclose(j[:, 0], -A * w**3 * np.cos(w * t), atol=1e-4)
    J = smoothness.integrated_squared_jerk(t, j)
    assert J == pytest.approx(np.pi * A**2 * w**5, rel=1e-5)
    j3 = smoothness.third_derivative(t, y)
    np.testing.assert_allclose(j3[5:-5, 0], -A * w**3 * np.cos(w * t[5:-5]), atol=1e-3)


@settings(max_examples=25, deadline=None)
@given(A=st.floats(0.01, 10.0), w=st.floats(0.2, 20.0))
def test_ldlj_of_a_sine_period_is_scale_and_rate_free(A: float, w: float) -> None:
    """(2pi/w)^3 / (A w)^2 * pi A^2 w^5 = 8 pi^4 for every A, w: LDLJ = -ln(8 pi^4)."""
    t, _, dy, ddy = _sine(A, w, n=2001)
    J = smoothness.integrated_squared_jerk(t, smoothness.jerk_profile(t, ddy))
    ldlj = smoothness.log_dimensionless_jerk(float(t[-1] - t[0]), float(np.abs(dy).max()), J)
    assert ldlj == pytest.approx(-math.log(8 * np.pi**4), abs=1e-4)


def test_ldlj_edge_cases() -> None:
    assert math.isnan(smoothness.log_dimensionless_jerk(1.0, 0.0, 1.0))
    assert smoothness.log_dimensionless_jerk(1.0, 1.0, 0.0) == math.inf
    with pytest.raises(ValueError, match="duration"):
        smoothness.log_dimensionless_jerk(0.0, 1.0, 1.0)


def test_jerk_ignores_repeated_stamps() -> None:
    t, _, _, ddy = _sine(1.0, 1.0, n=501)
    j = smoothness.jerk_profile(np.repeat(t, 2), np.repeat(ddy, 2, axis=0))
    np.testing.assert_allclose(j, smoothness.jerk_profile(t, ddy))


# --------------------------------------------------------------------------- M11
def test_acceleration_jump_at_a_known_step() -> None:
    """ddy = 0.1 t + [t >= 1]: every step changes by 0.1 dt except the one at t = 1."""
    dt = 0.01
    t = np.arange(0, 301) * dt
    ddy = (0.1 * t + (t >= 1.0 - 1e-12))[:, None]
    per, typical = smoothness.jumps_at_events(t, ddy, [1.0, 2.5], dt)
    assert typical == pytest.approx(0.1 * dt)
    assert per[0] == pytest.approx(1.0 + 0.1 * dt)
    assert per[1] == pytest.approx(0.1 * dt)
    assert smoothness.jump_ratio(per[0], typical) == pytest.approx(1001.0, rel=1e-9)


def test_acceleration_jump_window_is_two_steps_wide() -> None:
    dt = 0.01
    t = np.arange(0, 201) * dt
    ddy = (t >= 1.0 - 1e-12).astype(float)[:, None]  # the jump is the step from t = 0.99
    near, _ = smoothness.jumps_at_events(t, ddy, [1.01], dt)  # 0.99 is within 2 dt
    far, _ = smoothness.jumps_at_events(t, ddy, [1.02], dt)  # 0.99 is 3 dt away
    assert near[0] == 1.0
    assert far[0] == 0.0


def test_jump_ratio_conventions() -> None:
    assert smoothness.jump_ratio(2.0, 0.5) == 4.0
    assert smoothness.jump_ratio(1.0, 0.0) == math.inf
    assert smoothness.jump_ratio(0.0, 0.0) == 1.0


def test_event_after_the_run_has_no_window() -> None:
    t = np.arange(11) * 0.1
    per, _ = smoothness.jumps_at_events(t, t[:, None], [5.0], 0.1)
    assert math.isnan(per[0])
    with pytest.raises(ValueError, match="dt"):
        smoothness.jumps_at_events(t, t[:, None], [0.5], 0.0)
