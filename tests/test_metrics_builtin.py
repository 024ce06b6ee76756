"""The registered metrics on synthetic cells with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmpbench.metrics.registry import NotApplicable, evaluate, get
from dmpbench.scenarios.scenario import CellResult, Event, Scenario
from dmpbench.variants import Demo, Trajectory
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import metrics

T_D = 2.0


def arc(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Path f(u), f'(u), f''(u) of the synthetic 2-D demo."""
    f = np.column_stack([u**2 * (3 - 2 * u), 0.3 * np.sin(np.pi * u)])
    df = np.column_stack([6 * u - 6 * u**2, 0.3 * np.pi * np.cos(np.pi * u)])
    ddf = np.column_stack([6 - 12 * u, -0.3 * np.pi**2 * np.sin(np.pi * u)])
    return f, df, ddf


def make_demo(n: int = 801) -> Demo:
    t = np.linspace(0.0, T_D, n)
    return Demo(t, arc(t / T_D)[0])


DEMO = make_demo()


def timed(path, T_f: float, dt: float = 0.002, scale=1.0, offset=0.0) -> Trajectory:
    """Execute ``scale * path(u) + offset`` over ``T_f`` with exact time derivatives."""
    t = np.arange(0.0, T_f + dt / 2, dt)
    u = t / T_f
    f, df, ddf = path(u)
    return Trajectory(t=t, s=u, y=scale * f + offset, dy=scale * df / T_f, ddy=scale * ddf / T_f**2)


def cell_for(
    traj: Trajectory,
    T_f: float,
    demo: Demo = DEMO,
    goal=None,
    events: tuple[Event, ...] = (),
    dt: float = 0.002,
    step_times=None,
) -> CellResult:
    goal = traj.y[-1] if goal is None else np.asarray(goal, dtype=float)
    sc = Scenario(
        name="synthetic",
        demo="synthetic",
        goal=tuple(map(float, np.atleast_1d(goal))),
        y0=tuple(map(float, traj.y[0])),
        dt=dt,
        duration=T_f,
        events=events,
    )
    st_ = np.full(len(traj) - 1, 1e-5) if step_times is None else np.asarray(step_times)
    return CellResult(sc, "synthetic", demo, traj, st_)


def values(cell: CellResult, names: list[str] | None = None) -> dict[str, float | str]:
    return {m: v for m, v, _ in evaluate(cell, names)}


def test_import_registers_every_documented_metric() -> None:
    expected = {
        "goal_error", "via_point_error", "rmse_demo", "shape_error", "amplitude_ratio",
        "mirroring", "motion_extent", "peak_velocity_ratio", "peak_acceleration_ratio",
        "acceleration_profile_error", "velocity_profile_error", "acceleration_jump", "jerk",
        "dtw", "frechet", "path_length_ratio", "us_per_step",
    }  # fmt: skip
    assert expected <= set(metrics.available())
    for name in expected:
        m = get(name)
        assert m.description and m.units, name


def test_demo_replayed_is_perfect() -> None:
    v = values(cell_for(timed(arc, T_D), T_D))
    # exact up to linear interpolation between the two sample grids
    for key in ("rmse_demo.norm", "shape_error.norm", "dtw", "frechet", "swept_area.area"):
        assert v[key] == pytest.approx(0.0, abs=1e-5), key
    for key in ("acceleration_profile_error", "velocity_profile_error"):
        assert v[key] == pytest.approx(0.0, abs=2e-3), key  # demo derivatives are differenced
    for key in ("amplitude_ratio.x", "amplitude_ratio.y", "amplitude_ratio.overscaling"):
        assert v[key] == pytest.approx(1.0, abs=1e-9), key
    for key in ("peak_velocity_ratio.ratio", "peak_acceleration_ratio.ratio"):
        assert v[key] == pytest.approx(1.0, abs=2e-3), key
    assert v["mirroring.sign"] == 1.0
    assert v["mirroring.corr"] == pytest.approx(1.0)
    assert v["path_length_ratio"] == pytest.approx(1.0, abs=1e-6)
    assert v["goal_error.position"] == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=10, deadline=None)
@given(stretch=st.floats(0.25, 4.0))
def test_shape_metrics_are_invariant_to_the_commanded_duration(stretch: float) -> None:
    """The demo path executed slower or faster: no shape error, peak ratios stay 1."""
    T_f = stretch * T_D
    v = values(
        cell_for(timed(arc, T_f, dt=T_f / 1000), T_f),
        ["shape_error", "acceleration_profile_error", "peak_velocity_ratio", "dtw"],
    )
    assert v["shape_error.norm"] == pytest.approx(0.0, abs=1e-5)
    assert v["dtw"] == pytest.approx(0.0, abs=1e-5)
    assert v["acceleration_profile_error"] == pytest.approx(0.0, abs=2e-3)
    assert v["peak_velocity_ratio.ratio"] == pytest.approx(1.0, abs=2e-3)
    assert v["peak_velocity_ratio.peak"] == pytest.approx(
        v["peak_velocity_ratio.demo_peak"], rel=2e-3
    )


def test_a_scaled_copy_scores_its_scale() -> None:
    """y-axis doubled: A_y = 2, peak velocity/acceleration ratios and E_acc known."""
    T_f = T_D
    v = values(cell_for(timed(arc, T_f, scale=np.array([1.0, 2.0])), T_f))
    assert v["amplitude_ratio.x"] == pytest.approx(1.0)
    assert v["amplitude_ratio.y"] == pytest.approx(2.0)
    # E_acc = ||(0, f_y'')|| / ||f''||, f'' on the normalized grid
    u = np.linspace(0, 1, 500)
    _, _, ddf = arc(u)
    expected = math.sqrt(np.mean(ddf[:, 1] ** 2) / np.mean(np.sum(ddf**2, axis=1)))
    assert v["acceleration_profile_error"] == pytest.approx(expected, rel=5e-3)
    # the path through the doubled hump: residual is the extra hump
    assert v["shape_error.y"] == pytest.approx(0.3 * math.sqrt(0.5), rel=1e-2)
    assert v["shape_error.x"] == pytest.approx(0.0, abs=1e-5)
    # peak ratios: max ||(f_x', 2 f_y')|| / max ||f'||, and the same for f'' (same T).
    # The velocity peak moves to the doubled hump (1.257); the acceleration peak stays
    # at u = 0, where f'' = (6, 0) is untouched by the doubling (exactly 1).
    u = np.linspace(0, 1, 20001)
    _, df, ddf = arc(u)
    doubled = np.array([1.0, 2.0])
    expected = {
        key: np.linalg.norm(d * doubled, axis=1).max() / np.linalg.norm(d, axis=1).max()
        for key, d in (("peak_velocity_ratio", df), ("peak_acceleration_ratio", ddf))
    }
    assert expected["peak_velocity_ratio"] == pytest.approx(1.2566, abs=1e-4)
    assert expected["peak_acceleration_ratio"] == 1.0
    for key, ratio in expected.items():
        assert v[f"{key}.ratio"] == pytest.approx(ratio, rel=3e-3), key


def hump1d(u: np.ndarray):
    """A 1-DoF hump ending slightly above its start."""
    f = 0.4 * np.sin(np.pi * u) ** 2 + 0.2 * u
    df = 0.4 * np.pi * np.sin(2 * np.pi * u) + 0.2
    ddf = 0.8 * np.pi**2 * np.cos(2 * np.pi * u)
    return f[:, None], df[:, None], ddf[:, None]


def test_mirrored_copy_is_flagged_and_a_kept_hump_is_not() -> None:
    t = np.linspace(0, T_D, 601)
    demo = Demo(t, hump1d(t / T_D)[0])
    mirrored = timed(hump1d, T_D, scale=-1.0)
    v = values(cell_for(mirrored, T_D, demo=demo), ["mirroring", "amplitude_ratio"])
    assert v["mirroring.sign"] == -1.0
    assert v["mirroring.corr"] == pytest.approx(-1.0)
    assert v["amplitude_ratio.overscaling"] == pytest.approx(1.0)

    def kept(u):  # same hump, new goal below the start (DMP++-like)
        f, df, ddf = hump1d(u)
        return f - 0.6 * u[:, None], df - 0.6, ddf

    v = values(cell_for(timed(kept, T_D), T_D, demo=demo), ["mirroring"])
    assert v["mirroring.corr"] == pytest.approx(1.0)


def test_no_motion_is_reported() -> None:
    t = np.arange(0, T_D + 1e-9, 0.01)
    still = Trajectory(t, t / T_D, np.zeros((t.size, 2)), np.zeros((t.size, 2)),
                       np.zeros((t.size, 2)))  # fmt: skip
    v = values(cell_for(still, T_D), ["motion_extent", "amplitude_ratio", "jerk"])
    assert v["motion_extent"] == 0.0
    assert v["amplitude_ratio.overscaling"] == 0.0
    assert math.isnan(v["jerk.ldlj"])


def test_goal_error_and_overrun() -> None:
    """Constant speed to g, arriving 0.2 s after T_f, then holding still."""
    T_f, dt, late = 1.0, 0.001, 0.2
    t = np.arange(0.0, T_f + 0.5 + dt / 2, dt)
    arrive = T_f + late
    x = np.minimum(t / arrive, 1.0)
    y = np.column_stack([x, 2 * x])
    dy = np.where((t < arrive - 1e-12)[:, None], np.array([1.0, 2.0]) / arrive, 0.0)
    traj = Trajectory(t, t / T_f, y, dy, np.zeros_like(y))
    v = values(cell_for(traj, T_f, goal=[1.0, 2.0]), ["goal_error"])
    assert v["goal_error.position"] == pytest.approx(0.0, abs=1e-12)
    assert v["goal_error.velocity"] == pytest.approx(0.0, abs=1e-9)  # the positions' velocity
    # the positions' central difference settles one sample after the kink
    assert v["goal_error.overrun"] == pytest.approx(late, abs=1.5 * dt)
    assert v["goal_error.reached"] == 1.0
    v = values(cell_for(traj, T_f, goal=[1.0, 2.1]), ["goal_error"])
    assert v["goal_error.position"] == pytest.approx(0.1)
    assert v["goal_error.reached"] == 0.0
    assert v["goal_error.overrun"] == "not reached"  # a failure of the motion, not n/a
    note = {m: n for m, _, n in evaluate(cell_for(traj, T_f, goal=[1.0, 2.1]), ["goal_error"])}
    assert "never settles at the goal" in note["goal_error.overrun"]
    assert "ends 0.1 m from it at" in note["goal_error.overrun"]  # and at rest (~1e-12 m/s)


def test_goal_error_uses_the_displaced_goal() -> None:
    traj = timed(arc, T_D)
    g = traj.y[-1]
    ev = (Event(1.0, "goal", goal=tuple(g)),)
    v = values(cell_for(traj, T_D, goal=g + 5.0, events=ev), ["goal_error"])
    assert v["goal_error.position"] == pytest.approx(0.0, abs=1e-12)


def line(u: np.ndarray):
    f = np.column_stack([u, np.zeros_like(u)])
    return f, np.column_stack([np.ones_like(u), np.zeros_like(u)]), np.zeros_like(f)


def test_via_point_error_counts_only_points_reached_while_active() -> None:
    T_f = 4.0
    traj = timed(line, T_f, dt=0.01)  # y(t) = (t/4, 0)
    events = (
        Event(0.0, "via_points", group="obstacle", points=((0.25, 0.004), (0.9, 0.3))),
        Event(2.0, "via_points", group="obstacle", points=((0.6, 0.002), (0.75, 0.0005))),
        Event(0.0, "via_points", group="target", points=((0.5, 0.0),), phases=(0.5,)),
    )
    v = values(cell_for(traj, T_f, events=events), ["via_point_error"])
    # (0.25, .004) was passed at t = 1 before the obstacle moved: counted;
    # (0.9, 0.3) was still ahead (x = 0.5) when it moved at t = 2: skipped
    assert v["via_point_error.n_counted"] == 4
    assert v["via_point_error.n_skipped"] == 1
    assert v["via_point_error.max"] == pytest.approx(0.004)
    assert v["via_point_error.obstacle_0"] == pytest.approx(0.004)
    assert v["via_point_error.obstacle_0@2s"] == pytest.approx(0.002)
    assert v["via_point_error.obstacle_1"] == pytest.approx(0.0005)
    assert v["via_point_error.target_0"] == pytest.approx(0.0, abs=1e-12)
    assert v["via_point_error.phase_max"] == pytest.approx(0.0, abs=1e-12)
    assert v["via_point_error.passed"] == 0.0


def test_via_point_phase_error_uses_the_assigned_phase_from_info() -> None:
    T_f = 4.0
    traj = timed(line, T_f, dt=0.01)
    events = (Event(0.0, "via_points", group="target", points=((0.5, 0.0),)),)
    cell = cell_for(traj, T_f, events=events)
    assert "via_point_error.phase_max" not in values(cell, ["via_point_error"])
    cell.info["via_point_phases"] = [{"t": 0.0, "phases": {"target": [0.6]}}]
    v = values(cell, ["via_point_error"])
    assert v["via_point_error.max"] == pytest.approx(0.0, abs=1e-12)
    assert v["via_point_error.phase_max"] == pytest.approx(0.1)  # at s = 0.6, x = 0.6


def test_via_point_error_without_via_points_is_not_applicable() -> None:
    rows = evaluate(cell_for(timed(arc, T_D), T_D), ["via_point_error"])
    assert len(rows) == 1
    name, value, note = rows[0]
    assert name == "via_point_error" and value == "n/a" and "no via-point" in note


def integrated(t: np.ndarray, ddy: np.ndarray) -> Trajectory:
    """Positions from accelerations by semi-implicit Euler at the samples' step."""
    dt = t[1] - t[0]
    dy = np.vstack([np.zeros((1, ddy.shape[1])), np.cumsum(ddy[:-1] * dt, axis=0)])
    y = np.vstack([np.zeros((1, ddy.shape[1])), np.cumsum(dy[1:] * dt, axis=0)])
    return Trajectory(t, t / t[-1], y, dy, ddy)


def test_acceleration_jump_at_a_goal_event() -> None:
    dt, T_f = 0.01, 2.0
    t = np.arange(0.0, T_f + dt / 2, dt)
    ddy = (0.1 * t + (t > 1.0 + 1e-9))[:, None]  # the step lands one sample after t_e
    traj = integrated(t, ddy)  # the positions' second difference is ddy itself
    ev = (Event(1.0, "goal", goal=(0.0,), strict=True),)
    v = values(cell_for(traj, T_f, goal=[0.0], events=ev, dt=dt), ["acceleration_jump"])
    assert v["acceleration_jump.at_1s"] == pytest.approx(1.0 + 0.1 * dt)
    assert v["acceleration_jump.typical"] == pytest.approx(0.1 * dt)
    assert v["acceleration_jump.ratio"] == pytest.approx((1.0 + 0.1 * dt) / (0.1 * dt))


def test_acceleration_jump_sees_the_positions_not_the_report() -> None:
    """The same positions with a smooth reported acceleration: the step is still seen."""
    dt, T_f = 0.01, 2.0
    t = np.arange(0.0, T_f + dt / 2, dt)
    traj = integrated(t, (0.1 * t + (t > 1.0 + 1e-9))[:, None])
    smooth = Trajectory(t, traj.s, traj.y, traj.dy, 0.1 * t[:, None])
    ev = (Event(1.0, "goal", goal=(0.0,), strict=True),)
    v = values(cell_for(smooth, T_f, goal=[0.0], events=ev, dt=dt), ["acceleration_jump"])
    assert v["acceleration_jump.at_1s"] == pytest.approx(1.0 + 0.1 * dt)


def test_event_metrics_ignore_setup_events_at_the_start() -> None:
    ev = (Event(0.0, "via_points", group="g", points=((0.5, 0.0),)),)
    rows = evaluate(cell_for(timed(line, 1.0), 1.0, events=ev), ["acceleration_jump"])
    assert rows[0][1] == "n/a" and "no event" in rows[0][2]


def test_jerk_metric_of_a_sine_period() -> None:
    A, w = 0.2, 2 * np.pi
    T_f = 1.0

    def sine(u):
        f = A * np.sin(w * u)[:, None]
        return f, A * w * np.cos(w * u)[:, None], -A * w**2 * np.sin(w * u)[:, None]

    v = values(cell_for(timed(sine, T_f, dt=1e-4), T_f, demo=make_demo()), ["jerk"])
    # the third difference of positions; its end samples are one-sided (5e-4 of the total)
    assert v["jerk.integrated"] == pytest.approx(np.pi * A**2 * w**5, rel=1e-3)
    assert v["jerk.ldlj"] == pytest.approx(-math.log(8 * np.pi**4), abs=1e-3)
    assert v["jerk.peak"] == pytest.approx(A * w**3, rel=1e-4)


def test_us_per_step() -> None:
    times = np.r_[np.full(99, 20e-6), 1e-3]
    v = values(cell_for(timed(arc, T_D), T_D, step_times=times), ["us_per_step"])
    assert v["us_per_step.median"] == pytest.approx(20.0)
    assert 20.0 < v["us_per_step.p99"] < 1000.0
    assert v["us_per_step.mean"] == pytest.approx((99 * 20 + 1000) / 100)


def test_a_run_ending_before_T_f_is_not_applicable_for_aligned_metrics() -> None:
    traj = timed(arc, T_D)
    keep = traj.t <= 0.5 * T_D
    short = Trajectory(*(getattr(traj, k)[keep] for k in ("t", "s", "y", "dy", "ddy")))
    rows = {m: (v, n) for m, v, n in evaluate(cell_for(short, T_D), ["shape_error", "frechet"])}
    for name in ("shape_error", "frechet"):
        assert rows[name][0] == "n/a" and "before T_f" in rows[name][1]


def test_repeated_time_stamps_do_not_change_results() -> None:
    traj = timed(arc, T_D, dt=0.004)
    doubled = Trajectory(*(np.repeat(getattr(traj, k), 2, axis=0)
                           for k in ("t", "s", "y", "dy", "ddy")))  # fmt: skip
    a = values(cell_for(traj, T_D), ["jerk", "shape_error", "path_length_ratio"])
    b = values(cell_for(doubled, T_D), ["jerk", "shape_error", "path_length_ratio"])
    assert a == pytest.approx(b)


@pytest.mark.parametrize(
    ("status", "state"),
    [("not_applicable", "n/a"), ("failed", "failed"), ("timed_out", "timed out")],
)
def test_cells_that_did_not_run_give_rows_of_their_state_with_the_note(
    status: str, state: str
) -> None:
    cell = cell_for(timed(arc, T_D), T_D)
    cell.status, cell.note, cell.trajectory = status, "needs via_points", None
    rows = evaluate(cell, ["goal_error", "jerk"])
    assert [r[0] for r in rows] == ["goal_error", "jerk"]
    assert all(r[1] == state and r[2] == "needs via_points" for r in rows)


def test_swept_area_needs_two_dofs() -> None:
    t = np.linspace(0, T_D, 601)
    demo = Demo(t, hump1d(t / T_D)[0])
    with pytest.raises(NotApplicable, match="2 DoFs"):
        get("swept_area").fn(cell_for(timed(hump1d, T_D), T_D, demo=demo))


def test_unknown_metric_name_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="unknown metric 'nope'"):
        evaluate(cell_for(timed(arc, T_D), T_D), ["nope"])
