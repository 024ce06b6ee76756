"""Pose (position + unit quaternion) variants and the packing scenarios (paper Sec. 2, Sec. 5)."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.metrics.registry import evaluate
from dmpbench.scenarios.pose import packing_demo
from dmpbench.scenarios.scenario import get
from dmpbench.variants.core import quaternion as qt
from dmpbench.variants.pose.data import PoseDemo, PoseTrajectory
from dmpbench.variants.pose.primitive import OrientationVariant

from dmpbench import metrics, variants

DT = 0.004  # twice the scenario's 2 ms, to keep the tests fast


@pytest.fixture(scope="module")
def packing():
    sc = dataclasses.replace(get("pose_packing"), dt=DT)
    cell = run_cell(sc, "dmp_pp_pose")
    assert cell.status == "ok", cell.note
    return sc, cell, PoseTrajectory.from_trajectory(cell.trajectory)


@pytest.fixture(scope="module")
def packing_obstacle():
    sc = dataclasses.replace(get("pose_packing_obstacle"), dt=DT)
    cell = run_cell(sc, "dmp_pp_pose")
    assert cell.status == "ok", cell.note
    return sc, cell, PoseTrajectory.from_trajectory(cell.trajectory)


def _rows(cell) -> dict[str, tuple[float, str]]:
    return {name: (value, note) for name, value, note in evaluate(cell)}


def test_pose_variant_meets_position_and_orientation_goal(packing):
    sc, cell, tr = packing
    g = sc.final_goal()
    assert np.linalg.norm(tr.position[-1] - g[:3]) < 1e-3
    assert metrics.get("orientation_goal_error_deg").fn(cell) < 0.05
    assert qt.angle(sc.goal[3:], g[3:]) > np.deg2rad(20)  # the goal orientation did move


def test_pose_variant_passes_the_final_box_via_points_with_their_orientation(packing):
    sc, _, tr = packing
    final = [e for e in sc.events if e.kind == "via_points" and e.group == "target"][-1]
    for vp in np.asarray(final.points):
        k = int(np.argmin(np.linalg.norm(tr.position - vp[:3], axis=1)))
        assert np.linalg.norm(tr.position[k] - vp[:3]) < 1e-3
        assert np.rad2deg(qt.angle(tr.quaternion[k], vp[3:])) < 0.1


def test_orientation_is_continuous_through_the_goal_changes(packing):
    _, _, tr = packing
    assert np.all(np.abs(np.linalg.norm(tr.quaternion, axis=1) - 1) < 1e-12)
    assert np.all(np.sum(tr.quaternion[1:] * tr.quaternion[:-1], axis=1) > 0)  # no sign flips
    step_angle = qt.angle(tr.quaternion[1:], tr.quaternion[:-1])
    assert np.max(step_angle) <= 1.01 * DT * np.max(np.linalg.norm(tr.omega, axis=1)) + 1e-9
    # ω changes by at most dt·max||ω̇|| per step (no jumps at the 30 Hz box updates)
    dw = np.linalg.norm(np.diff(tr.omega, axis=0), axis=1)
    assert np.max(dw) <= 1.05 * DT * np.max(np.linalg.norm(tr.domega, axis=1)) + 1e-9
    # the stored rates are the time derivatives of the stored quaternion
    fd = np.gradient(tr.quaternion, tr.t, axis=0)
    q_dot = 0.5 * qt.product(np.column_stack([np.zeros(len(tr.t)), tr.omega]), tr.quaternion)
    assert np.max(np.abs(fd[1:-1] - q_dot[1:-1])) < 2e-3


def test_classical_pose_dmp_runs_the_goal_change_scenario():
    sc = dataclasses.replace(get("pose_box_displaced"), dt=DT)
    assert run_cell(get("pose_packing"), "dmp_pose").status == "not_applicable"  # no via-points
    cell = run_cell(sc, "dmp_pose")
    assert cell.status == "ok", cell.note
    assert metrics.get("orientation_goal_error_deg").fn(cell) < 0.5
    assert metrics.get("angular_velocity_peak").fn(cell) > 0
    assert run_cell(sc, "dmp_pp").status == "not_applicable"  # position variants lack it


def test_pose_inputs_are_validated_and_normalised():
    demo = packing_demo()
    v = variants.create("dmp_pp_pose")
    v.fit(demo)
    y0 = demo.y[0].copy()
    y0[3:] *= -3.0  # same orientation, other sign and scale
    st = v.start(y0, demo.y[-1], 5.0)
    np.testing.assert_allclose(st.y[3:], -demo.y[0, 3:], atol=1e-15)  # normalised, sign kept
    assert v.goal[3:] @ st.y[3:] > 0  # the goal is moved to the start's hemisphere
    with pytest.raises(ValueError, match="7-vectors"):
        v.set_goal([0.0, 0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="zero norm"):
        v.set_goal([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="7-vectors"):
        v.set_via_points("box", np.zeros((2, 3)))
    with pytest.raises(ValueError, match="7"):
        PoseDemo(np.arange(3.0), np.zeros((3, 3)))


def test_orientation_wrapper_on_any_position_variant_reaches_the_goal():
    demo = packing_demo()
    q = demo.quaternion
    ori = OrientationVariant(variants.create("dmp_pp"))
    assert ori.supports("orientation") and ori.supports("via_points")
    ori.fit(variants.Demo(demo.t, q))
    goal = qt.product(qt.exp(np.array([0.0, 0.0, 0.4])), q[-1])
    traj = ori.rollout(q[0], -goal, 3.0, 0.005)  # the goal's sign does not matter
    assert np.rad2deg(qt.angle(traj.y[-1], goal)) < 0.05
    # with unchanged goal the wrapper reproduces the demo's orientation path
    same = ori.rollout(q[0], q[-1], demo.duration, 0.01)
    k = np.searchsorted(same.t, demo.duration / 2)
    mid = q[np.searchsorted(demo.t, same.t[k])]
    assert np.rad2deg(qt.angle(same.y[k], mid)) < 1.0


def test_registry_metrics_of_a_packing_run_separate_metres_and_degrees(packing):
    """Every registered metric on a real pose cell: positions in m, orientations in deg."""
    sc, cell, tr = packing
    rows = _rows(cell)
    values = {k: v for k, (v, _) in rows.items()}
    missing = [(v, note) for v, note in rows.values() if isinstance(v, str) or math.isnan(v)]
    assert all(isinstance(v, str) and note for v, note in missing)  # a state, with a reason
    assert not [k for k in rows if re.search(r"\.q\d$", k)]  # no per-quaternion-component rows
    g = sc.final_goal()
    assert values["goal_error.position"] == pytest.approx(np.linalg.norm(tr.position[-1] - g[:3]))
    assert values["goal_error.position"] < 1e-3 and values["goal_error.reached"] == 1
    assert values["orientation_goal_error_deg"] < 0.05
    # only the final box's two via-points are reached while active (measured: 0.11 mm, 0.026°)
    assert values["via_point_error.n_counted"] == 2
    assert values["via_point_error.passed"] == 1 and values["via_point_error.max"] < 1e-3
    assert values["orientation_via_point_error_deg.n_counted"] == 2
    assert values["orientation_via_point_error_deg.max"] < 0.1
    for metric in ("shape_error", "rmse_demo", "amplitude_ratio"):
        assert all(np.isfinite(values[f"{metric}.{axis}"]) for axis in "xyz"), metric


def test_obstacle_packing_passes_obstacle_and_stacked_via_points_in_pose(packing_obstacle):
    """``pose_packing_obstacle``: tall box (5 stacked via-points), obstacle at 1.5 s (2 more).

    Measured at dt = 4 ms: position errors <= 0.65 mm, orientation errors <= 0.125° (stacked,
    the top one passed right after the last box update) and <= 0.016° (obstacle); without the
    via-point constraints the same run misses them by up to 17 cm and 26°.
    """
    sc, cell, tr = packing_obstacle
    rows = _rows(cell)
    values = {k: v for k, (v, _) in rows.items()}
    points = [f"obstacle_{i}" for i in range(2)] + [f"target_{i}" for i in range(5)]
    assert values["via_point_error.n_counted"] == len(points)
    assert values["orientation_via_point_error_deg.n_counted"] == len(points)
    for key in points:
        assert values[f"via_point_error.{key}"] < 1e-3, key
        bound = 0.05 if key.startswith("obstacle") else 0.25
        assert values[f"orientation_via_point_error_deg.{key}"] < bound, key
    assert values["goal_error.position"] < 1e-4 and values["goal_error.reached"] == 1
    assert values["orientation_goal_error_deg"] < 1e-3
    # the carton (half-height above the gripper point) clears the obstacle's top
    ob = sc.extras["obstacle"]
    half = 0.5 * sc.extras["box"]["carton_height"]
    over = np.all(np.abs(tr.position[:, :2] - ob["center"]) <= 0.5 * np.array(ob["size"][:2]), 1)
    assert over.any()
    assert np.min(tr.position[over, 2] - half) > ob["size"][2] + 0.01


def test_pose_variants_validate_through_the_base_class_hooks() -> None:
    """Inputs are normalised by the hooks; the validated public methods are the base class's."""
    from dmpbench.variants.pose.primitive import PoseVariant

    for cls in (PoseVariant, OrientationVariant):
        for method in ("start", "set_goal", "set_via_points"):
            assert method not in vars(cls), f"{cls.__name__} overrides {method}()"
    v = OrientationVariant(variants.create("dmp_pp")).fit(
        variants.Demo(np.linspace(0, 1, 21), np.tile([1.0, 0.0, 0.0, 0.0], (21, 1)))
    )
    v.start([2.0, 0.0, 0.0, 0.0], [-1.2, 0.0, 0.0, -1.6], 1.0)
    np.testing.assert_allclose(v.goal, [0.6, 0.0, 0.0, 0.8], rtol=1e-15)  # normalised, aligned
    with pytest.raises(ValueError, match="contains NaN"):
        v.set_goal([np.nan, 0.0, 0.0, 1.0])


def test_pose_step_is_the_compiled_decoding_of_the_inner_states_and_never_compiles():
    """The pose state is the quaternion maps of the two inner states; no step compiles them."""
    from dmpbench.variants.compiled.jit import COMPILED

    def signatures() -> dict[str, int]:
        return {f.py_func.__qualname__: len(f.signatures) for f in COMPILED}

    demo = packing_demo()
    goal = demo.goal.copy()
    goal[3:] = qt.product(qt.exp(np.array([0.0, 0.0, 0.3])), goal[3:])
    v = variants.create("dmp_pp_pose").fit(demo)
    v.start(demo.y0, goal, 10.0)
    before = signatures()
    moved = goal.copy()
    moved[:3] += 0.02
    for k in range(40):
        if k == 10:
            v.set_goal(moved)
        if k == 20:
            v.set_via_points("above", np.vstack([moved, moved]) + [0, 0, 0.05, 0, 0, 0, 0])
        st = v.step(0.002)
    assert signatures() == before
    ori = v.orientation_variant
    si = ori.inner.state
    q, w, dw = qt.log_to_quat_state(si.y, si.dy, si.ddy, ori.reference)
    dq, ddq = qt.quat_derivatives(q, w, dw)
    for got, want in ((st.y, q), (st.dy, w), (st.ddy, dw), (st.dq, dq), (st.ddq, ddq)):
        np.testing.assert_array_equal(got[-want.size :], want)
    np.testing.assert_array_equal(st.omega, w)
    np.testing.assert_array_equal(st.domega, dw)
    sp = v.position_variant.state
    for got, want in ((st.y, sp.y), (st.dy, sp.dy), (st.ddy, sp.ddy)):
        np.testing.assert_array_equal(got[:3], want)
    np.testing.assert_array_equal(ori.state.y, q)  # the orientation instance's own state
    np.testing.assert_array_equal(ori.state.dy, w)
    assert ori.state.t == st.t and v.via_point_groups == ("above",)
