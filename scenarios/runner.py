"""Execute (scenario, variant) cells and sweeps; the on-disk results contract.

:func:`run_cell` drives one variant through one scenario using only the public
:class:`dmpbench.variants.Variant` interface.  :func:`run_sweep` runs a grid of cells in
parallel processes, writes every finished cell atomically and can resume an
interrupted sweep.

Results directory layout (read by :mod:`dmpbench.reports` and other tools)
----------------------------------------------------------------
``results.csv``
    Tidy rows ``scenario,variant,metric,value,note`` in grid order.  A metric
    that does not apply, or a cell that did not run, has the literal value
    ``NaN`` and a note saying why (every NaN has a note).
``trajectories/<scenario>/<variant>.csv``
    The executed trajectory: columns ``t, y_0..y_{n-1}, dy_0.., ddy_0..``
    (the contract) followed by the phase ``s``; one row per logged state, the
    initial state included.  Read columns by name (:func:`read_trajectory`).
``step_times/<scenario>/<variant>.npy``
    Wall time [s] of each ``step(dt)`` call (float64, one per step, i.e. one
    fewer than the trajectory rows), measured with ``time.perf_counter``.
``cells/<scenario>__<variant>.json`` / ``.csv``
    Per-cell record (status, note, parameters, variant extras such as
    assigned via-point phases and predicted paths at events) and metric rows.
    The ``.csv`` is written last and marks the cell as finished.
``meta.json``
    Code version, package versions, machine, scenario definitions, per-cell
    parameters and status, and the start/end time of every (resumed) run.

Every file is written to a temporary name and moved into place with
:func:`os.replace`, so a killed sweep leaves only complete files (and
temporary ones, removed by the next run);
``resume=True`` recomputes exactly the cells without a finished record whose
fingerprint (scenario definition, variant, parameters) still matches.  Each
record also stores the run's metric list and the dmpbench version; resuming
with either changed raises a ``ValueError`` naming the difference, so one
results directory never mixes metric lists or code versions.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import math
import os
import platform
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from functools import partial
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from .. import variants
from ..variants import StoppingRule, Trajectory, Variant
from .executors import Executor, LocalExecutor
from .scenario import CellResult, Event, Scenario
from .scenario import get as get_scenario

#: ``evaluate(cell) -> [(metric, value, note), ...]``, injected by the caller.
Evaluator = Callable[[CellResult], list[tuple[str, float, str]]]

RESULT_COLUMNS = ("scenario", "variant", "metric", "value", "note")
CELLS_DIR = "cells"
TRAJECTORIES_DIR = "trajectories"
STEP_TIMES_DIR = "step_times"
RESULTS_FILE = "results.csv"
META_FILE = "meta.json"
#: Note given to a NaN metric value that came without one.
NAN_NOTE = "metric value is NaN (undefined for this run)"
#: Samples of the predicted path recorded around events (Fig. 3 uses 40).
PREDICTED_PATH_SAMPLES = 40


# --------------------------------------------------------------------------- #
# one cell
# --------------------------------------------------------------------------- #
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
    scenario sets none; fixed-duration rules step exactly to ``T_f``.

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
        ``status`` is ``"ok"``, ``"not_applicable"`` (the variant lacks a
        capability the scenario needs; ``note`` names it) or ``"failed"``
        (an exception inside the cell; ``note`` holds the error and
        ``info["traceback"]`` the traceback).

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
    missing = scenario.capabilities - frozenset(cls.capabilities)
    unmet = frozenset(cls.requires) - scenario.capabilities
    if missing:
        have = ", ".join(sorted(cls.capabilities)) or "none"
        cell.status = "not_applicable"
        cell.note = (
            f"needs capability {', '.join(sorted(missing))} (variant '{variant_name}' has: {have})"
        )
        return cell
    if unmet:
        cell.status = "not_applicable"
        cell.note = (
            f"variant '{variant_name}' runs only on scenarios with {', '.join(sorted(unmet))}"
        )
        return cell
    try:
        variant = variants.create(variant_name, **params)
        cell.params = variant.get_params()
        _execute(variant, scenario, cell)
    except Exception as exc:
        return _failed_cell(scenario, variant_name, demo, cell.params, exc)
    return cell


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
    if event.kind == "goal":
        variant.set_goal(event.goal)
    elif event.kind == "via_points":
        variant.set_via_points(event.group, event.points, event.phases)
    else:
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
        t0 = time.perf_counter()
        state = variant.step(h)
        step_times.append(time.perf_counter() - t0)
        states.append(state)
        k += 1
        if due:
            snap = _snapshot(variant, t_k, "after")
            if snap is not None:
                predictions.append(snap)
            vpp = getattr(variant, "via_point_phases", None)
            if isinstance(vpp, Mapping):
                phases.append(
                    {"t": t_k, "phases": {g: np.asarray(p).tolist() for g, p in vpp.items()}}
                )
        if not (np.all(np.isfinite(state.y)) and np.all(np.isfinite(state.dy))):
            cell.trajectory = Trajectory.from_states(states)
            cell.step_times = np.asarray(step_times)
            raise FloatingPointError(f"non-finite state at t = {state.t:.6g} s")
    cell.trajectory = Trajectory.from_states(states)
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


def _event_label(e: Event) -> str:
    return f"{e.kind}:{e.group}" if e.group else e.kind


# --------------------------------------------------------------------------- #
# serialisation helpers
# --------------------------------------------------------------------------- #
def _jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples, dataclasses and mappings to JSON types."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        items = sorted(obj) if isinstance(obj, (set, frozenset)) else obj
        return [_jsonable(v) for v in items]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return repr(obj)
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return repr(obj)


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """A JSON-ready description of ``scenario`` (stored in ``meta.json``)."""
    return _jsonable(scenario)


def cell_key(scenario: str, variant: str) -> str:
    """File stem of a cell: ``<scenario>__<variant>``."""
    return f"{scenario}__{variant}"


def _fingerprint(
    scenario: Scenario,
    variant: str,
    extra: Mapping[str, Any],
    metrics: Sequence[str] | None,
    version: str,
) -> str:
    """Hash of everything a cell's files depend on: its definition, the metric list, the code."""
    blob = json.dumps(
        [
            scenario_to_dict(scenario),
            variant,
            _jsonable(extra),
            None if metrics is None else list(metrics),
            version,
        ],
        sort_keys=True,
        default=repr,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _save_npy(path: Path, arr: np.ndarray) -> None:
    with path.open("wb") as fh:  # a file object: np.save must not append ".npy"
        np.save(fh, arr)


def _write_text(path: Path, text: str) -> None:
    _atomic_write(path, lambda p: p.write_text(text))


def _csv_field(value: Any) -> str:
    s = str(value)
    if any(c in s for c in ',"\n\r'):
        s = '"' + s.replace('"', '""') + '"'
    return s


#: How a NaN value is written in ``results.csv`` (pandas reads it back as NaN by default).
NAN_TEXT = "NaN"


def _rows_to_csv(rows: Iterable[Sequence[Any]]) -> str:
    lines = [",".join(RESULT_COLUMNS)]
    for scenario, variant, metric, value, note in rows:
        v = float(value)
        vs = NAN_TEXT if math.isnan(v) else repr(v)
        lines.append(",".join(_csv_field(x) for x in (scenario, variant, metric, vs, note)))
    return "\n".join(lines) + "\n"


def trajectory_columns(n_dof: int) -> list[str]:
    """Trajectory CSV columns: ``t, y_i.., dy_i.., ddy_i..`` (the contract), then ``s``."""
    cols = ["t"]
    for prefix in ("y", "dy", "ddy"):
        cols += [f"{prefix}_{i}" for i in range(n_dof)]
    return [*cols, "s"]


def write_trajectory(path: Path, traj: Trajectory) -> None:
    """Write ``traj`` as a trajectory CSV (full double precision)."""
    data = np.column_stack([traj.t, traj.y, traj.dy, traj.ddy, traj.s])
    header = ",".join(trajectory_columns(traj.n_dof))
    _atomic_write(
        path, lambda p: np.savetxt(p, data, delimiter=",", header=header, comments="", fmt="%.17g")
    )


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory CSV written by :func:`write_trajectory`.

    Columns are selected by name, so their order does not matter.

    Raises
    ------
    ValueError
        If a column of :func:`trajectory_columns` is missing.
    """
    path = Path(path)
    with path.open() as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    index = {name: i for i, name in enumerate(header)}
    n = sum(1 for h in header if h.startswith("y_"))
    missing = [c for c in trajectory_columns(n) if c not in index]
    if missing:
        raise ValueError(f"{path}: trajectory CSV lacks the columns {missing}")

    def cols(prefix: str) -> np.ndarray:
        return data[:, [index[f"{prefix}_{i}"] for i in range(n)]]

    return Trajectory(
        t=data[:, index["t"]], s=data[:, index["s"]], y=cols("y"), dy=cols("dy"), ddy=cols("ddy")
    )


# --------------------------------------------------------------------------- #
# the sweep
# --------------------------------------------------------------------------- #
@dataclasses.dataclass(frozen=True)
class CellSpec:
    """One cell of a sweep."""

    scenario: Scenario
    variant: str
    extra_params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    #: Metric names the sweep evaluates (None: not declared by the caller).
    metrics: tuple[str, ...] | None = None
    #: dmpbench version computing the cell.
    version: str = dataclasses.field(default_factory=lambda: package_version())

    @property
    def key(self) -> str:
        return cell_key(self.scenario.name, self.variant)

    @property
    def fingerprint(self) -> str:
        return _fingerprint(
            self.scenario, self.variant, self.extra_params, self.metrics, self.version
        )


@dataclasses.dataclass
class CellOutput:
    """Everything a finished cell produced, computed without touching the disk."""

    record: dict[str, Any]
    rows: list[tuple[str, float, str]]
    trajectory: Trajectory | None
    step_times: np.ndarray


def compute_cell(spec: CellSpec, evaluate: Evaluator | None = None) -> CellOutput:
    """Run one cell and evaluate it; pure (no files), so it runs on any worker."""
    t0 = time.perf_counter()
    cell = run_cell(spec.scenario, spec.variant, spec.extra_params)
    wall = time.perf_counter() - t0
    rows = [
        (m, float(val), note or (NAN_NOTE if math.isnan(float(val)) else ""))
        for m, val, note in (evaluate(cell) if evaluate is not None else [])
    ]
    record = {
        "scenario": spec.scenario.name,
        "variant": spec.variant,
        "status": cell.status,
        "note": cell.note,
        "fingerprint": spec.fingerprint,
        "metrics": None if spec.metrics is None else list(spec.metrics),
        "package_version": spec.version,
        "params": _jsonable(cell.params),
        "extra_params": _jsonable(spec.extra_params),
        "n_states": 0 if cell.trajectory is None else len(cell.trajectory),
        "cell_wall_time": wall,
        "finished": _now(),
        "info": _jsonable(cell.info),
    }
    return CellOutput(record, rows, cell.trajectory, cell.step_times)


def _store_cell(out: Path, spec: CellSpec, result: CellOutput) -> dict[str, Any]:
    """Write a finished cell's files (the metric rows last: they mark it finished)."""
    sc, v = spec.scenario.name, spec.variant
    traj_path = out / TRAJECTORIES_DIR / sc / f"{v}.csv"
    times_path = out / STEP_TIMES_DIR / sc / f"{v}.npy"
    if result.trajectory is not None:
        write_trajectory(traj_path, result.trajectory)
        _atomic_write(times_path, lambda p: _save_npy(p, result.step_times))
    else:
        for stale in (traj_path, times_path):
            stale.unlink(missing_ok=True)
    cells = out / CELLS_DIR
    _write_text(cells / f"{spec.key}.json", json.dumps(result.record, indent=1))
    _write_text(cells / f"{spec.key}.csv", _rows_to_csv((sc, v, *r) for r in result.rows))
    return result.record


def _load_record(out: Path, spec: CellSpec) -> dict[str, Any] | None:
    """The finished record of ``spec`` in ``out``, or None if absent or stale.

    Raises
    ------
    ValueError
        If the record was computed with another metric list or dmpbench version
        (these apply to the whole run: resuming would mix results).
    """
    rec_path = out / CELLS_DIR / f"{spec.key}.json"
    if not (out / CELLS_DIR / f"{spec.key}.csv").exists() or not rec_path.exists():
        return None
    try:
        record = json.loads(rec_path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    if record.get("fingerprint") == spec.fingerprint:
        return record
    clash = _run_settings_clash(record, spec)
    if clash:
        raise ValueError(
            f"cannot resume in {out}: cell {spec.key} was computed {clash}; "
            "start over without resume ('dmpbench run' without --resume) "
            "or write to another directory"
        )
    return None  # the cell's own definition changed: recompute it


def _run_settings_clash(record: Mapping[str, Any], spec: CellSpec) -> str:
    """What differs between the run-wide settings of ``record`` and ``spec`` ("" if nothing)."""
    parts = []
    want = None if spec.metrics is None else list(spec.metrics)
    if "metrics" not in record:
        parts.append("by a dmpbench that did not record its metric list")
    elif record["metrics"] != want:
        had = record["metrics"]
        if had is None or want is None:
            parts.append(f"with metrics {_names(had)} but this run evaluates {_names(want)}")
        elif set(had) == set(want):
            parts.append(f"with the same metrics in another order {_names(had)}")
        else:
            dropped = [m for m in had if m not in want]
            added = [m for m in want if m not in had]
            parts.append(
                f"with another metric list (not evaluated now: {', '.join(dropped) or '-'}; "
                f"new: {', '.join(added) or '-'})"
            )
    have = record.get("package_version")
    if have != spec.version:
        parts.append(f"with dmpbench {have or 'of unknown version'} but this is {spec.version}")
    return "; and ".join(parts)


def _names(metrics: Sequence[str] | None) -> str:
    return "(not declared)" if metrics is None else "[" + ", ".join(metrics) + "]"


def _resolve_scenarios(scenarios: Iterable[str | Scenario]) -> list[Scenario]:
    out: dict[str, Scenario] = {}
    for sc in scenarios:
        obj = get_scenario(sc) if isinstance(sc, str) else sc
        if not isinstance(obj, Scenario):
            raise TypeError(f"expected a scenario name or Scenario, got {type(sc).__name__}")
        out.setdefault(obj.name, obj)
    if not out:
        raise ValueError("no scenarios to run")
    return list(out.values())


def _resolve_metric_names(
    names: Sequence[str] | None, evaluate: Evaluator | None
) -> tuple[str, ...] | None:
    if names is None:
        return None
    if evaluate is None:
        raise ValueError("metric_names given without an evaluate function")
    if isinstance(names, str) or not all(isinstance(n, str) and n for n in names):
        raise ValueError(f"metric_names must be a sequence of non-empty names, got {names!r}")
    return tuple(names)


def _resolve_variants(names: Iterable[str]) -> list[str]:
    out = list(dict.fromkeys(names))
    if not out:
        raise ValueError("no variants to run")
    for name in out:
        variants.get(name)  # ValueError listing the available ones
    return out


def run_sweep(
    scenarios: Iterable[str | Scenario],
    variant_names: Iterable[str],
    out_dir: str | Path,
    jobs: int = 1,
    resume: bool = False,
    evaluate: Evaluator | None = None,
    extra_params: Mapping[str, Mapping[str, Any]] | None = None,
    progress: bool = True,
    executor: Executor | None = None,
    metric_names: Sequence[str] | None = None,
) -> list[dict[str, Any]]:
    """Run every (scenario, variant) cell and write the results directory.

    Parameters
    ----------
    scenarios : iterable of str or Scenario
        Scenario names (or objects), in report order.
    variant_names : iterable of str
        Registered variant names.
    out_dir : path
        Results directory (created; see the module docstring for its layout).
    jobs : int
        Worker processes (joblib; ``-1`` = all cores).  Results do not depend
        on it.
    resume : bool
        Keep finished cells of a previous (interrupted) sweep in ``out_dir``
        and compute only the others (and those whose definition changed).
        Without it, earlier cell files in ``out_dir`` are discarded.
    evaluate : callable, optional
        ``evaluate(cell) -> [(metric, value, note), ...]`` (the CLI passes
        :func:`dmpbench.metrics.registry.evaluate`); no metric rows when omitted.
    extra_params : mapping, optional
        Per-variant constructor keywords applied to every scenario.
    progress : bool
        Show a tqdm progress bar on stderr.
    executor : Executor, optional
        Where the cells run (default: :class:`~scenarios.executors.LocalExecutor`
        with ``jobs`` processes; e.g. a :class:`~scenarios.executors.DaskExecutor`).
        Cells are computed on the workers and written here, so the results
        are the same whichever executor runs them.
    metric_names : sequence of str, optional
        The metrics ``evaluate`` computes, in order.  Stored with every cell
        (with the dmpbench version) so that ``resume`` refuses a directory
        computed with another metric list.

    Returns
    -------
    list of dict
        The per-cell records, in grid order.

    Raises
    ------
    ValueError
        For unknown names, bad ``jobs``, ``metric_names`` without ``evaluate``,
        or (``resume``) finished cells computed with another metric list or
        dmpbench version.
    """
    from tqdm import tqdm

    if executor is None:
        executor = LocalExecutor(jobs)
    scs = _resolve_scenarios(scenarios)
    names = _resolve_variants(variant_names)
    extra = {k: dict(v) for k, v in (extra_params or {}).items()}
    metrics = _resolve_metric_names(metric_names, evaluate)
    version = package_version()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    started = _now()
    if resume:
        _remove_torn_writes(out)
    else:
        _clear_outputs(out)
    specs = [CellSpec(sc, v, extra.get(v, {}), metrics, version) for sc in scs for v in names]
    records: dict[str, dict[str, Any]] = {}
    if resume:
        for spec in specs:
            rec = _load_record(out, spec)
            if rec is not None:
                records[spec.key] = rec
    todo = [s for s in specs if s.key not in records]
    bar = tqdm(
        total=len(specs),
        initial=len(records),
        desc="dmpbench cells",
        unit="cell",
        file=sys.stderr,
        disable=not progress,
    )
    computed: list[str] = []
    by_key = {s.key: s for s in todo}
    try:
        for result in executor.map_unordered(partial(compute_cell, evaluate=evaluate), todo):
            rec = result.record
            key = cell_key(rec["scenario"], rec["variant"])
            records[key] = _store_cell(out, by_key[key], result)
            computed.append(key)
            bar.set_postfix_str(key, refresh=False)
            bar.update(1)
    finally:
        bar.close()
    ordered = [records[s.key] for s in specs]
    _assemble_results(out, specs)
    _write_meta(out, scs, names, executor.describe(), resume, started, ordered, computed)
    return ordered


def _clear_outputs(out: Path) -> None:
    """Remove the cell, trajectory and step-time files of an earlier sweep in ``out``."""
    for sub in (CELLS_DIR, TRAJECTORIES_DIR, STEP_TIMES_DIR):
        d = out / sub
        if not d.is_dir():
            continue
        for f in sorted(d.rglob("*"), reverse=True):
            if f.is_file() and f.suffix in (".csv", ".json", ".npy", ".tmp"):
                f.unlink()
            elif f.is_dir() and not any(f.iterdir()):
                f.rmdir()
    for name in (RESULTS_FILE, META_FILE):
        (out / name).unlink(missing_ok=True)


def _remove_torn_writes(out: Path) -> None:
    """Delete temporary files a killed sweep left behind (see :func:`_atomic_write`)."""
    candidates = [*out.glob(".*.tmp")]
    for sub in (CELLS_DIR, TRAJECTORIES_DIR, STEP_TIMES_DIR):
        if (out / sub).is_dir():
            candidates += (out / sub).rglob(".*.tmp")
    for f in candidates:
        if f.is_file():
            f.unlink()


def _assemble_results(out: Path, specs: Sequence[CellSpec]) -> None:
    parts = []
    for spec in specs:
        text = (out / CELLS_DIR / f"{spec.key}.csv").read_text()
        parts.append(text.split("\n", 1)[1])
    _write_text(out / RESULTS_FILE, ",".join(RESULT_COLUMNS) + "\n" + "".join(parts))


# --------------------------------------------------------------------------- #
# meta data
# --------------------------------------------------------------------------- #
def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def package_version() -> str:
    """The installed dmpbench version (``"unknown"`` when run from an uninstalled tree)."""
    try:
        return metadata.version("dmpbench")
    except metadata.PackageNotFoundError:
        return "unknown"


def code_version() -> dict[str, Any]:
    """The dmpbench version: package version and, in a git checkout, the commit."""
    info: dict[str, Any] = {
        "package_version": package_version(),
        "git_commit": None,
        "git_dirty": None,
    }
    root = Path(__file__).resolve().parent.parent
    if (root / ".git").exists():
        try:
            commit = subprocess.run(
                ["git", "-C", str(root), "rev-parse", "HEAD"],
                capture_output=True,
                text=True,
                timeout=10,
                check=True,
            ).stdout.strip()
            dirty = subprocess.run(
                ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                timeout=10,
                check=True,
            ).stdout.strip()
            info.update(git_commit=commit, git_dirty=bool(dirty))
        except (OSError, subprocess.SubprocessError):
            pass
    return info


def package_versions() -> dict[str, str]:
    """Versions of Python and the numerical dependencies."""
    out = {"python": platform.python_version()}
    for pkg in ("numpy", "scipy", "pandas", "matplotlib", "joblib", "tqdm", "similaritymeasures"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            continue
    return out


def machine_info() -> dict[str, Any]:
    """Platform and CPU count of the machine running the sweep."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
    }


def _write_meta(
    out: Path,
    scs: Sequence[Scenario],
    names: Sequence[str],
    execution: Mapping[str, Any],
    resume: bool,
    started: str,
    records: Sequence[dict[str, Any]],
    computed: Sequence[str],
) -> None:
    runs: list[dict[str, Any]] = []
    if resume and (out / META_FILE).exists():
        try:
            runs = list(json.loads((out / META_FILE).read_text()).get("runs", []))
        except (OSError, json.JSONDecodeError):
            runs = []
    runs.append(
        {
            "started": started,
            "finished": _now(),
            **execution,
            "resume": resume,
            "computed_cells": list(computed),
        }
    )
    meta = {
        "code": code_version(),
        "packages": package_versions(),
        "machine": machine_info(),
        "started": runs[0]["started"],
        "finished": runs[-1]["finished"],
        "runs": runs,
        "scenarios": {sc.name: scenario_to_dict(sc) for sc in scs},
        "variants": {
            v: {
                "label": variants.get(v).label,
                "capabilities": sorted(variants.get(v).capabilities),
            }
            for v in names
        },
        "cells": {
            cell_key(r["scenario"], r["variant"]): {
                k: r[k]
                for k in (
                    "scenario",
                    "variant",
                    "status",
                    "note",
                    "params",
                    "n_states",
                    "cell_wall_time",
                )
            }
            for r in records
        },
        "layout": {
            "results": RESULTS_FILE,
            "trajectories": f"{TRAJECTORIES_DIR}/<scenario>/<variant>.csv (t, y_i, dy_i, ddy_i, s)",
            "step_times": f"{STEP_TIMES_DIR}/<scenario>/<variant>.npy (seconds per step)",
            "cells": f"{CELLS_DIR}/<scenario>__<variant>.json|.csv",
        },
    }
    _write_text(out / META_FILE, json.dumps(meta, indent=1))
