"""The run directory: its files, how they are written and read, the NaN rule, the fingerprint.

Everything that touches a run directory goes through this module: the sweep
writes cells with :func:`write_cell` and the directory's summary files with
:func:`assemble_results` / :func:`write_meta`; reports, comparisons and figures
read it with :func:`read_results` or, as typed objects,
:func:`dmpbench.engine.results.open_run`; who may write or clear a directory is
:mod:`dmpbench.engine.ownership`.  The format is documented in ``docs/run-directory.md``.

NaN rule (one for every reader and writer)
    A metric value that does not exist is written as the literal
    :data:`NAN_TEXT` ``NaN``, its ``state`` column names why
    (:data:`MISSING_STATES`): ``n/a`` (does not apply to this variant or
    scenario), ``not reached`` (the motion never reached what the metric
    measures), ``failed`` or ``timed out`` (the cell did not run to its end) or
    ``undefined`` (the metric gave NaN without saying why), and its note says
    why.  On reading, only the ``value`` column can be NaN: the texts of
    :data:`NA_TEXTS` read as NaN, anything else must parse as a float (``inf``
    does); a file without the ``state`` column (written before the states)
    gets one by :func:`missing_state`; other columns are text as written, and
    an empty or missing ``note`` is ``""``, never NaN.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..scenarios.scenario import Scenario
from ..variants import Trajectory
from .serial import jsonable, scenario_to_dict

#: Columns of ``results.csv``: ``state`` names why a value is missing (``""`` for a number).
RESULT_COLUMNS = ("scenario", "variant", "metric", "value", "note", "state")
#: The columns of run directories written before the states (still read).
LEGACY_RESULT_COLUMNS = RESULT_COLUMNS[:5]
CELLS_DIR = "cells"
TRAJECTORIES_DIR = "trajectories"
STEP_TIMES_DIR = "step_times"
RESULTS_FILE = "results.csv"
META_FILE = "meta.json"
#: The code state of the sweep that last started in the directory (written first).
CODE_FILE = "code.json"
#: The marker file: its presence makes a directory a dmpbench run directory.
MARKER_FILE = ".dmpbench-run"
#: The lock file (``fcntl.flock``) held by the sweep writing the directory.
LOCK_FILE = ".dmpbench-lock"
#: The manifest: every cell file a sweep wrote, listed before it is written; ``--overwrite``
#: deletes these files and no others (:mod:`dmpbench.engine.ownership`).
MANIFEST_FILE = ".dmpbench-manifest"
#: Version of the cell file format (``schema`` of every cell record); 3: the record is
#: checksummed (``checks.record_sha256``).
CELL_SCHEMA = 3
#: State of a value that does not apply to the variant or the scenario.
NOT_APPLICABLE = "n/a"
#: State of a value the motion never got to (the goal was never reached and held).
NOT_REACHED = "not reached"
#: State of every value of a cell that failed (an error, a non-finite state).
FAILED = "failed"
#: State of every value of a cell stopped at its time limit.
TIMED_OUT = "timed out"
#: State of a NaN value a metric returned without saying why.
UNDEFINED = "undefined"
#: Why a metric value is missing: written in its ``value`` field, with the reason as note.
MISSING_STATES = (NOT_APPLICABLE, NOT_REACHED, FAILED, TIMED_OUT, UNDEFINED)
#: The state of every value of a cell that did not run, by the cell's status.
CELL_STATES = {"not_applicable": NOT_APPLICABLE, "failed": FAILED, "timed_out": TIMED_OUT}
#: How a NaN value was written before the states (still read: old run directories).
NAN_TEXT = "NaN"
#: Texts of the ``value`` column read as NaN.
NA_TEXTS = frozenset({"NaN", "nan", "", "n/a"})
#: Note given to a NaN metric value that came without one (state :data:`UNDEFINED`).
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
        :attr:`~dmpbench.engine.provenance.CodeState.id` of the computing sources.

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


def atomic_write(path: Path, write: Callable[[Path], object]) -> None:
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
    """One row of ``results.csv``; ``state`` is ``""`` for a number, else why it is missing."""

    scenario: str
    variant: str
    metric: str
    value: float
    note: str = ""
    state: str = ""


def format_value(value: float | str) -> tuple[str, str]:
    """``(value, state)`` fields of a value as written.

    A number is its shortest exact ``repr`` with state ``""``; a missing
    value is :data:`NAN_TEXT` with its state: ``value`` itself when it is a
    state name (:data:`MISSING_STATES`), :data:`UNDEFINED` for a NaN number.

    Raises
    ------
    ValueError
        If ``value`` is a string that is not a state name.
    """
    if isinstance(value, str):
        if value not in MISSING_STATES:
            states = ", ".join(MISSING_STATES)
            raise ValueError(f"a missing value's state must be one of {states}, got {value!r}")
        return NAN_TEXT, value
    v = float(value)
    return (NAN_TEXT, UNDEFINED) if math.isnan(v) else (repr(v), "")


def parse_value(text: str) -> float:
    """A ``value`` field as read (:data:`NA_TEXTS` are NaN).

    Raises
    ------
    ValueError
        If ``text`` is neither a float nor one of :data:`NA_TEXTS`.
    """
    s = str(text).strip()
    return math.nan if s in NA_TEXTS else float(s)


def missing_state(text: str, note: str = "") -> str:
    """The state of a ``value`` field of a file without ``state`` (written before the states).

    ``""`` for a number; a missing value is :data:`UNDEFINED` when its note is
    :data:`NAN_NOTE`, else :data:`NOT_APPLICABLE`, which is how such
    directories always rendered it (they did not record the difference).
    """
    if str(text).strip() not in NA_TEXTS:
        return ""
    return UNDEFINED if note == NAN_NOTE else NOT_APPLICABLE


def csv_field(value: Any) -> str:
    """``value`` as one ``results.csv`` field: quoted (RFC 4180) when it holds ``,"`` or a line
    break."""
    s = str(value)
    if any(c in s for c in ',"\n\r'):
        s = '"' + s.replace('"', '""') + '"'
    return s


def rows_to_csv(rows: Iterable[Sequence[Any]]) -> str:
    """``results.csv`` text of ``(scenario, variant, metric, value, note)`` rows, header first.

    ``value`` is a number or the state of a missing value (:func:`format_value`).
    """
    lines = [",".join(RESULT_COLUMNS)]
    for scenario, variant, metric, value, note in rows:
        text, state = format_value(value)
        fields = (scenario, variant, metric, text, note, state)
        lines.append(",".join(csv_field(x) for x in fields))
    return "\n".join(lines) + "\n"


def read_results_file(path: str | Path) -> pd.DataFrame:
    """Read a results CSV with the NaN rule (``value`` float, other columns text).

    The frame has the file's columns, ``state`` included: ``""`` where
    ``value`` is a number, the missing value's state otherwise (a file
    without the column gets it from :func:`missing_state`).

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
    if "state" not in df.columns:  # written before the states
        df["state"] = [missing_state(t, n) for t, n in zip(text, df["note"], strict=True)]
    bad_state = set(df["state"]) - {"", *MISSING_STATES}
    if bad_state:
        states = ", ".join(MISSING_STATES)
        raise ValueError(f"{path}: state {sorted(bad_state)[0]!r} is not one of {states}")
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
def trajectory_columns(n_dof: int, n_rates: int | None = None) -> list[str]:
    """Trajectory CSV columns: ``t, y_i.., dy_i.., ddy_i..`` (the contract), then ``s``.

    ``n_rates`` columns of ``dy`` and ``ddy`` (default ``n_dof``; 6 for a pose, whose
    rates are ``[ṗ, ω]``, docs/method-pose.md §3).
    """
    rates = n_dof if n_rates is None else n_rates
    cols = ["t", *(f"y_{i}" for i in range(n_dof))]
    for prefix in ("dy", "ddy"):
        cols += [f"{prefix}_{i}" for i in range(rates)]
    return [*cols, "s"]


def write_trajectory(path: Path, traj: Trajectory) -> None:
    """Write ``traj`` as a trajectory CSV (full double precision)."""
    data = np.column_stack([traj.t, traj.y, traj.dy, traj.ddy, traj.s])
    header = ",".join(trajectory_columns(traj.n_dof, traj.dy.shape[1]))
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
    rates = sum(1 for h in header if h.startswith("dy_")) or n
    missing = [c for c in trajectory_columns(n, rates) if c not in index]
    if missing:
        raise ValueError(f"{path}: trajectory CSV lacks the columns {missing}")

    def cols(prefix: str) -> np.ndarray:
        width = n if prefix == "y" else rates
        return data[:, [index[f"{prefix}_{i}"] for i in range(width)]]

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
def count_csv_rows(text: str) -> int:
    """Data rows of a CSV text (its header excluded); quoted fields may hold newlines."""
    return max(sum(1 for _ in csv.reader(io.StringIO(text))) - 1, 0)


def sha256_text(text: str) -> str:
    """SHA-256 hex digest of ``text`` (UTF-8)."""
    return hashlib.sha256(text.encode()).hexdigest()


def sha256_file(path: Path) -> str:
    """SHA-256 hex digest of the bytes of ``path``."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def cell_files(out: Path, scenario: str, variant: str) -> list[Path]:
    """Every file :func:`write_cell` may write for a cell (record, rows, trajectory, step times)."""
    key = cell_key(scenario, variant)
    cells = Path(out) / CELLS_DIR
    return [
        cells / f"{key}.json",
        cells / f"{key}.csv",
        trajectory_path(out, scenario, variant),
        step_times_path(out, scenario, variant),
    ]


def record_sha256(record: Mapping[str, Any]) -> str:
    """SHA-256 of a cell record's content, its own ``checks.record_sha256`` left out.

    The record is hashed as canonical JSON (sorted keys, no spaces) of what
    it reads back as, so the digest does not depend on the file's layout and
    is the same when written and when read.
    """
    doc = json.loads(json.dumps(dict(record)))
    checks = doc.get("checks")
    if isinstance(checks, dict):
        checks.pop("record_sha256", None)
    return sha256_text(json.dumps(doc, sort_keys=True, separators=(",", ":")))


def write_cell(
    out: Path,
    record: Mapping[str, Any],
    rows: Sequence[tuple[str, float | str, str]],
    trajectory: Trajectory | None,
    step_times: np.ndarray,
) -> None:
    """Write a finished cell's files; the metric rows ``cells/<key>.csv`` last (they mark it done).

    The record written gets ``schema`` (:data:`CELL_SCHEMA`) and ``checks``:
    the row count and SHA-256 of the ``.csv``, the SHA-256 of the trajectory
    and step-time files and of the record itself (:func:`record_sha256`), so
    that :func:`read_cell` can validate every file of the cell, every field
    of the record included.

    Parameters
    ----------
    out : path
        The run directory.
    record : mapping
        The JSON record (``scenario`` and ``variant`` name the cell).
    rows : sequence of (metric, value, note)
        ``value`` a number or the state of a missing value (:func:`format_value`).
    trajectory : Trajectory or None
        Written with ``step_times``; None removes stale trajectory/step-time files.
    step_times : numpy.ndarray
    """
    sc, v = str(record["scenario"]), str(record["variant"])
    traj_path, times_path = trajectory_path(out, sc, v), step_times_path(out, sc, v)
    csv_text = rows_to_csv((sc, v, *r) for r in rows)
    checks: dict[str, Any] = {"rows": len(rows), "rows_sha256": sha256_text(csv_text)}
    if trajectory is not None:
        write_trajectory(traj_path, trajectory)
        atomic_write(times_path, lambda p: _save_npy(p, step_times))
        checks["trajectory_sha256"] = sha256_file(traj_path)
        checks["step_times_sha256"] = sha256_file(times_path)
    else:
        for stale in (traj_path, times_path):
            stale.unlink(missing_ok=True)
    key = cell_key(sc, v)
    full = {**dict(record), "schema": CELL_SCHEMA, "checks": checks}
    checks["record_sha256"] = record_sha256(full)
    write_text(Path(out) / CELLS_DIR / f"{key}.json", json.dumps(full, indent=1))
    write_text(Path(out) / CELLS_DIR / f"{key}.csv", csv_text)


def read_record(out: str | Path, key: str) -> dict[str, Any] | None:
    """The JSON record of a *finished*, valid cell ``key``, else None (see :func:`read_cell`)."""
    record, _problem = read_cell(out, key)
    return record


def read_cell(out: str | Path, key: str) -> tuple[dict[str, Any] | None, str]:
    """Read and validate the files of cell ``key``.

    Returns
    -------
    (dict or None, str)
        ``(record, "")`` for a finished cell whose files all match the
        record's ``checks``; ``(None, "")`` when the cell is not finished (no
        ``.csv`` or no ``.json``); ``(None, problem)`` when a file is invalid
        (unreadable or cut JSON, a record that is not an object, another
        schema, another cell, an edited field of the record, a row count or
        checksum that does not match, a missing or altered trajectory or
        step-time file).  ``problem`` names the file by its path in ``out``
        (``cells/<key>.json``).

    Notes
    -----
    This is the one validation of a cell: ``--resume`` uses it to decide
    what it keeps, and :func:`dmpbench.engine.integrity.check_run` (what
    ``dmpbench report`` and ``dmpbench compare`` read) to refuse a damaged run.
    """
    cells = Path(out) / CELLS_DIR
    rec_path, csv_path = cells / f"{key}.json", cells / f"{key}.csv"
    rec_name, csv_name = f"{CELLS_DIR}/{key}.json", f"{CELLS_DIR}/{key}.csv"
    if not csv_path.exists() or not rec_path.exists():
        return None, ""
    try:
        record = json.loads(rec_path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        return None, f"{rec_name} is not readable JSON ({exc})"
    if not isinstance(record, dict):
        return None, f"{rec_name} holds a {type(record).__name__}, not a cell record"
    if record.get("schema") != CELL_SCHEMA:
        return None, f"{rec_name} has schema {record.get('schema')!r}, not {CELL_SCHEMA}"
    checks = record.get("checks")
    sc, v = record.get("scenario"), record.get("variant")
    if not isinstance(sc, str) or not isinstance(v, str) or cell_key(sc, v) != key:
        return None, f"{rec_name} names another cell ({sc!r}, {v!r})"
    if not isinstance(checks, dict) or "status" not in record:
        return None, f"{rec_name} lacks its status or checks"
    if checks.get("record_sha256") != record_sha256(record):
        return None, f"{rec_name} does not match its checksum (a field of the record was edited)"
    try:
        text = csv_path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"{csv_name} is not readable ({exc})"
    if sha256_text(text) != checks.get("rows_sha256"):
        return None, f"{csv_name} does not match its checksum (cut or edited)"
    if count_csv_rows(text) != checks.get("rows"):
        return None, f"{csv_name} has another row count than its record"
    for name, path in (
        ("trajectory_sha256", trajectory_path(Path(out), sc, v)),
        ("step_times_sha256", step_times_path(Path(out), sc, v)),
    ):
        want = checks.get(name)
        if want is None:
            continue
        try:
            ok = sha256_file(path) == want
        except OSError:
            return None, f"{path.relative_to(out)} is missing"
        if not ok:
            return None, f"{path.relative_to(out)} does not match its checksum (cut or edited)"
    return record, ""


def assemble_results(out: Path, keys: Sequence[str]) -> None:
    """Write ``results.csv``: the cells' metric rows in the order of ``keys``.

    The header is the cells' (:data:`RESULT_COLUMNS`, or :data:`LEGACY_RESULT_COLUMNS` for
    the cells of an older run directory).
    """
    parts = []
    header = ",".join(RESULT_COLUMNS) + "\n"
    for i, key in enumerate(keys):
        text = (Path(out) / CELLS_DIR / f"{key}.csv").read_text()
        first, rest = text.split("\n", 1)
        header = first + "\n" if i == 0 else header
        parts.append(rest)
    write_text(Path(out) / RESULTS_FILE, header + "".join(parts))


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
    started: str | None = None,
) -> None:
    """Write ``meta.json`` (provenance, run history, scenario definitions, per-cell status).

    ``started`` is when the cells began (default: the first run's start);
    ``finished`` is the last run's end (null while it runs).
    """
    meta = {
        "code": dict(code),
        "packages": dict(packages),
        "machine": dict(machine),
        "started": started if started is not None else runs[0]["started"],
        "finished": runs[-1]["finished"],
        "runs": [dict(r) for r in runs],
        "scenarios": {sc.name: scenario_to_dict(sc) for sc in scenarios},
        "variants": {k: dict(v) for k, v in variants.items()},
        "cells": {
            cell_key(r["scenario"], r["variant"]): {
                **{k: r[k] for k in META_CELL_KEYS},
                "rows": (r.get("checks") or {}).get("rows"),
            }
            for r in records
        },
        "layout": LAYOUT,
    }
    write_json(Path(out) / META_FILE, meta)
