"""The registered reaching (M10) and via-point (M9) metrics of a cell.

Position part in pose cells; see the conventions of :mod:`dmpbench.metrics.builtin`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...scenarios.scenario import CellResult
from .. import reaching, viapoints
from ..registry import NotApplicable, NotReached, metric
from .cell_view import cell_run


@metric(
    "goal_error",
    "M10: final ||y-g||, ||v||, ||a|| (executed positions) and reaching-time overrun t_reach - T_f",
    "m, m/s, m/s^2, s",
    sub_better={"reached": "higher"},
    sub_units={
        "position": "m",
        "velocity": "m/s",
        "acceleration": "m/s²",
        "overrun": "s",
        "reached": "1",
    },
)
def goal_error(cell: CellResult) -> dict[str, float | NotReached]:
    """Final errors and the overrun ``t_reach − T_f`` (``reached = 0`` if never reached).

    A motion that never settles at the goal (within
    :data:`~dmpbench.metrics.reaching.POSITION_TOL` and
    :data:`~dmpbench.metrics.reaching.VELOCITY_TOL` until its end) has no
    reaching time: its overrun is :class:`~dmpbench.metrics.registry.NotReached`
    (stored ``not reached``), saying how far from the goal and how fast it ended.

    Velocities and accelerations are the executed positions' (docs/method-metrics.md §1.8).

    Pose cells: position part only (``||p(t_end) − p_g||`` [m], ``||ṗ||``,
    ``||p̈||``; reaching by position); the orientation error is
    ``orientation_goal_error_deg`` (:mod:`dmpbench.metrics.pose`).
    """
    run = cell_run(cell)
    pos, vel, acc = reaching.final_errors(run.y, run.v, run.a, run.goal)
    t_reach = reaching.reaching_time(run.t, run.y, run.v, run.goal)
    reached = bool(np.isfinite(t_reach))
    overrun: float | NotReached = t_reach - run.T_f
    if not reached:
        overrun = NotReached(
            f"never settles at the goal (within {reaching.POSITION_TOL:g} m and "
            f"{reaching.VELOCITY_TOL:g} m/s until the end): it ends {pos:.3g} m from it "
            f"at {vel:.3g} m/s"
        )
    return {
        "position": pos,
        "velocity": vel,
        "acceleration": acc,
        "overrun": overrun,
        "reached": float(reached),
    }


def _with_assigned_phases(
    cell: CellResult, vias: list[viapoints.ViaPoint]
) -> list[viapoints.ViaPoint]:
    """Fill in the phases the variant assigned to via-points given without one.

    Read from ``cell.info["via_point_phases"]``, the runner's records
    ``{"t": t, "phases": {group: [s_1, ...]}}`` after each event step: a point
    takes its group's phase from the first record at or after its activation
    and before its deactivation.
    """
    records = cell.info.get("via_point_phases")
    if not isinstance(records, list):
        return vias
    out = []
    for via in vias:
        tol = 1e-9 * max(1.0, abs(via.t_on))
        phase = via.phase
        for rec in records if phase is None else ():
            try:
                t_rec = float(rec["t"])
                value = float(rec["phases"][via.group][via.index])
            except (KeyError, IndexError, TypeError, ValueError):
                continue
            if via.t_on - tol <= t_rec < via.t_off - tol:
                phase = value
                break
        out.append(via if phase == via.phase else replace(via, phase=phase))
    return out


def cell_via_point_errors(cell: CellResult) -> list[viapoints.ViaPointError]:
    """Errors of every scheduled via-point of ``cell`` (M9, :mod:`dmpbench.metrics.viapoints`).

    Distances are measured on the compared columns (:func:`compared_columns`:
    the position part in pose cells, in metres); the returned errors keep the
    whole via-point (``err.via.point`` is the full pose in pose cells), so
    orientation metrics can be evaluated at ``err.t_closest``.  Phases the
    variant assigned are filled in (:func:`_with_assigned_phases`).

    Raises
    ------
    NotApplicable
        When the scenario has no via-point events.
    """
    vias = viapoints.schedule(cell.scenario.events)
    if not vias:
        raise NotApplicable("scenario has no via-point events")
    vias = _with_assigned_phases(cell, vias)
    run = cell_run(cell)
    full = {(v.group, v.index, v.t_on): v for v in vias}
    parts = [replace(v, point=v.point[run.cols]) for v in vias]
    errs = viapoints.via_point_errors(run.t, run.y, parts, run.s)
    return [replace(e, via=full[e.via.group, e.via.index, e.via.t_on]) for e in errs]


@metric(
    "via_point_error",
    "M9: distance of each via-point active when reached to the executed path; "
    "max over them, count, pass (<= 1e-3 m), phase error when phases are explicit",
    "m",
    sub_better={"passed": "higher", "n_counted": "neutral", "n_skipped": "neutral"},
    sub_units={"passed": "1", "n_counted": "1", "n_skipped": "1", "phase_max": "1"},
)
def via_point_error(cell: CellResult) -> dict[str, float]:
    """Path (and phase) errors of via-points reached while active (:mod:`.viapoints`).

    Pose cells: distances of the position part [m]; the orientation error at
    the closest approach is ``orientation_via_point_error_deg``
    (:mod:`dmpbench.metrics.pose`).
    """
    errs = cell_via_point_errors(cell)
    counted = [e for e in errs if e.counted]
    if not counted:
        raise NotApplicable("no via-point was reached while active")
    worst = max(e.distance for e in counted)
    out: dict[str, float] = {
        "max": worst,
        "n_counted": float(len(counted)),
        "n_skipped": float(len(errs) - len(counted)),
        "passed": float(worst <= viapoints.PASS_TOL),
    }
    phase = [e.phase_error for e in counted if e.phase_error is not None]
    if phase:
        out["phase_max"] = max(phase)
    for e in counted:
        key = f"{e.via.group}_{e.via.index}"
        if key in out:
            key = f"{key}@{e.via.t_on:g}s"
        out[key] = e.distance
    return out
