"""Cartesian pose packing, modelled on the paper's experiments (Sec. 5, Figs. 7-11).

The demonstration is **synthetic and generated deterministically in code**
(:func:`packing_demo`; nothing is shipped or downloaded): a place-in-box
motion of ``T_d = 13.5 s`` sampled every 10 ms, with

* position: ``x, y`` follow a minimum-jerk profile that completes at 70 % of
  the motion (so the last part is a vertical descent into the box), ``z``
  follows a minimum-jerk profile from the start height to the target plus a
  lift ``A·64 u³(1-u)³`` (peak 15 cm at mid-motion);
* orientation: gripper pointing down, rotating by 48° (the paper's demo
  value) about a mostly vertical axis with a minimum-jerk profile that settles
  at 70 % of the motion (the paper notes the orientation settles before the
  position);
* ``||p_g,d - p_0,d|| = 0.39 m`` (the paper's value).

The execution (``T_f = 10 s``, ``dt = 2 ms`` as in Sec. 5.2) places the carton
in a box whose pose (position and yaw) is displaced online from 3.0 s to 4.2 s
at the camera's 30 Hz: each update is a goal event plus a replaced ``target``
via-point group.  Via-points are stacked above the target with its
orientation: 2 every 5 cm (short box, 10 cm) or 5 every 6 cm (tall box,
28 cm).  In ``pose_packing_obstacle`` an obstacle is introduced at 1.5 s with
two via-points above it (its centre ± 4 cm along the motion, at its top plus
the carton half-height plus 2 cm; orientation interpolated along the motion).

Poses are 7-vectors ``[x, y, z, qw, qx, qy, qz]`` (see :mod:`dmpbench.variants.pose.data`).
Only variants declaring ``"orientation"`` run these scenarios.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from ..variants.core import quaternion as qt
from ..variants.pose.data import PoseDemo
from . import demos
from .paper import SUITE_TAG, tagged
from .scenario import Event, Scenario, register, register_suite

DEMO_NAME = "pose:packing"
DEMO_DURATION = 13.5
DEMO_DT = 0.01
DURATION = 10.0
DT = 0.002
#: Camera rate of the box pose updates (30 Hz).
CAMERA_PERIOD = 1.0 / 30.0
SUITE = "pose"

P0_DEMO = np.array([0.45, -0.17, 0.25])
PG_DEMO = np.array([0.48, 0.15, 0.03])
LIFT = 0.15
#: Gripper pointing down: rotation by π about x.
Q_DOWN = np.array([0.0, 1.0, 0.0, 0.0])
_AXIS = np.array([0.15, -0.1, 1.0]) / np.linalg.norm([0.15, -0.1, 1.0])
ROTATION_DEMO = np.deg2rad(48.0) * _AXIS
EZ = np.array([0.0, 0.0, 1.0])

#: (box height, carton height, via-point spacing, via-point count) per box.
BOXES = {"short": (0.10, 0.05, 0.05, 2), "tall": (0.28, 0.20, 0.06, 5)}


def _min_jerk(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x * x)


@cache
def packing_demo() -> PoseDemo:
    """The synthetic place-in-box pose demonstration (see the module docstring)."""
    t = np.linspace(0.0, DEMO_DURATION, round(DEMO_DURATION / DEMO_DT) + 1)
    u = t / DEMO_DURATION
    sxy = _min_jerk(u / 0.7)[:, None]
    p = P0_DEMO + sxy * (PG_DEMO - P0_DEMO)
    p[:, 2] = (
        P0_DEMO[2] + _min_jerk(u) * (PG_DEMO[2] - P0_DEMO[2]) + LIFT * 64 * u**3 * (1 - u) ** 3
    )
    q = qt.product(qt.exp(_min_jerk(u / 0.7)[:, None] * ROTATION_DEMO), Q_DOWN)
    return PoseDemo.from_arrays(t, p, q, derivative="central")


_DEMOS = {"packing": packing_demo}
demos.register_source("pose", lambda name: _DEMOS[name]())


def target_pose(box_xy: np.ndarray, yaw: float, box: str) -> np.ndarray:
    """Target pose in a box at ``box_xy`` (floor at z = 0) rotated by ``yaw`` about z.

    The carton's centre is half its height above the floor; the orientation is
    the demo's final orientation turned by ``yaw`` about the world z axis.
    """
    carton = BOXES[box][1]
    q_goal_demo = packing_demo().quaternion[-1]
    q = qt.product(qt.exp(yaw * EZ), q_goal_demo)
    return np.concatenate([[box_xy[0], box_xy[1], 0.5 * carton], q])


def box_via_points(target: np.ndarray, box: str) -> np.ndarray:
    """Via-points stacked above the target with its orientation (Sec. 5.2)."""
    _, _, spacing, count = BOXES[box]
    vps = np.tile(target, (count, 1))
    vps[:, 2] += spacing * np.arange(count, 0, -1)  # traversal order: top first
    return vps


def obstacle_via_points(
    center_xy: np.ndarray, top: float, start: np.ndarray, target: np.ndarray, box: str
) -> np.ndarray:
    """Two via-points over the obstacle, ± 4 cm along the motion, orientation interpolated."""
    d = target[:2] - start[:2]
    d = d / np.linalg.norm(d)
    z = top + 0.5 * BOXES[box][1] + 0.02
    rot = qt.logdiff(target[3:], start[3:])
    out = []
    for off in (-0.04, 0.04):
        xy = center_xy + off * d
        frac = float(np.clip((xy - start[:2]) @ d / np.linalg.norm(target[:2] - start[:2]), 0, 1))
        q = qt.product(qt.exp(frac * rot), start[3:])
        out.append(np.concatenate([xy, [z], q]))
    return np.array(out)


def _tup(x: np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(x).ravel())


def _tups(x: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(_tup(r) for r in np.atleast_2d(x))


def make_packing(
    name: str, box: str = "short", via_points: bool = True, obstacle: bool = False
) -> Scenario:
    """Build a packing scenario (see the module docstring).

    Parameters
    ----------
    name : str
        Scenario name.
    box : {"short", "tall"}
        Box and carton size (Sec. 5.1).
    via_points : bool
        Stack via-points above the target.
    obstacle : bool
        Introduce an obstacle with two via-points at 1.5 s.
    """
    demo = packing_demo()
    y0 = demo.y[0].copy()
    y0[:3] += np.array([0.0, -0.04, 0.0])
    box_start, yaw_start = np.array([0.55, 0.20]), np.deg2rad(20.0)
    box_shift, yaw_shift = np.array([0.06, 0.08]), np.deg2rad(25.0)
    t_move, t_stop = 3.0, 4.2
    goal0 = target_pose(box_start, yaw_start, box)
    events: list[Event] = []
    boxes: list[tuple[float, tuple[float, ...], float]] = [(0.0, _tup(box_start), yaw_start)]
    if via_points:
        events.append(
            Event(0.0, "via_points", group="target", points=_tups(box_via_points(goal0, box)))
        )
    n_updates = round((t_stop - t_move) / CAMERA_PERIOD)
    for i in range(1, n_updates + 1):
        f = i / n_updates
        t = t_move + (i - 1) * CAMERA_PERIOD
        xy, yaw = box_start + f * box_shift, yaw_start + f * yaw_shift
        g = target_pose(xy, yaw, box)
        events.append(Event(t, "goal", goal=_tup(g), strict=True))
        if via_points:
            events.append(
                Event(
                    t,
                    "via_points",
                    group="target",
                    points=_tups(box_via_points(g, box)),
                    strict=True,
                )
            )
        boxes.append((t, _tup(xy), yaw))
    extras: dict[str, object] = {
        SUITE_TAG: (SUITE,),
        "box": {
            "kind": box,
            "height": BOXES[box][0],
            "carton_height": BOXES[box][1],
            "poses": tuple(boxes),
        },
        "initial_goal": _tup(goal0),
        "initial_displacement": {
            "position_m": float(np.linalg.norm(goal0[:3] - y0[:3])),
            "orientation_deg": float(np.rad2deg(qt.angle(goal0[3:], y0[3:]))),
        },
    }
    if obstacle:
        center, top, size = np.array([0.50, 0.02]), 0.25, (0.08, 0.08, 0.25)
        ovp = obstacle_via_points(center, top, y0, goal0, box)
        events.append(Event(1.5, "via_points", group="obstacle", points=_tups(ovp)))
        extras["obstacle"] = {
            "center": _tup(center),
            "size": size,
            "t": 1.5,
            "via_points": _tups(ovp),
        }
    return Scenario(
        name=name,
        demo=DEMO_NAME,
        goal=_tup(goal0),
        dt=DT,
        y0=_tup(y0),
        duration=DURATION,
        events=tuple(events),
        requires=frozenset({"orientation"}),
        description=(
            f"pose place-in-box ({box} box{', via-points' if via_points else ''}"
            f"{', obstacle at 1.5 s' if obstacle else ''}), box pose moves 3.0-4.2 s"
        ),
        figure="Sec. 5 (Figs. 9-11)",
        extras=extras,
        demo_derivative="central",
    )


register(make_packing("pose_packing", "short"))
register(make_packing("pose_packing_obstacle", "tall", obstacle=True))
register(make_packing("pose_box_displaced", "short", via_points=False))
register_suite(SUITE, lambda: tagged(SUITE))
