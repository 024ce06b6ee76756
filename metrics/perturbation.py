"""Recovery metrics of cells executed through a perturbed plant (docs/method-metrics.md §7).

Each compares the executed (plant) trajectory with the *unperturbed run*: the
same scenario and variant settings executed without the plant (perfect
tracking, open loop), computed here once per cell and cached.  They apply only
to scenarios that declare a plant (:class:`~dmpbench.scenarios.plant.Plant`);
elsewhere they raise :class:`~dmpbench.metrics.registry.NotApplicable`.  Their
names start with :data:`PREFIX`, and suites built before plants existed leave
them out.
"""

from __future__ import annotations

import dataclasses
import json
from collections import OrderedDict
from typing import Any, Final

import numpy as np
from scipy.spatial import cKDTree

from ..engine.cell import run_cell
from ..engine.serial import jsonable, scenario_to_dict
from ..scenarios.plant import Plant
from ..scenarios.scenario import CellResult, Scenario
from ..variants import Trajectory
from .kinematics import executed_derivatives
from .registry import NotApplicable, NotReached, metric

#: The prefix of every metric of this module.
PREFIX: Final = "perturbation_"
#: Band around the unperturbed run that counts as settled, in amplitudes ``||g - y0||``.
SETTLE_BAND: Final = 0.01
#: How many unperturbed runs the cache keeps (a worker meets about 22 per demo).
_CACHE_SIZE: Final = 64
#: Scenario fields that do not change an execution (left out of the cache key).
_LABELS: Final = ("name", "description", "figure", "extras", "variant_params")
_REFERENCE: OrderedDict[str, Trajectory] = OrderedDict()


def _plant(cell: CellResult) -> Plant:
    plant = cell.scenario.plant
    if plant is None:
        raise NotApplicable("the scenario declares no plant")
    return plant


def _reference_key(scenario: Scenario, variant: str, params: dict[str, Any]) -> str:
    """What the unperturbed run depends on: the execution, not the scenario's labels.

    Name, description, figure and extras label a scenario for reports; the other
    variants' settings do not reach this one (``params`` are the cell's own).  So the
    plants of one demo, goal and variant setting share their unperturbed run.
    """
    data = scenario_to_dict(scenario)
    for label in _LABELS:
        data.pop(label, None)
    return json.dumps([data, variant, jsonable(params)], sort_keys=True)


def unperturbed(cell: CellResult) -> Trajectory:
    """The cell's scenario and variant settings executed without the plant (cached)."""
    _plant(cell)
    scenario = dataclasses.replace(cell.scenario, plant=None)
    key = _reference_key(scenario, cell.variant, cell.params)
    if key in _REFERENCE:
        _REFERENCE.move_to_end(key)
        return _REFERENCE[key]
    ref = run_cell(scenario, cell.variant, cell.params)
    if ref.status != "ok" or ref.trajectory is None:
        raise NotApplicable(f"the unperturbed run did not complete: {ref.note}")
    _REFERENCE[key] = ref.trajectory
    while len(_REFERENCE) > _CACHE_SIZE:
        _REFERENCE.popitem(last=False)
    return ref.trajectory


def _run(cell: CellResult) -> Trajectory:
    if cell.trajectory is None:  # pragma: no cover - evaluate() skips cells that did not run
        raise NotApplicable("the cell has no trajectory")
    return cell.trajectory


def _amplitude(cell: CellResult, run: Trajectory) -> float:
    return float(np.linalg.norm(cell.scenario.final_goal() - run.y[0]))


def _recovery_start(cell: CellResult, plant: Plant) -> float:
    """When the recovery begins: the end of the perturbation, past a push's own impulse.

    A push moves the robot by its offset within one control period, which the executed
    acceleration shows as about offset/dt² over the two samples of its stencil: that is the
    plant's doing, not the variant's, so the window starts two periods later.  A hold ends
    with the release, whose acceleration is the variant's (how far its command ran away).
    """
    end = plant.perturbation_end
    hold_end = plant.hold_start + plant.hold_duration if plant.hold_start is not None else -1.0
    if plant.push_times and max(plant.push_times) >= hold_end:
        return end + 2.0 * cell.scenario.dt
    return end


def _after(run: Trajectory, t: float) -> np.ndarray:
    """Samples at or after ``t`` (a small tolerance for the step grid)."""
    return run.t >= t - 1e-9 * max(1.0, abs(t))


@metric(
    "perturbation_goal_error",
    "final ||y - g|| of the executed (plant) trajectory, perturbed run",
    "m",
)
def goal_error(cell: CellResult) -> float:
    """``||y(t_end) - g||`` with ``g`` the scenario's final goal."""
    _plant(cell)
    run = _run(cell)
    return float(np.linalg.norm(run.y[-1] - cell.scenario.final_goal()))


@metric(
    "perturbation_settling_time",
    "time from the end of the perturbation until the run stays within 1 % of the amplitude "
    "of the unperturbed run",
    "s",
)
def settling_time(cell: CellResult) -> float:
    """First ``t`` from which ``||y - y_ref|| <= 0.01 ||g - y0||`` to the end, minus the end.

    The end of the perturbation is that of the last hold or push (0 for a lag
    or noise alone); both runs are compared at the same times.
    """
    plant = _plant(cell)
    if not plant.perturbed:
        raise NotApplicable("no hold or push: a lag or noise acts throughout, nothing ends")
    run, ref = _run(cell), unperturbed(cell)
    m = min(len(run), len(ref))
    dev = np.linalg.norm(run.y[:m] - ref.y[:m], axis=1)
    band = SETTLE_BAND * _amplitude(cell, run)
    t_end = plant.perturbation_end
    outside = np.nonzero((dev > band) & _after(run, t_end)[:m])[0]
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if last + 1 >= m:
        raise NotReached("the run does not settle within its duration")
    return float(run.t[last + 1] - t_end)


@metric(
    "perturbation_peak_acceleration_ratio",
    "peak ||y''|| from the end of the perturbation on, over the peak of the unperturbed run",
    "1",
)
def peak_acceleration_ratio(cell: CellResult) -> float:
    """``max ||y''(t)||`` for ``t >=`` the end of the perturbation, over the unperturbed peak.

    Both accelerations are the executed positions' (docs/method-metrics.md §1.8), not the
    ones the variant reports: a release that makes the robot jump shows in them.
    """
    plant = _plant(cell)
    run, ref = _run(cell), unperturbed(cell)
    run_acc = executed_derivatives(run.t, run.y)[1]
    ref_acc = executed_derivatives(ref.t, ref.y)[1]
    after = np.linalg.norm(run_acc[_after(run, _recovery_start(cell, plant))], axis=1)
    peak_ref = float(np.linalg.norm(ref_acc, axis=1).max())
    if peak_ref == 0.0:
        raise NotApplicable("the unperturbed run does not accelerate")
    return float(after.max()) / peak_ref


@metric(
    "perturbation_path_deviation",
    "largest distance of the executed positions from the unperturbed run's path",
    "m",
)
def path_deviation(cell: CellResult) -> float:
    """``max_t min_u ||y(t) - y_ref(u)||``: timing-free, so a slowed run is not penalised."""
    _plant(cell)
    run, ref = _run(cell), unperturbed(cell)
    distances, _ = cKDTree(ref.y).query(run.y)
    return float(np.max(distances))


@metric(
    "perturbation_overshoot",
    "largest excursion beyond the goal along the start-goal direction",
    "m",
)
def overshoot(cell: CellResult) -> float:
    """``max(0, max_t (y(t) - g) . u)`` with ``u`` the unit vector from ``y0`` to ``g``."""
    _plant(cell)
    run = _run(cell)
    g = cell.scenario.final_goal()
    d = g - run.y[0]
    norm = float(np.linalg.norm(d))
    if norm == 0.0:
        raise NotApplicable("the goal is the start: no direction to overshoot")
    return max(0.0, float(np.max((run.y - g) @ (d / norm))))
