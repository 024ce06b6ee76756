"""Pose cells through the metric registry, on a synthetic pose run with known errors.

The pose is ``[x, y, z, q_w, q_x, q_y, q_z]`` (variants.pose).  In cells of a
scenario requiring ``orientation`` the built-in metrics measure the position
part in metres and :mod:`dmpbench.metrics.pose` adds the orientation errors in degrees.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from dmpbench.metrics.pose import orientation_at
from dmpbench.metrics.registry import evaluate, get
from dmpbench.scenarios.scenario import CellResult, Event, Scenario
from dmpbench.variants import Demo, Trajectory
from dmpbench.variants.core import quaternion as qt
from dmpbench.variants.pose.data import PoseDemo
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import metrics

T = 2.0
DT = 0.002
Q0 = np.array([0.0, 1.0, 0.0, 0.0])  # gripper pointing down
AXIS = np.array([0.2, -0.3, 1.0]) / np.linalg.norm([0.2, -0.3, 1.0])
TURN = 0.9  # rad, executed rotation about AXIS
DIRECTION = np.array([2.0, 1.0, -0.5]) / np.linalg.norm([2.0, 1.0, -0.5])
LENGTH = 0.4  # m, straight executed path along DIRECTION
P_START = np.array([0.4, -0.2, 0.3])

#: Known final errors put into the goal.
GOAL_OFFSET = np.array([0.002, -0.001, 0.002])  # 3 mm
GOAL_ANGLE_DEG = 2.0
#: Known via-point errors: (time on the path [s], offset [m], orientation offset [deg]).
VIAS = ((0.6, 4e-4, 0.3), (1.2, 7e-4, 1.5))
#: A point displaced (t = 0.5 s) before the path reaches it (t = 1.6 s): not counted.
STALE = (1.6, 0.0, 20.0)
LATE = (1.4, 2e-4, 0.8)  # its replacement


def _min_jerk(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (
        u**3 * (10 - 15 * u + 6 * u**2),
        30 * u**2 * (1 - u) ** 2,
        60 * u * (1 - u) * (1 - 2 * u),
    )


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


#: Unit vectors orthogonal to DIRECTION (via-point offsets) and rotation axes of the offsets.
NORMAL = _unit(np.cross(DIRECTION, [0.0, 0.0, 1.0]))
TILT = _unit(np.array([1.0, 0.5, 0.2]))


def pose_run(T_f: float = T, dt: float = DT) -> Trajectory:
    """Straight min-jerk position path and a min-jerk rotation about AXIS, exact derivatives."""
    t = np.arange(0.0, T_f + dt / 2, dt)
    s, ds, dds = _min_jerk(t / T_f)
    p = P_START + LENGTH * s[:, None] * DIRECTION
    dp = LENGTH * ds[:, None] / T_f * DIRECTION
    ddp = LENGTH * dds[:, None] / T_f**2 * DIRECTION
    q = qt.product(qt.exp(TURN * s[:, None] * AXIS), Q0)
    omega = TURN * ds[:, None] / T_f * AXIS  # fixed axis: ω = θ̇ k, ω̇ = θ̈ k
    domega = TURN * dds[:, None] / T_f**2 * AXIS
    return Trajectory(
        t=t,
        s=t / T_f,
        y=np.hstack([p, q]),
        dy=np.hstack([dp, omega]),
        ddy=np.hstack([ddp, domega]),
    )


def pose_demo() -> PoseDemo:
    """A curved demo whose orientation turns about another axis than the run's."""
    t = np.linspace(0.0, 2.5, 501)
    u = t / 2.5
    s = _min_jerk(u)[0]
    p = P_START + np.column_stack([0.35 * s, 0.2 * s, 0.08 * np.sin(np.pi * u)])
    q = qt.product(qt.exp(0.5 * s[:, None] * np.array([0.0, 0.0, 1.0])), Q0)
    return PoseDemo.from_arrays(t, p, q)


def pose_at(traj: Trajectory, t: float, offset: float, angle_deg: float) -> np.ndarray:
    """The run's pose at sample time ``t``, moved ``offset`` across the path and turned."""
    k = round(t / DT)
    p = traj.y[k, :3] + offset * NORMAL
    q = qt.product(qt.exp(np.deg2rad(angle_deg) * TILT), traj.y[k, 3:])
    return np.concatenate([p, q])


def _tup(x: np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in x)


def pose_cell(traj: Trajectory | None = None, requires=frozenset({"orientation"})) -> CellResult:
    """The synthetic pose cell: goal and via-points with the known errors above."""
    traj = pose_run() if traj is None else traj
    goal = np.concatenate(
        [
            traj.y[-1, :3] + GOAL_OFFSET,
            qt.product(qt.exp(np.deg2rad(GOAL_ANGLE_DEG) * TILT), traj.y[-1, 3:]),
        ]
    )
    events = (
        Event(0.0, "via_points", group="box", points=tuple(_tup(pose_at(traj, *v)) for v in VIAS)),
        Event(0.0, "via_points", group="moving", points=(_tup(pose_at(traj, *STALE)),)),
        Event(0.5, "via_points", group="moving", points=(_tup(pose_at(traj, *LATE)),)),
    )
    sc = Scenario(
        name="synthetic_pose",
        demo="synthetic",
        goal=_tup(goal),
        y0=_tup(traj.y[0]),
        dt=DT,
        duration=T,
        events=events,
        requires=requires,
    )
    return CellResult(sc, "synthetic", pose_demo(), traj, np.full(len(traj) - 1, 1e-5))


def position_cell(cell: CellResult) -> CellResult:
    """The same cell with positions only (3-DoF demo, run, goal, start and via-points)."""
    tr, sc, d = cell.trajectory, cell.scenario, cell.demo
    events = tuple(
        Event(e.t, e.kind, group=e.group, points=tuple(p[:3] for p in e.points)) for e in sc.events
    )
    sc3 = Scenario(
        name=sc.name,
        demo=sc.demo,
        goal=sc.goal[:3],
        y0=sc.y0[:3],
        dt=sc.dt,
        duration=sc.duration,
        events=events,
    )
    tr3 = Trajectory(t=tr.t, s=tr.s, y=tr.y[:, :3], dy=tr.dy[:, :3], ddy=tr.ddy[:, :3])
    return CellResult(sc3, cell.variant, Demo(d.t, d.y[:, :3]), tr3, cell.step_times)


def values(cell: CellResult, names: list[str] | None = None) -> dict[str, float]:
    return {m: v for m, v, _ in evaluate(cell, names)}


BUILTIN = [
    n for n in metrics.available() if get(n).fn.__module__.startswith("dmpbench.metrics.builtin.")
]


@pytest.fixture(scope="module")
def pose_values() -> dict[str, float]:
    return values(pose_cell())


def test_goal_errors_split_into_metres_and_degrees(pose_values) -> None:
    v = pose_values
    assert v["goal_error.position"] == pytest.approx(np.linalg.norm(GOAL_OFFSET), rel=1e-9)
    assert v["orientation_goal_error_deg"] == pytest.approx(GOAL_ANGLE_DEG, rel=1e-9)
    # ṗ only (Q̇ is not 0), from the positions: one-sided difference at the end, O(dt²)
    assert v["goal_error.velocity"] == pytest.approx(0.0, abs=1e-5)
    assert v["goal_error.reached"] == 0.0  # 3 mm off: the position never reaches the goal
    assert get("goal_error").units.startswith("m,")
    assert get("orientation_goal_error_deg").units == "deg"


def test_via_point_errors_split_into_metres_and_degrees(pose_values) -> None:
    v = pose_values
    (_, d1, a1), (_, d2, a2), (_, d3, a3) = *VIAS, LATE
    assert v["via_point_error.n_counted"] == 3.0  # the stale point is not counted
    assert v["via_point_error.n_skipped"] == 1.0
    assert v["via_point_error.box_0"] == pytest.approx(d1, rel=1e-6)
    assert v["via_point_error.box_1"] == pytest.approx(d2, rel=1e-6)
    assert v["via_point_error.moving_0"] == pytest.approx(d3, rel=1e-6)
    assert v["via_point_error.max"] == pytest.approx(d2, rel=1e-6)
    assert v["via_point_error.passed"] == 1.0
    o = "orientation_via_point_error_deg"
    assert v[f"{o}.n_counted"] == 3.0
    assert v[f"{o}.box_0"] == pytest.approx(a1, rel=1e-6)
    assert v[f"{o}.box_1"] == pytest.approx(a2, rel=1e-6)
    assert v[f"{o}.moving_0"] == pytest.approx(a3, rel=1e-6)
    assert v[f"{o}.max"] == pytest.approx(a2, rel=1e-6)  # not STALE's 20°
    assert get(o).units == "deg"


def test_builtin_metrics_of_a_pose_cell_are_those_of_its_position_part(pose_values) -> None:
    """Every built-in row equals the 3-DoF cell's: no metres mixed with quaternion components."""
    pos = values(position_cell(pose_cell()), BUILTIN)
    pose = {k: v for k, v in pose_values.items() if k.split(".")[0] in BUILTIN}
    assert pose.keys() == pos.keys()
    for key, val in pos.items():
        if isinstance(val, str):  # the state of a missing value
            assert pose[key] == val, key
        else:
            assert pose[key] == pytest.approx(val, rel=1e-12, abs=1e-15, nan_ok=True), key
    assert not [k for k in pose if re.search(r"\.q\d$", k)]  # rows x, y, z only
    assert {"shape_error.z", "rmse_demo.z", "amplitude_ratio.z", "mirroring.sign.z"} <= set(pose)


def test_position_only_values_are_the_known_ones(pose_values) -> None:
    """The straight run against the curved demo: known amplitude along the path, no mirroring."""
    v = pose_values
    # the run's x extent is LENGTH * DIRECTION_x, the demo's 0.35 m (+ its lift's zero x)
    assert v["amplitude_ratio.x"] == pytest.approx(LENGTH * DIRECTION[0] / 0.35, rel=1e-6)
    assert v["motion_extent"] == pytest.approx(LENGTH, rel=1e-9)
    assert v["mirroring.sign.x"] == 1.0


def test_orientation_rates_of_the_synthetic_run(pose_values) -> None:
    peak_speed = TURN * 1.875 / T  # max of the min-jerk speed is 15/8 per unit time
    assert pose_values["angular_velocity_peak"] == pytest.approx(peak_speed, rel=1e-6)


def test_a_7_dof_cell_without_orientation_keeps_every_column() -> None:
    cell = pose_cell(requires=frozenset())
    v = values(cell, ["goal_error", "orientation_goal_error_deg"])
    diff = np.asarray(cell.scenario.goal) - cell.trajectory.y[-1]
    assert v["goal_error.position"] == pytest.approx(np.linalg.norm(diff), rel=1e-12)
    assert v["goal_error.position"] > np.linalg.norm(GOAL_OFFSET) * 1.5  # quaternion part in
    assert v["orientation_goal_error_deg"] == "n/a"


def test_orientation_cells_without_a_position_part_are_not_applicable() -> None:
    tr = pose_run()
    q_only = Trajectory(t=tr.t, s=tr.s, y=tr.y[:, 3:], dy=tr.dy[:, 3:], ddy=tr.ddy[:, 3:])
    d = pose_demo()
    sc = Scenario(
        name="q", demo="q", goal=_tup(tr.y[-1, 3:]), dt=DT, requires=frozenset({"orientation"})
    )
    cell = CellResult(sc, "synthetic", Demo(d.t, d.y[:, 3:]), q_only, np.zeros(0))
    rows = {m: (v, note) for m, v, note in evaluate(cell, ["goal_error", "shape_error"])}
    for name in ("goal_error", "shape_error"):
        value, note = rows[name]
        assert value == "n/a" and "no position part" in note, name


def test_orientation_at_interpolates_on_the_geodesic() -> None:
    tr = pose_run()
    t, q = tr.t, tr.y[:, 3:]
    np.testing.assert_allclose(orientation_at(t, q, t[[0, 7, -1]]), q[[0, 7, -1]], atol=1e-15)
    np.testing.assert_allclose(orientation_at(t, q, [-1.0, T + 1]), q[[0, -1]], atol=1e-15)
    with pytest.raises(ValueError, match="quaternions"):
        orientation_at(t, q[:, :3], [0.5])


@settings(max_examples=25, deadline=None)
@given(
    eta=st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3),
    lam=st.floats(0.0, 1.0),
)
def test_orientation_at_splits_the_rotation_angle(eta: list[float], lam: float) -> None:
    """``angle(Q_0, Q(λ)) = λ θ`` and ``angle(Q(λ), Q_1) = (1 − λ) θ`` between two samples."""
    q0 = qt.product(qt.exp(np.array([0.3, -0.2, 0.1])), Q0)
    q1 = qt.product(qt.exp(np.array(eta)), q0)
    theta = float(qt.angle(q1, q0))
    (qm,) = orientation_at([0.0, 2.0], np.array([q0, q1]), [2.0 * lam])
    assert float(qt.angle(qm, q0)) == pytest.approx(lam * theta, abs=1e-9)
    assert float(qt.angle(q1, qm)) == pytest.approx((1 - lam) * theta, abs=1e-9)
