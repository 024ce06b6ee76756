"""The paper's simulation grid (Figs. 1, 2, 3-4) as declarative scenarios.

Every scenario here is data: demo, start, goal, timing, timed events, the
per-variant settings the paper used, and the scene geometry that figures and
metrics read from ``extras``.  Numbers follow docs/method-scenarios.md §1-§3 and §5
(timing rules: docs/method.md §2, §5.11).  Goals defined relative to the demo
(``g_d - 0.1``, ``-g_d``, ``g_d + Δ``) are computed from the shipped demo so
they are exact.

Suites
------
A scenario joins a suite by listing it in ``extras["suites"]``; ``extras["order"]``
(a number) sorts the members (then the name).  The ``paper`` suite is registered
as a callable (:func:`tagged`), so other modules add scenarios to it (e.g. Fig. 6's
``kinematic_limits``) without touching this file::

    register(Scenario(..., extras={"suites": ("paper",), "order": 60, ...}))

Extras schema (used by :mod:`dmpbench.reports.figures` and the metrics)
-------------------------------------------------------------
``suites`` (tuple of str), ``order`` (float), ``figure_panel`` (str, e.g. ``"1a"``),
``display_scale`` (variant -> factor the paper's plot multiplies positions by),
``target_id`` and ``delta`` (Fig. 2), and for moving scene objects (Figs. 3-4)
``box`` / ``obstacle``: ``{"width", "height", "positions": ((t, (x, y)), ...)}`` with
the bottom-centre position in force from time ``t`` on (event semantics as
:class:`~scenarios.scenario.Event`: the first step with ``t_k > t`` for ``t > 0``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..variants.interface import FIXED_DURATION
from . import demos
from .scenario import Event, Scenario, available, get, register, register_suite

#: Key of ``Scenario.extras`` listing the suites a scenario belongs to.
SUITE_TAG = "suites"
PAPER = "paper"


def tagged(suite_name: str) -> list[str]:
    """Names of the registered scenarios tagged with ``suite_name``, in suite order.

    Parameters
    ----------
    suite_name : str
        A value of ``extras["suites"]``.

    Returns
    -------
    list of str
        Sorted by ``(extras["order"], name)``.
    """
    members = [get(n) for n in available() if suite_name in get(n).extras.get(SUITE_TAG, ())]
    members.sort(key=lambda sc: (float(sc.extras.get("order", math.inf)), sc.name))
    return [sc.name for sc in members]


def _vec(x: Sequence[float] | np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(x, dtype=float).ravel())


def _paper_extras(order: float, panel: str, **more: object) -> dict[str, object]:
    return {SUITE_TAG: (PAPER,), "order": order, "figure_panel": panel, **more}


# --------------------------------------------------------------------------- #
# Fig. 1: 1-DoF, DMP++ versus the classical DMP (docs/method-scenarios.md §1)
# --------------------------------------------------------------------------- #
#: dt of Fig. 1 (T_f = demo duration 3.005 s, y0 = the demo's first sample).
FIG1_DT = 0.005
#: The paper plots the classical DMP of Fig. 1a divided by 400 ("DMP/400").
FIG1A_DISPLAY_SCALE = 1.0 / 400.0


def _fig1(name: str, demo: str, goal: np.ndarray, panel: str, description: str, **extras):
    return Scenario(
        name=name,
        demo=demo,
        goal=_vec(goal),
        dt=FIG1_DT,
        description=description,
        figure=f"Fig. 1{panel[-1]}",
        extras=_paper_extras(10 + "abc".index(panel[-1]), panel, **extras),
    )


_same = demos.load("same_start_goal")
_data1 = demos.load("demo_data1")

CLOSE_ENDPOINTS = register(
    _fig1(
        "close_endpoints",
        "same_start_goal",
        _same.goal - 0.1,
        "1a",
        "1-DoF, demo start and goal nearly coincide; new goal g_d - 0.1 (classical K_s ~ 1080)",
        display_scale={"dmp": FIG1A_DISPLAY_SCALE},
    )
)
GOAL_AT_START = register(
    _fig1(
        "goal_at_start",
        "demo_data1",
        _data1.y0,
        "1b",
        "1-DoF, new goal equal to the start (classical K_s = 0: no motion)",
    )
)
MIRRORING = register(
    _fig1(
        "mirroring",
        "demo_data1",
        -_data1.goal,
        "1c",
        "1-DoF, new goal -g_d on the other side of the start (classical K_s ~ -1: mirrored)",
    )
)

# --------------------------------------------------------------------------- #
# Fig. 2: 3-D, four displaced targets (docs/method-scenarios.md §2)
# --------------------------------------------------------------------------- #
FIG2_DT = 0.005
#: Target displacements g - g_d of Fig. 2 (a)-(d).
FIG2_DELTAS: dict[str, tuple[float, float, float]] = {
    "a": (-0.5, 0.6, 0.0),
    "b": (-0.4, -0.2, 0.0),
    "c": (-1.2, 0.6, -0.3),
    "d": (0.1, -0.3, 0.3),
}
_comp = demos.load("comp_scalings")

DISPLACED_TARGETS: dict[str, Scenario] = {}
for _k, _delta in FIG2_DELTAS.items():
    DISPLACED_TARGETS[_k] = register(
        Scenario(
            name=f"displaced_target_{_k}",
            demo="comp_scalings",
            goal=_vec(_comp.goal + np.asarray(_delta)),
            dt=FIG2_DT,
            # gmp_lib rollouts stop at T; DMP++ outputs its reference on [0, T_f].
            stopping=FIXED_DURATION,
            # One init batch and the reference at s = t/T_f (Remark 2, docs/method.md §5.8).
            variant_params={"dmp_pp": {"execution": "reference"}},
            description=f"3-D packing-like demo, target g_d + {_delta}",
            figure=f"Fig. 2{_k}",
            extras=_paper_extras(20 + "abcd".index(_k), f"2{_k}", target_id=_k, delta=_delta),
        )
    )

# --------------------------------------------------------------------------- #
# Figs. 3-4: 2-D dynamic via-points, box and obstacle (docs/method-scenarios.md §3)
# --------------------------------------------------------------------------- #
VP_DURATION = 6.0
VP_DT = 0.004
BOX_SIZE = (0.10, 0.25)  # width, height
BOX_START = (0.90, 0.00)  # bottom centre = the target
BOX_SHIFT = (0.25, 0.10)
BOX_EVENT_T = 3.0  # 0.5 T_f
OBSTACLE_SIZE = (0.20, 0.35)
OBSTACLE_START = (0.50, 0.00)
OBSTACLE_SHIFT = (0.15, 0.20)
OBSTACLE_EVENT_T = 1.8  # 0.3 T_f


def box_via_points(goal: Sequence[float]) -> tuple[tuple[float, ...], ...]:
    """The target group: ``g + (0, 0.24)`` then ``g + (0, 0.12)`` (enter the box vertically)."""
    g = np.asarray(goal, dtype=float)
    return (_vec(g + (0.0, 0.24)), _vec(g + (0.0, 0.12)))


def obstacle_via_points(
    bottom_centre: Sequence[float], size: Sequence[float] = OBSTACLE_SIZE
) -> tuple[tuple[float, ...], ...]:
    """The obstacle group: 5 cm above its two top corners, left then right."""
    c = np.asarray(bottom_centre, dtype=float)
    w, h = size
    return (_vec(c + (-w / 2, h + 0.05)), _vec(c + (w / 2, h + 0.05)))


_box_moved = _vec(np.add(BOX_START, BOX_SHIFT))
_obstacle_moved = _vec(np.add(OBSTACLE_START, OBSTACLE_SHIFT))

DYNAMIC_VIA_POINTS = register(
    Scenario(
        name="dynamic_via_points",
        demo="vp",
        y0=(0.0, 0.0),
        goal=BOX_START,
        duration=VP_DURATION,
        dt=VP_DT,
        events=(
            Event(0.0, "via_points", group="obstacle", points=obstacle_via_points(OBSTACLE_START)),
            Event(0.0, "via_points", group="target", points=box_via_points(BOX_START)),
            Event(
                OBSTACLE_EVENT_T,
                "via_points",
                group="obstacle",
                points=obstacle_via_points(_obstacle_moved),
                strict=True,
            ),
            Event(BOX_EVENT_T, "goal", goal=_box_moved, strict=True),
            Event(
                BOX_EVENT_T,
                "via_points",
                group="target",
                points=box_via_points(_box_moved),
                strict=True,
            ),
        ),
        description="2-D place-in-box: obstacle moves at t > 1.8 s, box (goal) at t > 3 s",
        figure="Figs. 3-4",
        extras=_paper_extras(
            30,
            "3-4",
            box={
                "width": BOX_SIZE[0],
                "height": BOX_SIZE[1],
                "positions": ((0.0, BOX_START), (BOX_EVENT_T, _box_moved)),
            },
            obstacle={
                "width": OBSTACLE_SIZE[0],
                "height": OBSTACLE_SIZE[1],
                "positions": ((0.0, OBSTACLE_START), (OBSTACLE_EVENT_T, _obstacle_moved)),
            },
        ),
    )
)

# --------------------------------------------------------------------------- #
# Beyond the figures: new start points on Fig. 2's demo (docs/method-scenarios.md §8)
# --------------------------------------------------------------------------- #
#: Displacement of the start (and, for the translation, of the goal) from the demo's.
NEW_START_DELTA = (0.3, -0.2, 0.15)
_new_start = _vec(_comp.y0 + np.asarray(NEW_START_DELTA))

NEW_START = register(
    Scenario(
        name="new_start",
        demo="comp_scalings",
        y0=_new_start,
        goal=_vec(_comp.goal),
        dt=FIG2_DT,
        description=f"3-D, start y_d0 + {NEW_START_DELTA}, the demo's goal (no figure)",
        extras={SUITE_TAG: (PAPER,), "order": 70, "start_offset": NEW_START_DELTA},
    )
)
TRANSLATED = register(
    Scenario(
        name="translated_start_goal",
        demo="comp_scalings",
        y0=_new_start,
        goal=_vec(_comp.goal + np.asarray(NEW_START_DELTA)),
        dt=FIG2_DT,
        description=(
            f"3-D, start and goal both moved by {NEW_START_DELTA}: a pure translation, "
            "reproduced exactly up to it (no figure)"
        ),
        extras={
            SUITE_TAG: (PAPER,),
            "order": 71,
            "start_offset": NEW_START_DELTA,
            "goal_offset": NEW_START_DELTA,
        },
    )
)

register_suite(PAPER, lambda: tagged(PAPER))

del _k, _delta
