"""A run directory read into typed objects: :class:`Run`, :class:`CellRecord`, :class:`ResultRow`.

Reports and figures read runs through :func:`open_run`: the scenario
definitions come back as :class:`~dmpbench.scenarios.scenario.Scenario` objects
(with their events and stopping rule), cell records as :class:`CellRecord`,
trajectories as :class:`~dmpbench.variants.Trajectory` and ``results.csv``
under the NaN rule of :mod:`dmpbench.engine.store`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..scenarios.scenario import Scenario
from ..variants import Demo, Trajectory
from . import history as _history
from .serial import scenario_from_dict
from .store import (
    CELLS_DIR,
    META_FILE,
    RESULT_COLUMNS,
    ResultRow,
    cell_key,
    read_json,
    read_results,
    read_trajectory,
    step_times_path,
    trajectory_path,
)


@dataclass(frozen=True)
class PredictedPath:
    """A variant's predicted path around an event (``info["predicted_paths"]``)."""

    t: float
    s: float
    when: str
    path: np.ndarray


@dataclass(frozen=True)
class CellRecord:
    """``cells/<scenario>__<variant>.json``: what one cell was and produced besides metrics."""

    scenario: str
    variant: str
    status: str
    note: str = ""
    params: dict[str, Any] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    fingerprint: str | None = None
    code: str | None = None
    package_version: str | None = None
    metrics: tuple[str, ...] | None = None
    n_states: int = 0
    cell_wall_time: float = math.nan

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CellRecord:
        """The record of a cell JSON file's content."""
        metrics = data.get("metrics")
        return cls(
            scenario=str(data["scenario"]),
            variant=str(data["variant"]),
            status=str(data.get("status", "")),
            note=str(data.get("note", "")),
            params=dict(data.get("params") or {}),
            info=dict(data.get("info") or {}),
            fingerprint=data.get("fingerprint"),
            code=data.get("code"),
            package_version=data.get("package_version"),
            metrics=None if metrics is None else tuple(metrics),
            n_states=int(data.get("n_states", 0)),
            cell_wall_time=float(data.get("cell_wall_time", math.nan)),
        )

    @property
    def predicted_paths(self) -> list[PredictedPath]:
        """The predicted paths before/after events (empty for variants without them)."""
        return [
            PredictedPath(float(p["t"]), float(p["s"]), str(p["when"]), np.asarray(p["path"]))
            for p in self.info.get("predicted_paths", ())
        ]


class Run:
    """A run directory read into typed objects.

    Parameters
    ----------
    run_dir : path
        A directory written by :func:`dmpbench.engine.sweep.run_sweep`.

    Attributes
    ----------
    dir : pathlib.Path
    meta : dict
        ``meta.json`` as stored (provenance, runs, per-cell status).
    scenarios : dict of str to Scenario
        The stored scenario definitions, rebuilt, in run order.
    variants : list of str
        The run's variants, in order.
    history : list of dict
        ``meta.json``'s ``runs``: one entry per sweep into the directory,
        oldest first, each with its ``status`` (``running``, ``finished``,
        ``interrupted``, ``failed``; entries of a dmpbench before the field
        read as ``finished``); docs/run-directory.md §1.5.

    Raises
    ------
    FileNotFoundError
        If ``run_dir`` has no ``meta.json``.
    """

    def __init__(self, run_dir: str | Path) -> None:
        self.dir = Path(run_dir)
        meta_path = self.dir / META_FILE
        meta = read_json(meta_path) if meta_path.is_file() else None
        if meta is None:
            raise FileNotFoundError(f"{meta_path} not found: not a dmpbench results directory")
        self.meta: dict[str, Any] = meta
        self.scenarios: dict[str, Scenario] = {
            name: scenario_from_dict(sc) for name, sc in meta.get("scenarios", {}).items()
        }
        self.variants: list[str] = list(meta.get("variants", {}))
        entries, _problem = _history.read_history(meta)
        self.history: list[dict[str, Any]] = [
            {**e, "status": _history.status_of(e)} for e in entries
        ]
        self._results: pd.DataFrame | None = None

    @property
    def unfinished(self) -> dict[str, Any] | None:
        """The last sweep's history entry if it did not finish (killed, stopped, failed or
        still running), else None: the directory then shows the run before it."""
        return _history.unfinished(self.history)

    def has(self, scenario: str) -> bool:
        """True if ``scenario`` is part of the run."""
        return scenario in self.scenarios

    def results(self) -> pd.DataFrame:
        """``results.csv`` (read once; see the NaN rule)."""
        if self._results is None:
            self._results = read_results(self.dir)
        return self._results.copy()

    def rows(self) -> list[ResultRow]:
        """``results.csv`` as :class:`ResultRow` objects."""
        df = self.results()
        return [ResultRow(*r) for r in df.loc[:, list(RESULT_COLUMNS)].itertuples(index=False)]

    def status(self, scenario: str, variant: str) -> str | None:
        """``ok``, ``not_applicable`` or ``failed`` (None for a cell not in ``meta.json``)."""
        rec = self.meta.get("cells", {}).get(cell_key(scenario, variant))
        return None if rec is None else str(rec["status"])

    def record(self, scenario: str, variant: str) -> CellRecord | None:
        """The cell record, or None if the cell has none."""
        data = read_json(self.dir / CELLS_DIR / f"{cell_key(scenario, variant)}.json")
        return None if data is None else CellRecord.from_dict(data)

    def trajectory(self, scenario: str, variant: str) -> Trajectory | None:
        """The executed trajectory of a cell, or None if it did not run."""
        path = trajectory_path(self.dir, scenario, variant)
        return read_trajectory(path) if path.is_file() else None

    def step_times(self, scenario: str, variant: str) -> np.ndarray | None:
        """Wall time of each step [s], or None if the cell did not run."""
        path = step_times_path(self.dir, scenario, variant)
        return np.load(path) if path.is_file() else None

    def demo(self, scenario: str) -> Demo:
        """The demo of ``scenario`` (reloaded by name, as the run did)."""
        return self.scenarios[scenario].load_demo()


def open_run(run_dir: str | Path) -> Run:
    """Read run directory ``run_dir`` (:class:`Run`)."""
    return Run(run_dir)
