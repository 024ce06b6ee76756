"""Kinematics from the executed positions, state consistency and position jumps."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmpbench.metrics import kinematics
from dmpbench.metrics.registry import evaluate
from dmpbench.scenarios.scenario import CellResult, Event, Scenario
from dmpbench.variants import Demo, Trajectory
from hypothesis import given, settings
from hypothesis import strategies as st

finite = st.floats(-5.0, 5.0, allow_nan=False)


def semi_implicit(t: np.ndarray, ddy: np.ndarray, y0: float = 0.0, v0: float = 0.0):
    """Positions and velocities integrating ``ddy`` by semi-implicit Euler."""
    dt = t[1] - t[0]
    dy = v0 + np.concatenate([[0.0], np.cumsum(ddy[:-1] * dt)])
    y = y0 + np.concatenate([[0.0], np.cumsum(dy[1:] * dt)])
    return y[:, None], dy[:, None], ddy[:, None]


@settings(max_examples=30, deadline=None)
@given(a=finite, b=finite, c=finite, dt=st.sampled_from([0.001, 0.004, 0.02]))
def test_derivatives_of_a_quadratic_are_exact(a: float, b: float, c: float, dt: float) -> None:
    t = np.arange(0.0, 1.0 + dt / 2, dt)
    y = (a + b * t + c * t**2)[:, None]
    v, acc = kinematics.executed_derivatives(t, y)
    assert np.allclose(v[:, 0], b + 2 * c * t, atol=1e-9 * (1 + abs(b) + abs(c)) / dt)
    assert np.allclose(acc[:, 0], 2 * c, atol=1e-6 * (1 + abs(c)) / dt**2)


def test_a_step_of_the_acceleration_stays_a_step() -> None:
    t = np.arange(0.0, 2.0 + 0.005, 0.01)
    y, _, ddy = semi_implicit(t, np.where(t > 1.0 + 1e-9, 1.0, 0.0))
    _, acc = kinematics.executed_derivatives(t, y)
    assert np.allclose(acc[1:-1, 0], ddy[1:-1, 0], atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(coef=st.lists(finite, min_size=4, max_size=4), dt=st.sampled_from([0.002, 0.02]))
def test_a_state_integrated_by_the_variant_is_consistent(coef: list[float], dt: float) -> None:
    """Semi-implicit Euler, explicit Euler or exact derivatives: each scores about 0."""
    t = np.arange(0.0, 3.0 + dt / 2, dt)
    ddy = 1.0 + coef[0] * np.sin(coef[1] * t) + coef[2] * np.cos(coef[3] * t)
    y, dy, a = semi_implicit(t, ddy)
    c_v, c_a = kinematics.state_consistency(t, y, dy, a)
    assert c_v < 1e-9 and c_a < 1e-6
    # explicit Euler: y_{k+1} = y_k + dt dy_k, dy_{k+1} = dy_k + dt ddy_k
    ye = np.concatenate([[0.0], np.cumsum(dy[:-1, 0] * dt)])[:, None]
    c_v, _ = kinematics.state_consistency(t, ye, dy, a)
    assert c_v < 1e-9


def test_analytic_derivatives_are_consistent_and_noisy_positions_are_not() -> None:
    t = np.arange(0.0, 2.0 + 0.002, 0.004)
    w = 2 * math.pi
    y = np.column_stack([np.sin(w * t), t**2])
    dy = np.column_stack([w * np.cos(w * t), 2 * t])
    ddy = np.column_stack([-(w**2) * np.sin(w * t), 2 + 0 * t])
    c_v, c_a = kinematics.state_consistency(t, y, dy, ddy)
    assert c_v < 1e-3 and c_a < 1e-3
    noise = np.random.default_rng(1).standard_normal(y.shape)
    _, c_a = kinematics.state_consistency(t, y + 1e-4 * noise, dy, ddy)  # 0.1 mm
    assert c_a > kinematics.ACCELERATION_CONSISTENCY_TOL
    c_v, _ = kinematics.state_consistency(t, y + 1e-3 * noise, dy, ddy)  # 1 mm
    assert c_v > kinematics.VELOCITY_CONSISTENCY_TOL


def test_a_motionless_state_is_consistent() -> None:
    t = np.linspace(0.0, 1.0, 101)
    y = 0.3 + 1e-16 * (np.arange(202).reshape(101, 2) % 2)  # rounding noise only
    z = 1e-18 * np.ones((101, 2))
    assert kinematics.state_consistency(t, y, z, z) == pytest.approx((0.0, 0.0), abs=1e-4)


def test_event_windows_are_left_out_of_the_consistency() -> None:
    t = np.arange(0.0, 2.0 + 0.005, 0.01)
    y, dy, ddy = semi_implicit(t, np.sin(t))
    bad = ddy.copy()
    bad[100] += 50.0  # one logged acceleration at the event is off
    assert kinematics.state_consistency(t, y, dy, bad)[1] > 1.0
    assert kinematics.state_consistency(t, y, dy, bad, event_times=[1.0])[1] < 1e-6


@settings(max_examples=25, deadline=None)
@given(jump=st.floats(1.5, 50.0), dv=st.floats(-0.5, 0.5), da=st.floats(-20.0, 20.0))
def test_only_a_jump_in_position_exceeds_the_largest_step(
    jump: float, dv: float, da: float
) -> None:
    """Steps of the acceleration or the velocity at the event stay below one; of y, above.

    ``jump`` is in units of the run's largest step (smaller jumps are not seen).
    """
    dt = 0.01
    t = np.arange(0.0, 2.0 + dt / 2, dt)
    after = t > 1.0 + 1e-9
    y, _, _ = semi_implicit(t, np.where(after, da, 0.0), v0=1.0)
    y[:, 0] += dv * np.where(after, t - 1.0, 0.0)  # a kink: a step of the velocity
    per, ref = kinematics.position_jumps(t, y, [1.0], dt)
    assert per[0] / ref < kinematics.POSITION_JUMP_TOL
    y[after, 0] += jump * ref
    per, ref = kinematics.position_jumps(t, y, [1.0], dt)
    assert per[0] / ref > kinematics.POSITION_JUMP_TOL


def _cell(traj: Trajectory, events: tuple[Event, ...] = (), goal: float = 1.0) -> CellResult:
    sc = Scenario(
        name="synthetic", demo="synthetic", goal=(goal,), y0=(0.0,), dt=0.01,
        duration=1.0, events=events,
    )  # fmt: skip
    demo = Demo(traj.t, traj.y)
    return CellResult(sc, "synthetic", demo, traj, np.full(len(traj) - 1, 1e-5))


def _rows(cell: CellResult, names: list[str]) -> dict[str, float]:
    return {m: v for m, v, _ in evaluate(cell, names)}


def test_failure_names_each_reason() -> None:
    t = np.arange(0.0, 1.5 + 0.005, 0.01)
    u = np.minimum(t, 1.0)
    y = (3 * u**2 - 2 * u**3)[:, None]
    dy = np.where(t < 1.0, 6 * u - 6 * u**2, 0.0)[:, None]
    ddy = np.where(t < 1.0, 6 - 12 * u, 0.0)[:, None]
    ok = Trajectory(t, u, y, dy, ddy)
    rows = _rows(_cell(ok), ["failure", "state_consistency"])
    assert rows["failure.any"] == 0.0 and rows["state_consistency.flagged"] == 0.0
    assert rows["failure.goal_not_reached"] == 0.0
    assert _rows(_cell(ok, goal=1.1), ["failure"])["failure.goal_not_reached"] == 1.0
    ev = (Event(0.5, "goal", goal=(1.0,)),)
    jumped = Trajectory(t, u, y + 0.2 * (t > 0.5 + 1e-9)[:, None], dy, ddy)
    rows = _rows(_cell(jumped, ev, goal=1.2), ["failure", "position_jump"])
    assert rows["failure.position_jump"] == 1.0 and rows["position_jump.jumped"] == 1.0
    assert rows["position_jump.max"] == pytest.approx(0.2, rel=0.05)
    lying = Trajectory(t, u, y, 0 * dy, 0 * ddy)  # reports standing still
    rows = _rows(_cell(lying), ["failure"])
    assert rows["failure.inconsistent_state"] == 1.0 and rows["failure.any"] == 1.0


def test_position_jump_without_events_is_not_applicable() -> None:
    t = np.linspace(0.0, 1.0, 101)
    traj = Trajectory(t, t, t[:, None], np.ones((101, 1)), np.zeros((101, 1)))
    (row,) = evaluate(_cell(traj), ["position_jump"])
    assert row[1] == "n/a" and "no event" in row[2]
