"""Kinematic-limit violations (M14) with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from metrics.constraints import limit_violations, violation
from metrics.registry import evaluate
from scenarios.scenario import CellResult, Scenario
from variants import Demo, Trajectory

T = np.linspace(0.0, 1.0, 20001)
SINE = np.sin(2 * np.pi * T)[:, None]


def test_violations_of_a_sine_against_symmetric_limits() -> None:
    """|sin 2πt| > 0.5 two thirds of the time; ∫ max(0, |sin| − 0.5) = √3/π − 1/3."""
    v = limit_violations(T, SINE, -0.5, 0.5, slack=0.3)
    assert v["soft"] == pytest.approx(0.5, abs=1e-8)
    assert v["hard"] == pytest.approx(0.2, abs=1e-8)
    assert v["time_fraction"] == pytest.approx(2 / 3, abs=1e-4)
    assert v["integrated"] == pytest.approx(math.sqrt(3) / math.pi - 1 / 3, abs=1e-6)


def test_inside_the_limits_nothing_is_violated() -> None:
    v = limit_violations(T, 0.4 * SINE, -0.5, 0.5)
    assert v == {"soft": 0.0, "hard": 0.0, "time_fraction": 0.0, "integrated": 0.0}


def test_violation_takes_the_worst_dof_and_validates_limits() -> None:
    x = np.array([[0.0, 2.0], [-3.0, 0.0]])
    np.testing.assert_allclose(violation(x, [-1.0, -1.0], [1.0, 1.0]), [1.0, 2.0])
    with pytest.raises(ValueError, match="lower limits"):
        violation(x, 1.0, -1.0)
    with pytest.raises(ValueError, match="slack"):
        limit_violations(T, SINE, -1.0, 1.0, slack=-0.1)


def _cell(extras: dict) -> CellResult:
    w = 2 * np.pi
    traj = Trajectory(T, T, SINE, w * np.cos(w * T)[:, None], -(w**2) * SINE)
    sc = Scenario("lim", "synthetic", goal=(0.0,), dt=T[1], duration=1.0, extras=extras)
    return CellResult(sc, "v", Demo(T, SINE), traj, np.full(T.size - 1, 1e-6))


def test_limit_violation_metric_reads_scenario_limits() -> None:
    limits = {"position": (-0.5, 0.5), "velocity": (-10.0, 10.0), "slack": (0.3, 0.0, 0.0)}
    rows = {m: v for m, v, _ in evaluate(_cell({"limits": limits}), ["limit_violation"])}
    assert rows["limit_violation.position.soft"] == pytest.approx(0.5, abs=1e-8)
    assert rows["limit_violation.position.hard"] == pytest.approx(0.2, abs=1e-8)
    assert rows["limit_violation.velocity.soft"] == 0.0
    assert not any(k.startswith("limit_violation.acceleration") for k in rows)


def test_limit_violation_without_limits_is_not_applicable() -> None:
    ((name, value, note),) = evaluate(_cell({}), ["limit_violation"])
    assert name == "limit_violation" and math.isnan(value) and "no kinematic limits" in note
