"""A run directory checked as a whole before anything reads its results.

``dmpbench report`` and ``dmpbench compare`` read a run through
:func:`check_run`, which validates it the way ``--resume`` validates the cells
it keeps, with the same function (:func:`dmpbench.engine.store.read_cell`:
schema, every field of the record, row count and checksums of every file),
and then ties the directory's summary files to those cells:

* ``meta.json`` must be readable JSON holding an object with its ``cells``,
  and each cell's entry there (``status``, ``note``, ``params``,
  ``n_states``, ``cell_wall_time``, ``rows``) must equal the cell's record;
* ``results.csv`` must be exactly the cells' metric rows, in the order of
  ``meta.json``'s cells (it is their concatenation, written by the sweep).

A file that contradicts the cells is damage, a :class:`DamagedRunError` naming
the file and what is wrong.  The one exception is a directory whose last
sweep did not finish: a cell that sweep already rewrote no longer matches the
earlier run's ``results.csv`` and ``meta.json``; it is listed in
:attr:`CheckedRun.incomplete` and its rows are left out (``dmpbench report
--allow-missing`` reports the rest).  docs/run-directory.md §4.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from . import history
from . import store as st

__all__ = ["CheckedRun", "DamagedRunError", "check_run"]


class DamagedRunError(ValueError):
    """A file of a run directory that does not match the run's own record of its cells.

    Parameters
    ----------
    path : path
        The damaged file.
    problem : str
        What is wrong with it.
    """

    def __init__(self, path: str | Path, problem: str) -> None:
        super().__init__(
            f"{path}: {problem}; the run directory is damaged and is not read "
            "(rerun the sweep with --resume: it recomputes damaged cells and rewrites "
            "results.csv and meta.json from the valid ones)"
        )
        self.path = Path(path)
        self.problem = problem


@dataclass(frozen=True)
class CheckedRun:
    """A run directory whose files match its cells (:func:`check_run`).

    Attributes
    ----------
    dir : pathlib.Path
    meta : dict
        ``meta.json``.
    records : dict of str to dict
        The validated record of every cell of ``meta.json``, in its order.
    results : pandas.DataFrame
        ``results.csv`` under the NaN rule, the rows of :attr:`incomplete` cells left out.
    incomplete : dict of str to str
        Cells the unfinished last sweep rewrote (key: why they are left out).
    """

    dir: Path
    meta: dict[str, Any]
    records: dict[str, dict[str, Any]]
    results: pd.DataFrame
    incomplete: dict[str, str] = field(default_factory=dict)


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def _read_meta(run: Path) -> dict[str, Any]:
    path = run / st.META_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: {run} is not a run directory")
    try:
        meta = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DamagedRunError(path, f"not readable JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise DamagedRunError(path, f"holds a {type(meta).__name__}, not the run's record")
    cells = meta.get("cells")
    if not isinstance(cells, dict) or not all(isinstance(c, dict) for c in cells.values()):
        raise DamagedRunError(path, "lacks its cells (an object of per-cell entries)")
    for name in ("scenarios", "variants"):
        if not isinstance(meta.get(name), dict):
            raise DamagedRunError(path, f"lacks its {name} (an object)")
    return meta


def _check_entry(key: str, entry: Mapping[str, Any], record: Mapping[str, Any]) -> str:
    """How ``meta.json``'s entry of cell ``key`` differs from its record ("" if it does not)."""
    want = {k: record.get(k) for k in st.META_CELL_KEYS}
    want["rows"] = (record.get("checks") or {}).get("rows")
    for name, value in want.items():
        if _canonical(entry.get(name)) != _canonical(value):
            return (
                f"cell {key}: {name} is {entry.get(name)!r}, but "
                f"{st.CELLS_DIR}/{key}.json records {value!r}"
            )
    extra = sorted(set(entry) - set(want))
    return f"cell {key}: unknown fields {extra}" if extra else ""


def _csv_rows(text: str) -> list[list[str]]:
    return list(csv.reader(io.StringIO(text)))


def _results_problem(
    rows: list[list[str]], cells: Mapping[str, list[list[str]]], skip: set[str]
) -> str:
    """The first difference between ``results.csv`` rows and the cells' rows ("" if none
    outside the cells in ``skip``)."""
    if not rows or tuple(rows[0]) not in (st.RESULT_COLUMNS, st.LEGACY_RESULT_COLUMNS):
        return f"its header is not {','.join(st.RESULT_COLUMNS)}"
    grouped: dict[str, list[tuple[int, list[str]]]] = {}
    for line, row in enumerate(rows[1:], start=2):
        if len(row) < 2:
            return f"line {line} has {len(row)} fields, not {len(st.RESULT_COLUMNS)} (cut?)"
        grouped.setdefault(st.cell_key(row[0], row[1]), []).append((line, row))
    for key in grouped:
        if key not in cells:
            return f"it holds rows of cell {key}, which meta.json does not record"
    for key, want in cells.items():
        if key in skip:
            continue
        have = grouped.get(key, [])
        sc, v = want[0][:2] if want else key.split("__", 1)
        for (line, got), row in zip(have, want, strict=False):  # the counts come below
            if got != row:
                where = f"line {line} ({sc}, {v}, {row[2]})"
                pairs = enumerate(zip(got, row, strict=False))
                col = next((i for i, (a, b) in pairs if a != b), None)
                if col is None:
                    return f"{where} has {len(got)} fields, not {len(row)} (cut or edited)"
                return (
                    f"{where}: {st.RESULT_COLUMNS[col]} {got[col]!r} differs from "
                    f"{row[col]!r} in {st.CELLS_DIR}/{key}.csv (cut or edited)"
                )
        if len(have) < len(want):
            return f"cell {sc} x {v}: {len(have)} of its {len(want)} metric rows are in results.csv"
        if len(have) > len(want):
            return (
                f"cell {sc} x {v}: results.csv holds {len(have)} metric rows, "
                f"{st.CELLS_DIR}/{key}.csv {len(want)} (repeated or added rows)"
            )
    return ""


def check_run(run_dir: str | Path) -> CheckedRun:
    """Read run directory ``run_dir``, refusing it if any file contradicts its cells.

    Parameters
    ----------
    run_dir : path
        A directory written by :func:`dmpbench.engine.sweep.run_sweep`.

    Returns
    -------
    CheckedRun

    Raises
    ------
    FileNotFoundError
        If ``run_dir`` has no ``meta.json`` or no ``results.csv``.
    DamagedRunError
        (a ``ValueError``) naming the first file found damaged: ``meta.json``
        unreadable or not matching a cell record, a cell file that
        ``--resume`` would not keep (:func:`dmpbench.engine.store.read_cell`),
        a recorded cell without its files, or a ``results.csv`` that is not
        the cells' rows (cut, edited, reordered, rows missing or added).
    """
    run = Path(run_dir)
    path = run / st.RESULTS_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: {run} is not a run directory")
    meta = _read_meta(run)
    entries, _ = history.read_history(meta)
    last = history.unfinished(entries)
    rewriter = None if last is None else last.get("id")
    records: dict[str, dict[str, Any]] = {}
    cell_rows: dict[str, list[list[str]]] = {}
    incomplete: dict[str, str] = {}
    if meta["cells"] and not (run / st.CELLS_DIR).is_dir():
        raise DamagedRunError(
            run / st.CELLS_DIR,
            "missing: this directory has meta.json and results.csv but no cell records, "
            "like the committed copies of a report under results/; its rows cannot be "
            "checked: compare or report a directory written by `dmpbench run` or "
            "`dmpbench reproduce` instead",
        )
    for key, entry in meta["cells"].items():
        record, problem = st.read_cell(run, key)
        if problem:
            raise DamagedRunError(run, problem)
        if record is None:
            raise DamagedRunError(
                run / st.CELLS_DIR / f"{key}.csv",
                f"missing: meta.json records cell {key} but its files are not all there",
            )
        differs = _check_entry(key, entry, record)
        if differs and rewriter is not None and record.get("run") == rewriter:
            incomplete[key] = (
                f"cell {key} was recomputed by the sweep that did not finish: "
                "results.csv and meta.json still hold its earlier values, left out"
            )
        elif differs:
            raise DamagedRunError(run / st.META_FILE, differs)
        records[key] = record
        cell_rows[key] = _csv_rows(st.read_text(run / st.CELLS_DIR / f"{key}.csv"))[1:]
    try:
        text = st.read_text(path)
    except (OSError, UnicodeDecodeError) as exc:
        raise DamagedRunError(path, f"not readable ({exc})") from None
    texts = [st.read_text(run / st.CELLS_DIR / f"{k}.csv").split("\n", 1) for k in records]
    header = texts[0][0] if texts else ",".join(st.RESULT_COLUMNS)
    expected = "".join([header + "\n"] + [t[1] for t in texts])
    if text != expected:
        problem = _results_problem(_csv_rows(text), cell_rows, set(incomplete))
        if problem or not incomplete:
            raise DamagedRunError(path, problem or "it is not the cells' rows in their order")
    df = st.read_results_file(path)
    if incomplete:
        keys = [st.cell_key(s, v) for s, v in zip(df["scenario"], df["variant"], strict=True)]
        df = df[[k not in incomplete for k in keys]].reset_index(drop=True)
    return CheckedRun(run, meta, records, df, incomplete)
