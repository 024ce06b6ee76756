"""Verdicts on a cell: reported state vs positions, jumps in position, named failures.

docs/method-metrics.md §1.8.  A physically impossible execution is a failure of its
cell, not a bad value to average: ``failure.any`` is 1 when any of the named
reasons holds (``failure.<reason>`` is 1 for each that does):

* ``position_jump`` -- at an event the position jumps (:func:`position_jump`);
* ``goal_not_reached`` -- the run never settles at the final goal
  (``goal_error.reached = 0``: within 1 mm at under 5 mm/s, executed velocity);
* ``inconsistent_state`` -- the reported ``dy``/``ddy`` are not the derivatives of
  the positions (:func:`state_consistency` flags the cell).

Position part in pose cells; see the conventions of :mod:`dmpbench.metrics.builtin`.
"""

from __future__ import annotations

import math

import numpy as np

from ...scenarios.scenario import CellResult
from .. import kinematics, reaching
from ..memo import memoized
from ..registry import NotApplicable, metric
from .cell_view import CellRun, cell_run

#: The named reasons of the ``failure`` metric, in row order.
FAILURE_REASONS: tuple[str, ...] = ("position_jump", "goal_not_reached", "inconsistent_state")


@memoized
def _consistency(cell: CellResult) -> dict[str, float]:
    run = cell_run(cell)
    if run.t.size < 2 * kinematics.EDGE + 3:
        raise NotApplicable("too few samples to compare reported and executed derivatives")
    try:
        cv, ca = kinematics.state_consistency(
            run.t, run.y, run.dy, run.ddy, event_times=_event_times(cell, run)
        )
    except ValueError as exc:
        raise NotApplicable(str(exc)) from exc
    flagged = (
        cv > kinematics.VELOCITY_CONSISTENCY_TOL or ca > kinematics.ACCELERATION_CONSISTENCY_TOL
    )
    return {"velocity": cv, "acceleration": ca, "flagged": float(flagged)}


@metric(
    "state_consistency",
    "relative RMS distance of the reported dy, ddy from the executed positions' derivatives; "
    "flagged (1) above 5 % (velocity) or 25 % (acceleration)",
    "1",
)
def state_consistency(cell: CellResult) -> dict[str, float]:
    """``velocity = RMS||ẏ_rep − D y|| / RMS||D y||``, ``acceleration`` alike, ``flagged``.

    A variant whose reported state does not integrate to its positions is flagged
    (:data:`dmpbench.metrics.kinematics.VELOCITY_CONSISTENCY_TOL`, ``..._ACCELERATION_...``).
    """
    return dict(_consistency(cell))


def _event_times(cell: CellResult, run: CellRun) -> list[float]:
    dt = cell.scenario.dt
    times = sorted({float(e.t) for e in cell.scenario.events if e.t > 0.5 * dt})
    return [te for te in times if te <= run.t[-1]]


@memoized
def _position_jump(cell: CellResult) -> dict[str, float] | None:
    run = cell_run(cell)
    times = _event_times(cell, run)
    if not times or run.t.size < 4:
        return None
    per, ref = kinematics.position_jumps(run.t, run.y, times, cell.scenario.dt)
    worst = float(np.nanmax(per)) if np.any(np.isfinite(per)) else math.nan
    if not math.isfinite(worst):
        return None
    if ref > 0:
        ratio = worst / ref
    else:
        ratio = math.inf if worst > 0 else 0.0
    return {
        "max": worst,
        "reference_step": ref,
        "ratio": ratio,
        "jumped": float(ratio > kinematics.POSITION_JUMP_TOL),
    }


@metric(
    "position_jump",
    "largest step at an event not explained by the steps around it, relative to the run's "
    "largest step elsewhere; jumped (1) when larger",
    "m (ratio 1)",
    sub_better={"reference_step": "neutral"},
    sub_units={"max": "m", "reference_step": "m", "ratio": "1", "jumped": "1"},
)
def position_jump(cell: CellResult) -> dict[str, float]:
    """``max`` = max over events of ``J_e`` [m], ``reference_step`` ``s_ref`` [m], ``ratio``.

    ``jumped = 1`` when ``ratio > 1`` (:func:`dmpbench.metrics.kinematics.position_jumps`).
    """
    out = _position_jump(cell)
    if out is None:
        raise NotApplicable("no event after the start of the run")
    return dict(out)


@metric(
    "failure",
    "1 when the execution is physically impossible or fails its task: position_jump, "
    "goal_not_reached, inconsistent_state (one row each, any = their union)",
    "1",
)
def failure(cell: CellResult) -> dict[str, float]:
    """``any`` and one 0/1 row per reason of :data:`FAILURE_REASONS`."""
    run = cell_run(cell)
    jump = _position_jump(cell)
    t_reach = reaching.reaching_time(run.t, run.y, run.v, run.goal)
    try:
        flagged = _consistency(cell)["flagged"]
    except NotApplicable:
        flagged = 0.0
    rows = {
        "position_jump": 0.0 if jump is None else jump["jumped"],
        "goal_not_reached": float(not math.isfinite(t_reach)),
        "inconsistent_state": flagged,
    }
    return {"any": float(any(v > 0 for v in rows.values())), **rows}


def failure_reasons(values: dict[str, float]) -> list[str]:
    """The names of the reasons set in a ``failure`` result (``{"any": 1, ...}``)."""
    return [r for r in FAILURE_REASONS if values.get(r, 0.0) > 0]
