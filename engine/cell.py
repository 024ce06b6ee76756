"""Execution of one (scenario, variant) cell through the public :class:`Variant` interface.

:func:`run_cell` creates the variant with the scenario's settings, fits it to the
demo, starts it and steps it to the end of the scenario, applying due events
before each step and timing every ``step(dt)``; the outcome is a
:class:`~dmpbench.scenarios.scenario.CellResult` in memory (the sweep stores it).
"""

from __future__ import annotations

import dataclasses
import math
import time
import traceback
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import variants
from ..scenarios.scenario import CellResult, Event, Scenario
from ..variants import StoppingRule, Trajectory, Variant
from ..variants.interface import VariantWarning
from .plant import PlantRun

#: Samples of the predicted path recorded around events (Fig. 3 uses 40).
PREDICTED_PATH_SAMPLES = 40


def run_cell(
    scenario: Scenario, variant_name: str, extra_params: Mapping[str, Any] | None = None
) -> CellResult:
    """Execute ``variant_name`` on ``scenario``.

    The variant is created with ``scenario.params_for(variant_name)`` updated by
    ``extra_params``, fitted to the scenario's demo and started at
    ``(y0, goal, T_f)``.  Before each step every due event is applied through
    the public interface (``set_goal``, ``set_via_points``,
    ``clear_via_points``); event times are compared with ``t_k = k·dt`` so
    the firing step does not depend on accumulated rounding.  Each
    ``step(dt)`` is timed with :func:`time.perf_counter`.  The loop ends by the
    scenario's stopping rule, or the variant's own ``stopping`` when the
    scenario sets none; fixed-duration rules step exactly to ``T_f``.  A
    scenario with a plant (docs/method-scenarios.md §9) steps the variant with
    the plant's measured state, ``step(dt, y_measured, dy_measured)``, and the executed
    trajectory is the plant's (:class:`~dmpbench.engine.plant.PlantRun`).

    Parameters
    ----------
    scenario : Scenario
        What to execute.
    variant_name : str
        A registered variant.
    extra_params : mapping, optional
        Constructor keywords overriding the scenario's settings.

    Returns
    -------
    CellResult
        ``status`` is ``"ok"``, ``"not_applicable"`` (the variant, as configured
        for the cell, lacks a capability the scenario needs or needs a feature it
        does not offer: :func:`not_applicable`; ``note`` says which) or ``"failed"``
        (an exception inside the cell, its constructor's included; ``note`` holds
        the error and ``info["traceback"]`` the traceback).

    Raises
    ------
    ValueError
        If ``variant_name`` is not registered.
    """
    cls = variants.get(variant_name)
    params = scenario.params_for(variant_name)
    params.update(extra_params or {})
    try:
        demo = scenario.load_demo()
    except Exception as exc:  # a broken demo must not stop a sweep
        return _failed_cell(scenario, variant_name, None, params, exc)
    cell = CellResult(scenario, variant_name, demo, None, np.empty(0), params=params)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", VariantWarning)
            # built before the applicability test: capabilities may depend on the parameters
            variant = cls(**params)
            why = not_applicable(scenario, variant_name, variant)
            if why is None:
                cell.params = variant.get_params()
                _execute(variant, scenario, cell)
    except Exception as exc:
        return _failed_cell(scenario, variant_name, demo, cell.params, exc)
    if why is not None:
        cell.status, cell.note = "not_applicable", why
    _record_warnings(cell, caught)  # the constructor's, too (re-issued unless VariantWarning)
    return cell


def not_applicable(scenario: Scenario, variant_name: str, variant: Variant) -> str | None:
    """Why ``variant`` (an instance, as configured for the cell) cannot run ``scenario``.

    It lacks a capability the scenario needs, or it requires a scenario feature
    (:attr:`~dmpbench.variants.Variant.requires`) the scenario does not offer; both
    are read from the instance, so that capabilities computed from the parameters
    (:class:`~dmpbench.variants.per_instance`) count.  None when it can.
    """
    capabilities = frozenset(variant.capabilities)
    missing = scenario.capabilities - capabilities
    if missing:
        have = ", ".join(sorted(capabilities)) or "none"
        return (
            f"needs capability {', '.join(sorted(missing))} (variant '{variant_name}' has: {have})"
        )
    unmet = frozenset(variant.requires) - scenario.capabilities
    if unmet:
        return f"variant '{variant_name}' runs only on scenarios with {', '.join(sorted(unmet))}"
    return None


def _record_warnings(cell: CellResult, caught: list[warnings.WarningMessage]) -> None:
    """Keep the variant's :class:`VariantWarning` s in the cell's record (and re-issue others).

    ``info["warnings"]`` lists each distinct message once with its count, in order.
    """
    counts: dict[str, int] = {}
    for w in caught:
        if issubclass(w.category, VariantWarning):
            text = f"{w.category.__name__}: {w.message}"
            counts[text] = counts.get(text, 0) + 1
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    if counts:
        cell.info["warnings"] = [{"warning": k, "count": n} for k, n in counts.items()]


def _failed_cell(
    scenario: Scenario, variant_name: str, demo: Any, params: dict, exc: BaseException
) -> CellResult:
    return CellResult(
        scenario,
        variant_name,
        demo,
        None,
        np.empty(0),
        params=params,
        status="failed",
        note=f"{type(exc).__name__}: {exc}",
        info={"traceback": traceback.format_exc()},
    )


def _apply_event(variant: Variant, event: Event) -> None:
    # Event.__post_init__ guarantees each kind's fields; the asserts narrow their types
    if event.kind == "goal":
        assert event.goal is not None
        variant.set_goal(event.goal)
    elif event.kind == "via_points":
        assert event.group is not None and event.points is not None
        variant.set_via_points(event.group, event.points, event.phases)
    else:
        assert event.group is not None
        variant.clear_via_points(event.group)


def _snapshot(variant: Variant, t: float, when: str) -> dict[str, Any] | None:
    """The variant's predicted path, if it offers one (DMP++'s Fig. 3 prediction)."""
    fn = getattr(variant, "predicted_path", None)
    if not callable(fn):
        return None
    path = np.asarray(fn(PREDICTED_PATH_SAMPLES), dtype=float)
    return {"t": t, "s": float(variant.state.s), "when": when, "path": path.tolist()}


def _execute(variant: Variant, scenario: Scenario, cell: CellResult) -> None:
    demo = cell.demo
    variant.fit(demo)
    y0 = scenario.start(demo)
    duration = scenario.commanded_duration(demo)
    dt = scenario.dt
    rule: StoppingRule = scenario.stopping if scenario.stopping is not None else variant.stopping
    goal = np.asarray(scenario.goal, dtype=float)
    state = variant.start(y0, goal, duration)
    states = [state]
    step_times: list[float] = []
    pending = list(scenario.events)
    fired: list[dict[str, Any]] = []
    predictions: list[dict[str, Any]] = []
    phases: list[dict[str, Any]] = []
    max_steps = math.ceil(max(rule.max_factor, 1.0) * duration / dt) + 10
    plant = None if scenario.plant is None else PlantRun(scenario.plant, state.y, dt)
    k = 0
    while not rule.done(state, goal, duration):
        if k >= max_steps:
            raise RuntimeError(f"stopping rule never held within {max_steps} steps")
        t_k = k * dt
        due = [e for e in pending if e.due(t_k, dt)]
        if due:
            snap = _snapshot(variant, t_k, "before")
            if snap is not None:
                predictions.append(snap)
            for e in due:
                _apply_event(variant, e)
                pending.remove(e)
                if e.kind == "goal":
                    goal = np.asarray(e.goal, dtype=float)
            fired.append({"step": k, "t": t_k, "events": [_event_label(e) for e in due]})
        h = min(dt, duration - state.t) if rule.fixed_duration else dt
        if plant is None:
            t0 = time.perf_counter()
            state = variant.step(h)
            step_times.append(time.perf_counter() - t0)
        else:
            y_measured, dy_measured = plant.measured(), plant.measured_velocity()
            t0 = time.perf_counter()
            state = variant.step(h, y_measured, dy_measured)
            step_times.append(time.perf_counter() - t0)
            plant.follow(state.y, state.t, h)
        states.append(state)
        k += 1
        if due:
            snap = _snapshot(variant, t_k, "after")
            if snap is not None:
                predictions.append(snap)
            vpp = getattr(variant, "via_point_phases", None)
            if isinstance(vpp, Mapping):
                phases.append({"t": t_k, "phases": _phases_by_point(vpp, variant)})
        if not _finite(state.y, state.dy):
            cell.trajectory = _executed(states, plant)
            cell.step_times = np.asarray(step_times)
            raise FloatingPointError(f"non-finite state at t = {state.t:.6g} s")
    cell.trajectory = _executed(states, plant)
    cell.step_times = np.asarray(step_times, dtype=float)
    extra = getattr(variant, "info", None)  # variant statistics, e.g. the MPC's solver failures
    if isinstance(extra, Mapping):
        cell.info.update(extra)
    cell.info.update(
        {
            "stopping": dataclasses.asdict(rule),
            "converged": bool(rule.converged(state, goal, duration)),
            "duration": duration,
            "events_fired": fired,
        }
    )
    if predictions:
        cell.info["predicted_paths"] = predictions
    if phases:
        cell.info["via_point_phases"] = phases


def _phases_by_point(phases: Mapping[str, Any], variant: Any) -> dict[str, list[float | None]]:
    """Each group's phases listed by the points' positions in the group as set.

    A variant that leaves points out (DMP++'s ``via_point_indices``, docs/method.md §5.10)
    lists phases of the points in use only; here a left-out point gets ``None``, so that a
    metric reading point ``k`` never takes another point's phase.
    """
    used = getattr(variant, "via_point_indices", None)
    out: dict[str, list[float | None]] = {}
    for group, values in phases.items():
        vals = [float(x) for x in np.asarray(values, dtype=float).ravel()]
        index = used.get(group) if isinstance(used, Mapping) else None
        if index is None:
            out[group] = list(vals)
            continue
        positions = [int(i) for i in np.asarray(index).ravel()]
        full: list[float | None] = [None] * (max(positions) + 1 if positions else 0)
        for i, x in zip(positions, vals, strict=True):
            full[i] = x
        out[group] = full
    return out


def _finite(y: Any, dy: Any) -> bool:
    """True when every entry of ``y`` and ``dy`` is finite.

    A state's few entries are tested as Python floats (``math.isfinite`` over
    ``tolist()``: 0.4 µs for a 2-D state, against 2.9 µs for ``numpy.isfinite``
    and ``all``, which decides for anything that is not a 1-D real array).
    """
    try:
        return all(map(math.isfinite, y.tolist())) and all(map(math.isfinite, dy.tolist()))
    except (AttributeError, TypeError):  # a list, a 2-D or complex array: numpy decides
        return bool(np.isfinite(y).all() and np.isfinite(dy).all())


def _executed(states: list[Any], plant: PlantRun | None) -> Trajectory:
    """The executed trajectory: the variant's states, or the plant's positions."""
    return Trajectory.from_states(states) if plant is None else plant.trajectory(states)


def _event_label(e: Event) -> str:
    return f"{e.kind}:{e.group}" if e.group else e.kind
