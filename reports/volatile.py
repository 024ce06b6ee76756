"""What changes on every run, kept apart from a report's reproducible files.

A report directory (:func:`dmpbench.reports.report.build_report`) is committed
for the paper and pose suites, so everything it holds outside
:data:`VOLATILE_DIR` must be the same bytes whenever the same code runs the
same suite on the same installation.  Two kinds of content are not:

- the rows of metrics declared ``timing`` (:func:`dmpbench.metrics.registry.is_timing`:
  per-step wall times), and the tables made of them;
- the run's circumstances in ``meta.json``: when it ran (``started``,
  ``finished``), its history (``runs``: pids, hosts, command lines), the
  machine, the git commit and its dirty flag, and each cell's wall time.

Those go to ``timings/`` in the report directory (``timings/results.csv``,
``timings/run.json``, ``timings/tables/``), which the repository's
``.gitignore`` leaves out of version control; the rest of the report holds
only what the code computes.  The code that computed it stays identified by
``meta.json``'s ``code.sources`` (the code state id, docs/run-directory.md §3).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from ..engine import store
from ..metrics.registry import is_timing

#: Subdirectory of a report holding what changes on every run (not committed).
VOLATILE_DIR = "timings"
#: The run's circumstances (the keys of ``meta.json`` left out of the report's copy).
RUN_FILE = "run.json"
#: Tables of the timing metrics, under :data:`VOLATILE_DIR`.
TABLES_DIR = "tables"
#: Top-level keys of ``meta.json`` that describe the run, not the results.
RUN_KEYS = ("started", "finished", "runs", "machine")
#: Keys of ``meta.json``'s ``code`` that name the checkout rather than the code computed.
RUN_CODE_KEYS = ("git_commit", "git_dirty", "uncommitted")
#: Keys of each ``meta.json`` cell that measure the run.
RUN_CELL_KEYS = ("cell_wall_time",)


def timing_rows(results: pd.DataFrame) -> pd.Series:
    """Boolean mask of the rows of ``results`` whose metric is declared ``timing``."""
    return results["metric"].astype(str).map(is_timing).astype(bool)


def split_results(results: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(stable, timing)``: the rows of ``results`` without and with timing metrics."""
    mask = timing_rows(results)
    return (
        results[~mask].reset_index(drop=True),
        results[mask].reset_index(drop=True),
    )


def split_results_text(text: str) -> tuple[str, str]:
    """``results.csv`` text split into (stable rows, timing rows), each with the header.

    Rows keep their exact text (values as written, quoting as the store
    writes it), so the stable part of a ``results.csv`` is a byte-exact
    subset of it.

    Raises
    ------
    ValueError
        If ``text`` has no ``metric`` column in its header.
    """
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or "metric" not in rows[0]:
        raise ValueError("results text has no header with a 'metric' column")
    col = rows[0].index("metric")
    stable, timing = [rows[0]], [rows[0]]
    for row in rows[1:]:
        (timing if len(row) > col and is_timing(row[col]) else stable).append(row)
    return _csv_text(stable), _csv_text(timing)


def _csv_text(rows: list[list[str]]) -> str:
    return "".join(",".join(store.csv_field(f) for f in row) + "\n" for row in rows)


def split_meta(meta: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(stable, run)``: ``meta.json`` without what describes the run, and that part.

    ``run`` holds :data:`RUN_KEYS`, ``code`` with :data:`RUN_CODE_KEYS` and
    ``cells`` with :data:`RUN_CELL_KEYS` per cell; ``stable`` everything else,
    in the original key order.
    """
    stable: dict[str, Any] = {}
    run: dict[str, Any] = {}
    for key, value in meta.items():
        if key in RUN_KEYS:
            run[key] = value
        elif key == "code" and isinstance(value, Mapping):
            stable[key] = {k: v for k, v in value.items() if k not in RUN_CODE_KEYS}
            run[key] = {k: v for k, v in value.items() if k in RUN_CODE_KEYS}
        elif key == "cells" and isinstance(value, Mapping):
            stable[key] = {
                c: {k: v for k, v in rec.items() if k not in RUN_CELL_KEYS}
                if isinstance(rec, Mapping)
                else rec
                for c, rec in value.items()
            }
            run[key] = {
                c: {k: rec[k] for k in RUN_CELL_KEYS if k in rec}
                for c, rec in value.items()
                if isinstance(rec, Mapping)
            }
        else:
            stable[key] = value
    return stable, run


def write_report_files(
    run_dir: Path, out: Path, meta: Mapping[str, Any], timing: pd.DataFrame
) -> list[Path]:
    """Write the report's ``results.csv``, ``meta.json`` and its :data:`VOLATILE_DIR`.

    ``out/results.csv`` and ``out/meta.json`` get the stable parts of the
    run's files (:func:`split_results_text`, :func:`split_meta`);
    ``out/timings/results.csv``, ``out/timings/run.json`` and the timing
    metrics' tables in ``out/timings/tables/`` the rest.

    Returns
    -------
    list of pathlib.Path
        The timing tables written.
    """
    from .tables import write_tables

    stable_text, timing_text = split_results_text(store.read_text(run_dir / store.RESULTS_FILE))
    stable_meta, run_meta = split_meta(meta)
    vol = out / VOLATILE_DIR
    vol.mkdir(parents=True, exist_ok=True)
    store.write_text(out / store.RESULTS_FILE, stable_text)
    store.write_json(out / store.META_FILE, stable_meta)
    store.write_text(vol / store.RESULTS_FILE, timing_text)
    store.write_json(vol / RUN_FILE, run_meta)
    return write_tables(timing, vol / TABLES_DIR) if not timing.empty else []


def describe_volatile() -> str:
    """One Markdown paragraph saying what the report left out, and where it is."""
    return (
        "What changes on every run — the per-step "
        f"wall times (`us_per_step`), run times, machine, git commit, run history and "
        f"cell wall times — is in `{VOLATILE_DIR}/` next to this file "
        f"(`{VOLATILE_DIR}/{store.RESULTS_FILE}`, `{VOLATILE_DIR}/{RUN_FILE}`, "
        f"`{VOLATILE_DIR}/{TABLES_DIR}/`), rewritten by every report and not committed; "
        "everything else here is the same bytes whenever the same code runs."
    )
