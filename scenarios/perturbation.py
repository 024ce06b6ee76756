"""The ``perturbation`` suite: demonstrations executed through a perturbed plant.

Each scenario runs a demo from its start to its goal through a
:class:`~dmpbench.scenarios.plant.Plant` (docs/method-scenarios.md §9):

* ``hold``: the robot is blocked for :data:`HOLD_DURATION` from mid-motion on,
  then released: it rejoins the command with the time constant :data:`RELEASE`;
* ``push``: two pushes of :data:`PUSH_FRACTION` of the amplitude, across the
  motion, at 0.3 and 0.7 of it (perfect tracking: the robot is back on the command
  at the next sample unless the command follows it);
* ``lag``: first-order tracking with time constant :data:`LAG` throughout;
* ``noise``: measurement noise bounded by :data:`NOISE` (seeded).

Each comes with a fixed goal and with the goal moved across the motion at
:data:`GOAL_MOVE_AT` of it, and in two configurations: ``open`` (every variant
with its defaults) and ``closed`` (the closed-loop settings
:data:`CLOSED_LOOP_PARAMS`: the classical DMP with phase stopping, DMP++ with its
current-state constraints, pydmps with its error coupling).  Every execution
lasts the commanded duration plus :data:`TAIL` (the hold included), so that a
recovery is seen to its end.

The demos are the paper's :data:`DEMOS` (registered at import) and the LASA
shapes :data:`LASA_SHAPES` (demonstration 0 each, provided lazily: the LASA data
is an optional dependency, and without it the suite is the paper demos' part).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Final

import numpy as np

from ..variants import StoppingRule
from . import demos
from .paper import SUITE_TAG, tagged
from .plant import Plant
from .scenario import Event, Scenario, register, register_provider, register_suite

#: The suite's name.
PERTURBATION: Final = "perturbation"
#: The paper demos the suite runs.
DEMOS: Final = ("vp", "comp_scalings")
#: The LASA shapes the suite runs (their demonstration 0), of different characters: a
#: nearly straight stroke, one sharp corner, a curve that turns back on itself
#: (docs/method-scenarios.md §9.2; three, so that the suite stays within a minute).
LASA_SHAPES: Final = ("Line", "Angle", "CShape")
#: Control period [s] of the paper demos' scenarios.
DT: Final = 0.004
#: Control period [s] of the LASA scenarios (the LASA sweep's is 0.02 s).
LASA_DT: Final = 0.01
#: The demo sets, as ``extras["demo_set"]``.
PAPER_SET: Final = "paper"
LASA_SET: Final = "lasa"
#: How long the robot is held [s], from :data:`HOLD_AT` of the motion on.
HOLD_DURATION: Final = 0.5
HOLD_AT: Final = 0.5
#: Time constant [s] with which a released robot rejoins the command (critically damped).
RELEASE: Final = 0.05
#: Size of each push, in amplitudes ``||g - y0||``, and when they happen (fractions of T_f).
PUSH_FRACTION: Final = 0.1
PUSH_AT: Final = (0.3, 0.7)
#: Tracking time constant [s] of the ``lag`` plant.
LAG: Final = 0.05
#: Bound of the measurement noise [m].
NOISE: Final = 1e-3
#: The moving goal: moved across the motion by this fraction of the amplitude at this time.
GOAL_MOVE: Final = 0.1
GOAL_MOVE_AT: Final = 0.25
#: Time [s] each execution runs beyond the commanded duration.
TAIL: Final = 2.0
#: Phase-stopping gain a_e [1/m^2] of the closed-loop configuration (docs/method.md §2.1).
PHASE_STOPPING: Final = 1e5
#: Constructor settings of the ``closed`` configuration, by variant.
CLOSED_LOOP_PARAMS: Final[Mapping[str, Mapping[str, Any]]] = {
    "dmp": {"phase_stopping": PHASE_STOPPING},
    "dmp_pp": {"adapt_to_state": True},
    "pydmps_dmp": {"phase_stopping": PHASE_STOPPING},
}


def across(direction: np.ndarray) -> np.ndarray:
    """A unit vector orthogonal to ``direction`` (the axis least along it, made orthogonal)."""
    d = direction / np.linalg.norm(direction)
    axis = np.zeros_like(d)
    axis[int(np.argmin(np.abs(d)))] = 1.0
    v = axis - (axis @ d) * d
    return v / np.linalg.norm(v)


def plants(duration: float, amplitude: float, side: np.ndarray) -> dict[str, Plant]:
    """The family's four plants for a motion of ``duration`` and ``amplitude``."""
    push = tuple(float(v) for v in PUSH_FRACTION * amplitude * side)
    return {
        "hold": Plant(hold_start=HOLD_AT * duration, hold_duration=HOLD_DURATION, release=RELEASE),
        "push": Plant(push_times=tuple(f * duration for f in PUSH_AT), push_offset=push),
        "lag": Plant(lag=LAG),
        "noise": Plant(noise=NOISE, seed=1),
    }


def demo_scenarios(
    demo_name: str, label: str, dt: float, first: int, **extra: Any
) -> list[Scenario]:
    """The family's 16 scenarios on demo ``demo_name``, named ``perturbation_<kind>_<label>...``.

    ``first`` is the suite order of the first one; ``extra`` goes into every
    scenario's extras (with ``demo_set``).
    """
    demo = demos.load(demo_name)
    y0, goal, T = demo.y0, demo.goal, demo.duration
    amplitude = float(np.linalg.norm(goal - y0))
    side = across(goal - y0)
    moved = tuple(float(v) for v in goal - GOAL_MOVE * amplitude * side)
    rule = StoppingRule(position_tol=0.0, max_factor=1.0 + TAIL / T)
    out = []
    order = first
    for kind, plant in plants(T, amplitude, side).items():
        for moving in (False, True):
            for config in ("open", "closed"):
                events = (Event(GOAL_MOVE_AT * T, "goal", goal=moved),) if moving else ()
                goal_text = "goal moved at 0.25 T" if moving else "fixed goal"
                name = f"perturbation_{kind}_{label}{'_moving' if moving else ''}"
                out.append(
                    Scenario(
                        name=f"{name}_{config}",
                        demo=demo_name,
                        goal=tuple(float(v) for v in goal),
                        y0=tuple(float(v) for v in y0),
                        dt=dt,
                        events=events,
                        stopping=rule,
                        plant=plant,
                        variant_params=CLOSED_LOOP_PARAMS if config == "closed" else {},
                        description=f"{demo_name}: {kind}, {goal_text}, {config} loop",
                        extras={
                            SUITE_TAG: (PERTURBATION,),
                            "order": order,
                            "perturbation": kind,
                            "configuration": config,
                            "moving_goal": moving,
                            "amplitude": amplitude,
                            **extra,
                        },
                    )
                )
                order += 1
    return out


def paper_scenarios() -> list[Scenario]:
    """The family on the paper demos :data:`DEMOS`."""
    out: list[Scenario] = []
    for demo_name in DEMOS:
        out += demo_scenarios(demo_name, demo_name, DT, len(out) + 1, demo_set=PAPER_SET)
    return out


def lasa_scenarios() -> list[Scenario]:
    """The family on the LASA shapes :data:`LASA_SHAPES` (demonstration 0 of each).

    Raises
    ------
    ImportError
        Naming the optional dependency, when the LASA data package is missing.
    """
    out: list[Scenario] = []
    first = 16 * len(DEMOS) + 1
    for shape in LASA_SHAPES:
        out += demo_scenarios(
            f"lasa:{shape}/0",
            f"lasa_{shape}",
            LASA_DT,
            first + len(out),
            demo_set=LASA_SET,
            shape=shape,
        )
    return out


def _provide_lasa() -> list[Scenario]:
    try:
        return lasa_scenarios()
    except ImportError:  # the optional LASA data is missing: the suite is the paper part
        return []


for _scenario in paper_scenarios():
    register(_scenario)
#: The LASA part's names start with ``perturbation_<kind>_lasa_``; one provider covers them.
register_provider(f"{PERTURBATION}_", _provide_lasa)
register_suite(PERTURBATION, lambda: tagged(PERTURBATION))
