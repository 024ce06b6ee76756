"""A cell's files: written with their checksums, validated when read, assembled into results.csv.

A finished cell is ``cells/<key>.json`` (its record) and ``cells/<key>.csv`` (its metric
rows, written last: they mark it done), with its trajectory and step times when it ran
(``docs/run-directory.md`` §2).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...variants import Trajectory
from .files import (
    npy_bytes,
    read_text,
    sha256_bytes,
    sha256_file,
    sha256_text,
    write_bytes,
    write_text,
)
from .names import CELL_SCHEMA, CELLS_DIR, RESULTS_FILE, cell_key, step_times_path, trajectory_path
from .results_csv import RESULT_COLUMNS, rows_to_csv
from .trajectories import trajectory_text


def count_csv_rows(text: str) -> int:
    """Data rows of a CSV text (its header excluded); quoted fields may hold newlines."""
    return max(sum(1 for _ in csv.reader(io.StringIO(text))) - 1, 0)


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


@dataclass(frozen=True)
class CellFiles:
    """The files of a finished cell as bytes (:func:`encode_cell`), for :func:`store_cell`.

    Encoding touches no file, so a worker process can do it and leave the
    process that owns the run directory only the writing.
    """

    #: The cell's scenario and variant (its key and file paths).
    scenario: str
    variant: str
    #: ``cells/<key>.json``: the record with ``schema`` and ``checks``.
    record: bytes
    #: ``cells/<key>.csv``: the metric rows (written last: they mark the cell done).
    rows: bytes
    #: The trajectory CSV and step-time ``.npy``, or None (a cell that did not run).
    trajectory: bytes | None
    step_times: bytes | None

    def stored_record(self) -> dict[str, Any]:
        """The record as :func:`read_cell` reads it back from the file written (with its
        ``checks``), parsed from the bytes instead of the disk."""
        return dict(json.loads(self.record))


def encode_cell(
    record: Mapping[str, Any],
    rows: Sequence[tuple[str, float | str, str]],
    trajectory: Trajectory | None,
    step_times: np.ndarray,
) -> CellFiles:
    """The files :func:`write_cell` writes for a cell, as bytes; touches no file.

    The record gets ``schema`` (:data:`CELL_SCHEMA`) and ``checks``: the row
    count and SHA-256 of the ``.csv``, the SHA-256 of the trajectory and
    step-time files and of the record itself (:func:`record_sha256`).
    Parameters as for :func:`write_cell`.
    """
    sc, v = str(record["scenario"]), str(record["variant"])
    csv_text = rows_to_csv((sc, v, *r) for r in rows)
    checks: dict[str, Any] = {"rows": len(rows), "rows_sha256": sha256_text(csv_text)}
    traj = times = None
    if trajectory is not None:
        traj, times = trajectory_text(trajectory).encode(), npy_bytes(step_times)
        checks["trajectory_sha256"] = sha256_bytes(traj)
        checks["step_times_sha256"] = sha256_bytes(times)
    full = {**dict(record), "schema": CELL_SCHEMA, "checks": checks}
    checks["record_sha256"] = record_sha256(full)
    return CellFiles(sc, v, json.dumps(full, indent=1).encode(), csv_text.encode(), traj, times)


def store_cell(out: Path, files: CellFiles) -> None:
    """Write the files of :func:`encode_cell` into run directory ``out``, each atomically.

    The trajectory and step times first, then the record, the metric rows
    ``cells/<key>.csv`` last (they mark the cell done); a cell without a
    trajectory removes stale trajectory/step-time files.
    """
    sc, v = files.scenario, files.variant
    traj_path, times_path = trajectory_path(out, sc, v), step_times_path(out, sc, v)
    if files.trajectory is not None and files.step_times is not None:
        write_bytes(traj_path, files.trajectory)
        write_bytes(times_path, files.step_times)
    else:
        for stale in (traj_path, times_path):
            stale.unlink(missing_ok=True)
    key = cell_key(sc, v)
    write_bytes(Path(out) / CELLS_DIR / f"{key}.json", files.record)
    write_bytes(Path(out) / CELLS_DIR / f"{key}.csv", files.rows)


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
    of the record included.  The same as :func:`store_cell` of
    :func:`encode_cell`.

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
    store_cell(out, encode_cell(record, rows, trajectory, step_times))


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
        text = read_text(csv_path)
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
        text = read_text(Path(out) / CELLS_DIR / f"{key}.csv")
        first, rest = text.split("\n", 1)
        header = first + "\n" if i == 0 else header
        parts.append(rest)
    write_text(Path(out) / RESULTS_FILE, header + "".join(parts))


# --------------------------------------------------------------------------- #
