"""The sweep: a grid of (scenario, variant) cells run by an executor into a run directory.

:func:`run_sweep` computes every cell with :func:`compute_cell` (no file
access, so any :class:`~dmpbench.scenarios.executors.Executor` can run it),
stores each finished cell as it arrives (:mod:`dmpbench.scenarios.store`) and
finally writes ``results.csv`` and ``meta.json``.  With ``resume=True`` it keeps
the finished cells whose fingerprint (scenario definition, variant, parameters,
metric list, dmpbench version, code state) still matches and recomputes cells
whose own definition changed; a finished cell computed with another metric
list, dmpbench version or code (:func:`dmpbench.scenarios.provenance.code_state`)
makes it refuse with a ``ValueError`` naming the difference, so one run
directory never mixes code states.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from .. import variants
from ..plugins import PLUGIN_FILES_ENV, load_plugin_file
from ..variants import Trajectory
from . import provenance, rundir
from . import store as st
from .cell import run_cell
from .executors import Executor, LocalExecutor
from .scenario import CellResult, Scenario
from .scenario import get as get_scenario
from .serial import jsonable

#: ``evaluate(cell) -> [(metric, value, note), ...]``, injected by the caller.
Evaluator = Callable[[CellResult], list[tuple[str, float, str]]]


@dataclasses.dataclass(frozen=True)
class CellSpec:
    """One cell of a sweep."""

    scenario: Scenario
    variant: str
    extra_params: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    #: Metric names the sweep evaluates (None: not declared by the caller).
    metrics: tuple[str, ...] | None = None
    #: dmpbench version computing the cell.
    version: str = dataclasses.field(default_factory=lambda: provenance.package_version())
    #: :attr:`~dmpbench.scenarios.provenance.CodeState.id` of the sources computing it.
    code: str | None = None
    #: Time limit [s] of the cell (None: none); not part of the fingerprint.
    timeout: float | None = None
    #: ``--plugin`` files loaded by the process that made the spec; a worker loads them
    #: before running the cell (a reused worker process predates the environment variable).
    plugin_files: tuple[str, ...] = dataclasses.field(default_factory=lambda: _plugin_files())

    @property
    def key(self) -> str:
        """File stem ``<scenario>__<variant>``."""
        return st.cell_key(self.scenario.name, self.variant)

    @property
    def fingerprint(self) -> str:
        """:func:`dmpbench.scenarios.store.fingerprint` of the cell."""
        return st.fingerprint(
            self.scenario, self.variant, self.extra_params, self.metrics, self.version, self.code
        )


def _plugin_files() -> tuple[str, ...]:
    return tuple(f for f in os.environ.get(PLUGIN_FILES_ENV, "").split(os.pathsep) if f)


@dataclasses.dataclass
class CellOutput:
    """Everything a finished cell produced, computed without touching the disk."""

    record: dict[str, Any]
    rows: list[tuple[str, float, str]]
    trajectory: Trajectory | None
    step_times: np.ndarray


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


#: Cell statuses that are failures (a run with such cells exits non-zero in the CLI).
FAILED_STATUSES = frozenset({"failed", "timed_out"})


def default_cell_timeout(scenario: Scenario) -> float:
    """The default time limit [s] of a cell of ``scenario``.

    60 s plus 10 ms per control step of three times the commanded duration
    (30 s when the scenario takes the demo's): ample for every built-in cell
    (the slowest paper cell, the MPC, takes about 2 s), small enough that a
    variant that never returns does not hold a sweep for long.
    """
    duration = scenario.duration if scenario.duration is not None else 30.0
    return 60.0 + 0.01 * math.ceil(3.0 * duration / scenario.dt)


class CellTimeout(BaseException):
    """Raised inside a cell by its watchdog (a BaseException: variants' handlers miss it)."""


def _on_alarm(_signum: int, _frame: Any) -> None:
    raise CellTimeout


def _run_limited(spec: CellSpec) -> tuple[CellResult, float]:
    """``run_cell`` under a ``SIGALRM`` watchdog of ``spec.timeout`` seconds."""
    limit = spec.timeout
    t0 = time.perf_counter()
    usable = (
        limit is not None
        and hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )
    if not usable:
        if limit is not None:  # e.g. a dask worker thread: SIGALRM only reaches the main thread
            warnings.warn(
                f"cell {spec.key}: the {limit:g} s time limit is not enforced outside the "
                "main thread (SIGALRM watchdog)",
                RuntimeWarning,
                stacklevel=2,
            )
        cell = run_cell(spec.scenario, spec.variant, spec.extra_params)
        return cell, time.perf_counter() - t0
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    try:
        signal.setitimer(signal.ITIMER_REAL, float(limit))  # type: ignore[arg-type]
        try:
            cell = run_cell(spec.scenario, spec.variant, spec.extra_params)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
    except CellTimeout:
        params = spec.scenario.params_for(spec.variant)
        params.update(spec.extra_params)
        cell = CellResult(
            spec.scenario,
            spec.variant,
            None,  # type: ignore[arg-type]
            None,
            np.empty(0),
            params=params,
            status="timed_out",
            note=f"timed out: stopped after the cell time limit of {limit:g} s (--cell-timeout)",
            info={"timeout": limit},
        )
    finally:
        signal.signal(signal.SIGALRM, previous)
    return cell, time.perf_counter() - t0


def compute_cell(spec: CellSpec, evaluate: Evaluator | None = None) -> CellOutput:
    """Run one cell and evaluate it; pure (no files), so it runs on any worker.

    A cell running longer than ``spec.timeout`` is stopped by a ``SIGALRM``
    watchdog (in the worker's main thread, where joblib's and the in-process
    executor's cells run) and comes back with status ``timed_out``.
    """
    for path in spec.plugin_files:
        load_plugin_file(path)  # once per process; a no-op where it is loaded already
    cell, wall = _run_limited(spec)
    rows = [
        (m, float(val), note or (st.NAN_NOTE if math.isnan(float(val)) else ""))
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
        "code": spec.code,
        "params": jsonable(cell.params),
        "extra_params": jsonable(spec.extra_params),
        "n_states": 0 if cell.trajectory is None else len(cell.trajectory),
        "cell_wall_time": wall,
        "finished": _now(),
        "info": jsonable(cell.info),
    }
    return CellOutput(record, rows, cell.trajectory, cell.step_times)


# --------------------------------------------------------------------------- #
# resume
# --------------------------------------------------------------------------- #
def _load_record(
    out: Path,
    spec: CellSpec,
    old_code: provenance.CodeState | None,
    code: provenance.CodeState,
    invalid: dict[str, str],
) -> dict[str, Any] | None:
    """The finished record of ``spec`` in ``out``, or None if absent, invalid or stale.

    An invalid cell (:func:`dmpbench.scenarios.store.read_cell`) is added to
    ``invalid`` with the problem and recomputed.

    Raises
    ------
    ValueError
        If the record was computed with another metric list, dmpbench version
        or code state (these apply to the whole run: resuming would mix results).
    """
    record, problem = st.read_cell(out, spec.key)
    if record is None:
        if problem:
            invalid[spec.key] = problem
        return None
    if record.get("status") in FAILED_STATUSES:
        return None  # a failed or timed-out cell is retried (perhaps with a longer --cell-timeout)
    if record.get("fingerprint") == spec.fingerprint:
        return record
    clash = _run_settings_clash(record, spec, old_code, code)
    if clash:
        raise ValueError(
            f"cannot resume in {out}: cell {spec.key} was computed {clash}; "
            "start over without resume ('dmpbench run --overwrite' without --resume) "
            "or write to another directory"
        )
    return None  # the cell's own definition changed: recompute it


def _code_clash(
    had: Any, spec: CellSpec, old: provenance.CodeState | None, new: provenance.CodeState
) -> str:
    if had == spec.code:
        return ""
    if had is None:
        return "by a dmpbench that did not record its code state"
    if old is not None and old.id == had:
        files = provenance.changed_files(old.files, new.files)
        where = f" at commit {old.git_commit[:12]}" if old.git_commit else ""
        moved = new.git_commit is not None and new.git_commit != old.git_commit
        now = f" (now commit {new.git_commit[:12]})" if moved and new.git_commit else ""
        listed = ", ".join(files[:8]) + (f" and {len(files) - 8} more" if len(files) > 8 else "")
        return f"by other code{where}: changed since: {listed or 'unknown'}{now}"
    return f"by other code (sources {had}, now {spec.code})"


def _run_settings_clash(
    record: Mapping[str, Any],
    spec: CellSpec,
    old_code: provenance.CodeState | None,
    code: provenance.CodeState,
) -> str:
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
    changed = _code_clash(record.get("code"), spec, old_code, code)
    if changed:
        parts.append(changed)
    return "; and ".join(parts)


def _names(metrics: Sequence[str] | None) -> str:
    return "(not declared)" if metrics is None else "[" + ", ".join(metrics) + "]"


# --------------------------------------------------------------------------- #
# the sweep
# --------------------------------------------------------------------------- #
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
    overwrite: bool = True,
    cell_timeout: float | None = None,
) -> list[dict[str, Any]]:
    """Run every (scenario, variant) cell and write the run directory.

    Parameters
    ----------
    scenarios : iterable of str or Scenario
        Scenario names (or objects), in report order.
    variant_names : iterable of str
        Registered variant names.
    out_dir : path
        Run directory (created; its format is ``docs/run-directory.md``).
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
        Where the cells run (default: :class:`~dmpbench.scenarios.executors.LocalExecutor`
        with ``jobs`` processes; e.g. a :class:`~dmpbench.scenarios.executors.DaskExecutor`).
        Cells are computed on the workers and written here, so the results
        are the same whichever executor runs them.
    metric_names : sequence of str, optional
        The metrics ``evaluate`` computes, in order.  Stored with every cell
        (with the dmpbench version and code state) so that ``resume`` refuses
        a directory computed with another metric list.
    overwrite : bool
        Without ``resume``, replace the files of an earlier run in ``out_dir``
        (the command line passes ``--overwrite``; default True).  Whatever it
        is, dmpbench writes only into a new or empty directory or a
        directory holding its marker file, deletes only files it writes, and
        holds an exclusive lock on the directory while the sweep runs.
    cell_timeout : float, optional
        Time limit of every cell [s]; default :func:`default_cell_timeout` of
        the cell's scenario.  A cell over it is stopped and recorded with
        status ``timed_out``; the sweep goes on.

    Returns
    -------
    list of dict
        The per-cell records, in grid order.

    Raises
    ------
    ValueError
        For unknown names, bad ``jobs``, ``metric_names`` without ``evaluate``,
        or (``resume``) finished cells computed with another metric list,
        dmpbench version or code state;
        :class:`~dmpbench.scenarios.rundir.RunDirError` (a ``ValueError``) for
        a directory that is not a run directory, a run directory without
        ``resume``/``overwrite``, or one another process is writing.
    """
    from tqdm import tqdm

    if executor is None:
        executor = LocalExecutor(jobs)
    scs = _resolve_scenarios(scenarios)
    names = _resolve_variants(variant_names)
    extra = {k: dict(v) for k, v in (extra_params or {}).items()}
    metrics = _resolve_metric_names(metric_names, evaluate)
    if cell_timeout is not None and not cell_timeout > 0:
        raise ValueError(f"cell_timeout must be > 0 seconds, got {cell_timeout!r}")
    version = provenance.package_version()
    code = provenance.code_state()
    out = Path(out_dir)
    rundir.check_run_dir(out, resume=resume, overwrite=overwrite)  # before creating anything
    out.mkdir(parents=True, exist_ok=True)
    with rundir.RunLock(out):
        rundir.check_run_dir(out, resume=resume, overwrite=overwrite)  # again, owning it
        return _sweep_locked(
            out,
            scs,
            names,
            extra,
            metrics,
            version,
            code,
            resume,
            evaluate,
            progress,
            executor,
            cell_timeout,
            tqdm,
        )


def _sweep_locked(
    out: Path,
    scs: list[Scenario],
    names: list[str],
    extra: dict[str, dict[str, Any]],
    metrics: tuple[str, ...] | None,
    version: str,
    code: provenance.CodeState,
    resume: bool,
    evaluate: Evaluator | None,
    progress: bool,
    executor: Executor,
    cell_timeout: float | None,
    tqdm: Any,
) -> list[dict[str, Any]]:
    started = _now()
    if resume:
        rundir.remove_torn_writes(out)
    else:
        rundir.clear_outputs(out)
    specs = [
        CellSpec(
            sc,
            v,
            extra.get(v, {}),
            metrics,
            version,
            code.id,
            default_cell_timeout(sc) if cell_timeout is None else cell_timeout,
        )
        for sc in scs
        for v in names
    ]
    records: dict[str, dict[str, Any]] = {}
    invalid: dict[str, str] = {}
    if resume:
        stored = st.read_json(out / st.CODE_FILE)
        old_code = provenance.CodeState.from_dict(stored) if stored else None
        for spec in specs:
            rec = _load_record(out, spec, old_code, code, invalid)
            if rec is not None:
                records[spec.key] = rec
    for key, problem in invalid.items():
        print(f"dmpbench: cell {key} is invalid ({problem}): recomputing it", file=sys.stderr)
    rundir.write_marker(out)
    st.write_json(out / st.CODE_FILE, code.to_dict())
    todo = [s for s in specs if s.key not in records]
    if isinstance(executor, LocalExecutor):
        workers = executor.workers_for(len(todo))
        if executor.jobs > 1 and workers < executor.jobs:
            print(
                f"dmpbench: --jobs {executor.jobs} capped to {workers} worker process(es) "
                f"({len(todo)} cells to compute, {os.cpu_count() or 1} CPUs)",
                file=sys.stderr,
            )
    bar = tqdm(
        total=len(specs),
        initial=len(records),
        desc="dmpbench cells",
        unit="cell",
        file=sys.stderr,
        disable=not progress,
    )
    computed: list[str] = []
    try:
        for result in executor.map_unordered(partial(compute_cell, evaluate=evaluate), todo):
            rec = result.record
            st.write_cell(out, rec, result.rows, result.trajectory, result.step_times)
            key = st.cell_key(rec["scenario"], rec["variant"])
            rec, problem = st.read_cell(out, key)  # the record as stored (with its checks)
            if rec is None:
                raise RuntimeError(f"cell {key} did not read back after writing: {problem}")
            records[key] = rec
            computed.append(key)
            bar.set_postfix_str(key, refresh=False)
            bar.update(1)
    finally:
        bar.close()
    ordered = [records[s.key] for s in specs]
    st.assemble_results(out, [s.key for s in specs])
    runs = st.previous_runs(out) if resume else []
    runs.append(
        {
            "started": started,
            "finished": _now(),
            **executor.describe(),
            "resume": resume,
            "computed_cells": list(computed),
            **({"invalid_cells": dict(invalid)} if invalid else {}),
        }
    )
    st.write_meta(
        out,
        code=provenance.code_version(code),
        packages=provenance.package_versions(),
        machine=provenance.machine_info(),
        runs=runs,
        scenarios=scs,
        variants={
            v: {
                "label": variants.get(v).label,
                "capabilities": sorted(variants.get(v).capabilities),
            }
            for v in names
        },
        records=ordered,
    )
    return ordered
