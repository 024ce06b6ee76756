"""The run directory: its files, how they are written and read, the NaN rule, the fingerprint.

Everything that touches a run directory goes through this module: the sweep
writes cells with :func:`write_cell` and the directory's summary files with
:func:`assemble_results` / :func:`write_meta`; reports, comparisons and figures
read it with :func:`read_results` or, as typed objects,
:func:`dmpbench.scenarios.run.open_run`.  The format is documented in ``docs/run-directory.md``.

NaN rule (one for every reader and writer)
    A metric value that is undefined (not applicable, cell not run) is written
    as the literal :data:`NAN_TEXT` ``NaN`` with a note saying why.  On
    reading, only the ``value`` column can be NaN: the texts of
    :data:`NA_TEXTS` (``NaN``, ``nan``, the empty string, ``n/a``) read as NaN,
    anything else must parse as a float (``inf`` does); other columns are
    text as written, and an empty or missing ``note`` is ``""``, never NaN.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..variants import Trajectory
from .scenario import Scenario
from .serial import jsonable, scenario_to_dict

RESULT_COLUMNS = ("scenario", "variant", "metric", "value", "note")
CELLS_DIR = "cells"
TRAJECTORIES_DIR = "trajectories"
STEP_TIMES_DIR = "step_times"
RESULTS_FILE = "results.csv"
META_FILE = "meta.json"
#: The code state of the sweep that last started in the directory (written first).
CODE_FILE = "code.json"
#: How a NaN value is written in ``results.csv``.
NAN_TEXT = "NaN"
#: Texts of the ``value`` column read as NaN.
NA_TEXTS = frozenset({"NaN", "nan", "", "n/a"})
#: Note given to a NaN metric value that came without one.
NAN_NOTE = "metric value is NaN (undefined for this run)"


# --------------------------------------------------------------------------- #
# names, fingerprint, atomic writes
# --------------------------------------------------------------------------- #
def cell_key(scenario: str, variant: str) -> str:
    """File stem of a cell: ``<scenario>__<variant>``."""
    return f"{scenario}__{variant}"


def fingerprint(
    scenario: Scenario,
    variant: str,
    extra: Mapping[str, Any],
    metrics: Sequence[str] | None,
    version: str,
    code: str | None,
) -> str:
    """Hash of everything a cell's files depend on.

    Parameters
    ----------
    scenario, variant, extra
        The cell's definition: scenario, variant name, extra constructor keywords.
    metrics : sequence of str or None
        The run's metric list.
    version : str
        The dmpbench package version.
    code : str or None
        :attr:`~dmpbench.scenarios.provenance.CodeState.id` of the computing sources.

    Returns
    -------
    str
        16 hex digits.
    """
    blob = json.dumps(
        [
            scenario_to_dict(scenario),
            variant,
            jsonable(extra),
            None if metrics is None else list(metrics),
            version,
            code,
        ],
        sort_keys=True,
        default=repr,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Write ``path`` through ``write(tmp)`` on a temporary name, then :func:`os.replace` it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(path: Path, text: str) -> None:
    """Atomically write ``text`` to ``path``."""
    atomic_write(path, lambda p: p.write_text(text))


def _save_npy(path: Path, arr: np.ndarray) -> None:
    with path.open("wb") as fh:  # a file object: np.save must not append ".npy"
        np.save(fh, arr)


# --------------------------------------------------------------------------- #
# results.csv and the NaN rule
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class ResultRow:
    """One row of ``results.csv``."""

    scenario: str
    variant: str
    metric: str
    value: float
    note: str = ""


def format_value(value: float) -> str:
    """A value as written: :data:`NAN_TEXT` for NaN, else the shortest exact ``repr``."""
    v = float(value)
    return NAN_TEXT if math.isnan(v) else repr(v)


def parse_value(text: str) -> float:
    """A ``value`` field as read (:data:`NA_TEXTS` are NaN).

    Raises
    ------
    ValueError
        If ``text`` is neither a float nor one of :data:`NA_TEXTS`.
    """
    s = str(text).strip()
    return math.nan if s in NA_TEXTS else float(s)


def _csv_field(value: Any) -> str:
    s = str(value)
    if any(c in s for c in ',"\n\r'):
        s = '"' + s.replace('"', '""') + '"'
    return s


def rows_to_csv(rows: Iterable[Sequence[Any]]) -> str:
    """``results.csv`` text of ``(scenario, variant, metric, value, note)`` rows, header first."""
    lines = [",".join(RESULT_COLUMNS)]
    for scenario, variant, metric, value, note in rows:
        fields = (scenario, variant, metric, format_value(value), note)
        lines.append(",".join(_csv_field(x) for x in fields))
    return "\n".join(lines) + "\n"


def read_results_file(path: str | Path) -> pd.DataFrame:
    """Read a results CSV with the NaN rule (``value`` float, other columns text).

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If a key column is missing or a value is not a number.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: not a dmpbench results directory")
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    missing = [c for c in RESULT_COLUMNS[:4] if c not in df.columns]
    if missing:
        raise ValueError(f"{path} lacks the columns {missing}")
    if "note" not in df.columns:
        df["note"] = ""
    text = df["value"].str.strip()
    try:
        df["value"] = pd.to_numeric(text.where(~text.isin(NA_TEXTS)), errors="raise")
    except (ValueError, TypeError):
        bad = next(t for t in text if t not in NA_TEXTS and not _is_float(t))
        raise ValueError(f"{path}: value {bad!r} is not a number (NaN is written NaN)") from None
    df["value"] = df["value"].astype(float)
    return df


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_results(run_dir: str | Path) -> pd.DataFrame:
    """``results.csv`` of run directory ``run_dir`` as a DataFrame (see the NaN rule)."""
    return read_results_file(Path(run_dir) / RESULTS_FILE)


# --------------------------------------------------------------------------- #
# trajectories
# --------------------------------------------------------------------------- #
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
    atomic_write(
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


def trajectory_path(out: Path, scenario: str, variant: str) -> Path:
    """``trajectories/<scenario>/<variant>.csv``."""
    return Path(out) / TRAJECTORIES_DIR / scenario / f"{variant}.csv"


def step_times_path(out: Path, scenario: str, variant: str) -> Path:
    """``step_times/<scenario>/<variant>.npy``."""
    return Path(out) / STEP_TIMES_DIR / scenario / f"{variant}.npy"


# --------------------------------------------------------------------------- #
# cells
# --------------------------------------------------------------------------- #
def write_cell(
    out: Path,
    record: Mapping[str, Any],
    rows: Sequence[tuple[str, float, str]],
    trajectory: Trajectory | None,
    step_times: np.ndarray,
) -> None:
    """Write a finished cell's files; the metric rows ``cells/<key>.csv`` last (they mark it done).

    Parameters
    ----------
    out : path
        The run directory.
    record : mapping
        The JSON record (``scenario`` and ``variant`` name the cell).
    rows : sequence of (metric, value, note)
    trajectory : Trajectory or None
        Written with ``step_times``; None removes stale trajectory/step-time files.
    step_times : numpy.ndarray
    """
    sc, v = str(record["scenario"]), str(record["variant"])
    traj_path, times_path = trajectory_path(out, sc, v), step_times_path(out, sc, v)
    if trajectory is not None:
        write_trajectory(traj_path, trajectory)
        atomic_write(times_path, lambda p: _save_npy(p, step_times))
    else:
        for stale in (traj_path, times_path):
            stale.unlink(missing_ok=True)
    key = cell_key(sc, v)
    write_text(Path(out) / CELLS_DIR / f"{key}.json", json.dumps(dict(record), indent=1))
    write_text(Path(out) / CELLS_DIR / f"{key}.csv", rows_to_csv((sc, v, *r) for r in rows))


def read_record(out: str | Path, key: str) -> dict[str, Any] | None:
    """The JSON record of a *finished* cell ``key`` (its ``.csv`` exists), else None."""
    cells = Path(out) / CELLS_DIR
    rec_path = cells / f"{key}.json"
    if not (cells / f"{key}.csv").exists() or not rec_path.exists():
        return None
    try:
        return dict(json.loads(rec_path.read_text()))
    except (OSError, json.JSONDecodeError):
        return None


def assemble_results(out: Path, keys: Sequence[str]) -> None:
    """Write ``results.csv``: the cells' metric rows in the order of ``keys``."""
    parts = []
    for key in keys:
        text = (Path(out) / CELLS_DIR / f"{key}.csv").read_text()
        parts.append(text.split("\n", 1)[1])
    write_text(Path(out) / RESULTS_FILE, ",".join(RESULT_COLUMNS) + "\n" + "".join(parts))


def clear_outputs(out: Path) -> None:
    """Remove the cell, trajectory, step-time, results, meta and code files of an earlier sweep."""
    for sub in (CELLS_DIR, TRAJECTORIES_DIR, STEP_TIMES_DIR):
        d = Path(out) / sub
        if not d.is_dir():
            continue
        for f in sorted(d.rglob("*"), reverse=True):
            if f.is_file() and f.suffix in (".csv", ".json", ".npy", ".tmp"):
                f.unlink()
            elif f.is_dir() and not any(f.iterdir()):
                f.rmdir()
    for name in (RESULTS_FILE, META_FILE, CODE_FILE):
        (Path(out) / name).unlink(missing_ok=True)


def remove_torn_writes(out: Path) -> None:
    """Delete temporary files a killed sweep left behind (see :func:`atomic_write`)."""
    out = Path(out)
    candidates = [*out.glob(".*.tmp")]
    for sub in (CELLS_DIR, TRAJECTORIES_DIR, STEP_TIMES_DIR):
        if (out / sub).is_dir():
            candidates += (out / sub).rglob(".*.tmp")
    for f in candidates:
        if f.is_file():
            f.unlink()


# --------------------------------------------------------------------------- #
# meta.json and code.json
# --------------------------------------------------------------------------- #
def write_json(path: Path, data: Mapping[str, Any]) -> None:
    """Atomically write ``data`` as indented JSON."""
    write_text(path, json.dumps(dict(data), indent=1))


def read_json(path: Path) -> dict[str, Any] | None:
    """A JSON file as a dict, or None if it is absent or unreadable."""
    try:
        return dict(json.loads(Path(path).read_text()))
    except (OSError, json.JSONDecodeError, TypeError, ValueError):
        return None


#: Per-cell keys copied from the records into ``meta.json``.
META_CELL_KEYS = ("scenario", "variant", "status", "note", "params", "n_states", "cell_wall_time")
LAYOUT = {
    "results": RESULTS_FILE,
    "trajectories": f"{TRAJECTORIES_DIR}/<scenario>/<variant>.csv (t, y_i, dy_i, ddy_i, s)",
    "step_times": f"{STEP_TIMES_DIR}/<scenario>/<variant>.npy (seconds per step)",
    "cells": f"{CELLS_DIR}/<scenario>__<variant>.json|.csv",
    "code": f"{CODE_FILE} (source file hashes of the code computing the cells)",
}


def write_meta(
    out: Path,
    *,
    code: Mapping[str, Any],
    packages: Mapping[str, str],
    machine: Mapping[str, Any],
    runs: Sequence[Mapping[str, Any]],
    scenarios: Sequence[Scenario],
    variants: Mapping[str, Mapping[str, Any]],
    records: Sequence[Mapping[str, Any]],
) -> None:
    """Write ``meta.json`` (provenance, run records, scenario definitions, per-cell status)."""
    meta = {
        "code": dict(code),
        "packages": dict(packages),
        "machine": dict(machine),
        "started": runs[0]["started"],
        "finished": runs[-1]["finished"],
        "runs": [dict(r) for r in runs],
        "scenarios": {sc.name: scenario_to_dict(sc) for sc in scenarios},
        "variants": {k: dict(v) for k, v in variants.items()},
        "cells": {
            cell_key(r["scenario"], r["variant"]): {k: r[k] for k in META_CELL_KEYS}
            for r in records
        },
        "layout": LAYOUT,
    }
    write_json(Path(out) / META_FILE, meta)


def previous_runs(out: Path) -> list[dict[str, Any]]:
    """The ``runs`` list of an existing ``meta.json`` (empty when there is none)."""
    meta = read_json(Path(out) / META_FILE)
    return list(meta.get("runs", [])) if meta else []
