"""The plant between command and measurement: tracking, hold, push, noise, and the cell using it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.engine.plant import PlantRun, release_error
from dmpbench.engine.serial import scenario_from_dict, scenario_to_dict
from dmpbench.scenarios.plant import Plant
from dmpbench.scenarios.scenario import Scenario
from hypothesis import given, settings
from hypothesis import strategies as st

DT = 0.01


def _scenario(plant: Plant | None) -> Scenario:
    return Scenario(name="plant_test", demo="demo_data1", goal=(0.3,), dt=DT, plant=plant)


@settings(max_examples=30, deadline=None)
@given(lag=st.floats(1e-3, 1.0), steps=st.integers(1, 50), c=st.floats(-1.0, 1.0))
def test_the_lag_is_the_exact_first_order_response_to_a_held_command(lag, steps, c):
    run = PlantRun(Plant(lag=lag), np.zeros(1), DT)
    for k in range(steps):
        run.follow(np.array([c]), (k + 1) * DT, DT)
    assert run.x[0] == pytest.approx(c * (1.0 - math.exp(-steps * DT / lag)), abs=1e-12)


def test_a_hold_freezes_the_robot_then_it_tracks_again():
    run = PlantRun(Plant(hold_start=0.1, hold_duration=0.2), np.zeros(1), DT)
    xs = [run.follow(np.array([(k + 1) * 0.01]), (k + 1) * DT, DT)[0] for k in range(40)]
    assert xs[8] == pytest.approx(0.09)  # t = 0.09: still tracking
    assert all(x == xs[8] for x in xs[9:29])  # t in [0.1, 0.3): held
    assert xs[29] == pytest.approx(0.30)  # released onto the command


def _released(release: float, command, steps: int = 60) -> np.ndarray:
    """Positions of a robot held over t in [0.1, 0.3) that follows ``command(t)``."""
    run = PlantRun(Plant(hold_start=0.1, hold_duration=0.2, release=release), np.zeros(1), DT)
    for k in range(steps):
        run.follow(np.array([command((k + 1) * DT)]), (k + 1) * DT, DT)
    return np.array(run.positions)[:, 0]


@settings(max_examples=30, deadline=None)
@given(release=st.floats(0.01, 0.5), speed=st.floats(-2.0, 2.0), offset=st.floats(-1.0, 1.0))
def test_a_released_robot_starts_from_rest_and_rejoins_the_command_critically_damped(
    release, speed, offset
):
    command = lambda t: offset + speed * t  # noqa: E731
    x = _released(release, command, steps=400)
    t = DT * np.arange(x.size)
    k = round(0.29 / DT)  # the last held sample: the release starts here
    assert np.all(x[round(0.1 / DT) : k + 1] == x[k])
    error = command(t[k:]) - x[k:]
    e0, rate = command(t[k]) - x[k], speed  # the robot at rest, the command moving
    omega = 1.0 / release
    expected = (e0 + (rate + omega * e0) * (t[k:] - t[k])) * np.exp(-omega * (t[k:] - t[k]))
    assert error == pytest.approx(expected, abs=1e-9)


def test_the_release_error_is_continuous_and_starts_at_rest():
    e = release_error(0.05, np.array([0.2]), np.array([0.3]), 0.0)
    assert e[0] == pytest.approx(0.2)
    h = 1e-7  # d/dt of the error at 0 is the command's rate: the robot's velocity is 0
    rate = (release_error(0.05, np.array([0.2]), np.array([0.3]), h) - e) / h
    assert rate[0] == pytest.approx(0.3, rel=1e-4)
    assert abs(release_error(0.05, np.array([0.2]), np.array([0.3]), 2.0)[0]) < 1e-12


def test_without_a_release_time_constant_the_robot_snaps_back_to_the_command():
    x = _released(0.0, lambda t: t)
    assert x[30] == pytest.approx(0.30)  # at the first sample after the hold


def test_a_push_displaces_the_robot_once_and_perfect_tracking_undoes_it():
    run = PlantRun(Plant(push_times=(0.05,), push_offset=(0.2,)), np.zeros(1), DT)
    xs = [run.follow(np.zeros(1), (k + 1) * DT, DT)[0] for k in range(10)]
    assert xs[4] == pytest.approx(0.2) and xs[3] == 0.0 and xs[5] == 0.0


def test_measurement_noise_is_bounded_seeded_and_leaves_the_robot_where_it_is():
    a, b = (PlantRun(Plant(noise=1e-3, seed=3), np.ones(2), DT) for _ in range(2))
    ma = np.array([a.measured() for _ in range(200)])
    mb = np.array([b.measured() for _ in range(200)])
    assert np.array_equal(ma, mb)
    assert np.abs(ma - 1.0).max() <= 1e-3 and np.abs(ma - 1.0).max() > 5e-4
    assert np.array_equal(a.x, np.ones(2))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"lag": -0.1}, "lag"),
        ({"hold_start": 1.0}, "hold_duration > 0"),
        ({"hold_duration": 1.0}, "without hold_start"),
        ({"push_times": (1.0,)}, "push_offset"),
        ({"noise": math.nan}, "noise"),
        ({"seed": 1.5}, "seed"),
        ({"release": 0.05}, "release given without a hold"),
        ({"release": -0.05, "hold_start": 1.0, "hold_duration": 0.5}, "release"),
        ({"release": 0.05, "hold_start": 1.0, "hold_duration": 0.5, "lag": 0.05}, "lag = 0"),
        (
            {
                "release": 0.05,
                "hold_start": 1.0,
                "hold_duration": 0.5,
                "push_times": (2.0,),
                "push_offset": (0.1,),
            },
            "push cannot be combined with a released hold",
        ),
    ],
)
def test_bad_plants_are_refused_naming_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Plant(**kwargs)


def test_a_push_offset_of_the_wrong_size_is_refused():
    with pytest.raises(ValueError, match="push_offset has 2 values for 1 DoFs"):
        PlantRun(Plant(push_times=(0.1,), push_offset=(0.1, 0.2)), np.zeros(1), DT)


def test_perfect_tracking_executes_the_commanded_positions():
    open_loop = run_cell(_scenario(None), "dmp")
    tracked = run_cell(_scenario(Plant()), "dmp")
    assert open_loop.status == tracked.status == "ok"
    assert np.array_equal(open_loop.trajectory.y, tracked.trajectory.y)
    assert np.array_equal(open_loop.trajectory.t, tracked.trajectory.t)


def test_the_cell_records_the_plants_trajectory_and_feeds_its_measurement():
    plant = Plant(hold_start=1.0, hold_duration=0.5)
    held = run_cell(_scenario(plant), "dmp").trajectory
    k0, k1 = round(1.0 / DT), round(1.5 / DT)
    assert np.all(held.y[k0:k1] == held.y[k0])  # the executed positions are the plant's
    stopping = run_cell(
        dataclasses.replace(_scenario(plant), variant_params={"dmp": {"phase_stopping": 1e5}}),
        "dmp",
    ).trajectory
    assert stopping.s[k1] < held.s[k1] - 0.1  # phase stopping saw the hold


def test_a_scenario_with_a_plant_survives_the_run_directory_round_trip():
    sc = _scenario(Plant(lag=0.05, push_times=(0.5, 1.0), push_offset=(0.1,), noise=1e-3))
    assert scenario_from_dict(scenario_to_dict(sc)) == sc
    held = _scenario(Plant(hold_start=0.5, hold_duration=0.2, release=0.05))
    assert scenario_from_dict(scenario_to_dict(held)) == held
    assert scenario_from_dict(scenario_to_dict(_scenario(None))).plant is None


def test_the_measured_velocity_is_the_robots_backward_difference():
    run = PlantRun(Plant(hold_start=0.02, hold_duration=0.02, noise=1e-3), np.zeros(1), DT)
    assert np.array_equal(run.measured_velocity(), np.zeros(1))  # at rest before the first step
    run.follow(np.array([0.1]), DT, DT)
    assert run.measured_velocity()[0] == pytest.approx(0.1 / DT)  # not noisy
    run.follow(np.array([0.2]), 2 * DT, DT)  # held
    assert run.measured_velocity()[0] == 0.0
