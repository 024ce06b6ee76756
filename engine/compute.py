"""One cell of a sweep, computed without touching the disk: a CellSpec to a CellOutput.

:func:`compute_cell` runs a cell (:func:`dmpbench.engine.cell.run_cell`)
under its time limit and evaluates it into the record, metric rows,
trajectory and step times that :mod:`dmpbench.engine.store` writes; it
runs on any worker (a local process, a Dask worker).
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
import os
import time
import warnings
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .. import watchdog
from ..plugins import PLUGIN_FILES_ENV, load_plugin_file
from ..scenarios.scenario import CellResult, Scenario
from ..variants import Trajectory
from . import provenance
from . import store as st
from .cell import run_cell
from .serial import jsonable

#: ``evaluate(cell) -> [(metric, value, note), ...]``, injected by the caller.
Evaluator = Callable[[CellResult], list[tuple[str, float | str, str]]]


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
    #: :attr:`~dmpbench.engine.provenance.CodeState.id` of the sources computing it.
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
        """:func:`dmpbench.engine.store.fingerprint` of the cell."""
        return st.fingerprint(
            self.scenario, self.variant, self.extra_params, self.metrics, self.version, self.code
        )


def _plugin_files() -> tuple[str, ...]:
    return tuple(f for f in os.environ.get(PLUGIN_FILES_ENV, "").split(os.pathsep) if f)


@dataclasses.dataclass
class CellOutput:
    """Everything a finished cell produced, computed without touching the disk."""

    record: dict[str, Any]
    rows: list[tuple[str, float | str, str]]
    trajectory: Trajectory | None
    step_times: np.ndarray
    #: The cell's files as bytes (:func:`encode_output`), when the worker encoded them; a
    #: worker then sends only ``record`` and these (``rows`` empty, no trajectory).
    files: st.CellFiles | None = None


def encode_output(out: CellOutput, run: str) -> st.CellFiles:
    """The files of ``out`` as the sweep with run-history id ``run`` stores them.

    The record gets ``run`` (docs/run-directory.md §1.2); see
    :func:`dmpbench.engine.store.encode_cell`.  Pure, so a worker can encode
    the cell it computed and leave the process driving the sweep only the writing.
    """
    record = {**out.record, "run": run}
    return st.encode_cell(record, out.rows, out.trajectory, out.step_times)


def now() -> str:
    """The current UTC time, ISO 8601 to the second."""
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


def timed_out_result(spec: CellSpec, note: str) -> CellResult:
    """The result of a cell stopped at its time limit (status ``timed_out``, ``info.timeout``)."""
    params = spec.scenario.params_for(spec.variant)
    params.update(spec.extra_params)
    return CellResult(
        spec.scenario,
        spec.variant,
        None,  # type: ignore[arg-type]
        None,
        np.empty(0),
        params=params,
        status="timed_out",
        note=note,
        info={"timeout": spec.timeout},
    )


def run_limited(spec: CellSpec) -> tuple[CellResult, float]:
    """``run_cell`` under a ``SIGALRM`` watchdog of ``spec.timeout`` seconds; also the wall time.

    Where the limit cannot be enforced (a thread other than the main one, as
    on Dask workers) the cell runs without it and a ``RuntimeWarning`` says so.
    """
    limit = spec.timeout
    t0 = time.perf_counter()
    if limit is not None and not watchdog.can_limit():
        # e.g. a dask worker thread: SIGALRM only reaches the main thread
        warnings.warn(
            f"cell {spec.key}: the {limit:g} s time limit is not enforced outside the "
            "main thread (SIGALRM watchdog)",
            RuntimeWarning,
            stacklevel=2,
        )
    try:
        cell = watchdog.call_with_time_limit(
            lambda: run_cell(spec.scenario, spec.variant, spec.extra_params), limit
        )
    except watchdog.TimeLimitExceeded:
        cell = timed_out_result(
            spec,
            f"timed out: stopped after the cell time limit of {limit:g} s (--cell-timeout)",
        )
    return cell, time.perf_counter() - t0


def _stored(
    metric: str, value: float | str, note: str, status: str
) -> tuple[str, float | str, str]:
    """A metric row as stored: a missing value as its state, always with a note.

    ``value`` is a number or a state (:data:`~dmpbench.engine.store.MISSING_STATES`).
    A NaN number is the state of a cell that did not run (``status``,
    :data:`~dmpbench.engine.store.CELL_STATES`), else
    :data:`~dmpbench.engine.store.UNDEFINED` with
    :data:`~dmpbench.engine.store.NAN_NOTE` unless the evaluator gave a note.
    """
    if isinstance(value, str):
        st.format_value(value)  # a state name, or ValueError
        return metric, value, note or f"value {value}"
    v = float(value)
    if math.isnan(v):
        state = st.CELL_STATES.get(status, st.FAILED) if status != "ok" else st.UNDEFINED
        return metric, state, note or (st.NAN_NOTE if state == st.UNDEFINED else status)
    return metric, v, note


def output_of(
    spec: CellSpec, cell: CellResult, wall: float, evaluate: Evaluator | None
) -> CellOutput:
    """Evaluate ``cell`` and build its record: the :class:`CellOutput` the sweep stores."""
    rows = [
        _stored(m, val, note, cell.status)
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
        "finished": now(),
        "info": jsonable(cell.info),
    }
    return CellOutput(record, rows, cell.trajectory, cell.step_times)


def compute_cell(spec: CellSpec, evaluate: Evaluator | None = None) -> CellOutput:
    """Run one cell and evaluate it; pure (no files), so it runs on any worker.

    A cell running longer than ``spec.timeout`` is stopped by a ``SIGALRM``
    watchdog (in the main thread of the process running it) and comes back
    with status ``timed_out``.  Code that ignores the signal is stopped by the
    process that drives a local sweep, which kills its worker
    (:mod:`dmpbench.engine.workers`).
    """
    for path in spec.plugin_files:
        load_plugin_file(path)  # once per process; a no-op where it is loaded already
    cell, wall = run_limited(spec)
    return output_of(spec, cell, wall, evaluate)
