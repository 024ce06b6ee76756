"""The history of the sweeps into a run directory: ``meta.json``'s ``runs``.

Every sweep (a fresh run, a ``--resume``, an ``--overwrite``) appends one
entry to the history: at its start, atomically, with status ``running``, and
again at its end with the outcome (docs/run-directory.md §1.5).  A sweep that
is killed leaves its ``running`` entry behind; the next sweep into the
directory (it holds the directory's lock, so no other sweep is running) marks
it ``interrupted`` and counts the cells it finished from the cell records,
which name the run that wrote them (``run``).  ``--overwrite`` keeps the
history: it is the log of the directory, and the overwrite's entry says that
the cells before it were discarded.

Run directories of dmpbench 0.2 before this history have entries without
``status``, written at the end of each sweep: they read as ``finished``.
"""

from __future__ import annotations

import os
import socket
import sys
import uuid
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from . import store as st

#: Entry statuses: in progress (or killed, until the next sweep notices), ended normally,
#: stopped (killed, Ctrl-C) before the end, or ended by an error.
RUNNING, FINISHED, INTERRUPTED, FAILED = "running", "finished", "interrupted", "failed"
STATUSES = (RUNNING, FINISHED, INTERRUPTED, FAILED)
#: How an entry's sweep treated the cells already there.
MODES = ("fresh", "resume", "overwrite")


def status_of(entry: Mapping[str, Any]) -> str:
    """An entry's status (``finished`` for an entry of a dmpbench without the field)."""
    return str(entry.get("status", FINISHED))


def read_history(meta: Mapping[str, Any] | None) -> tuple[list[dict[str, Any]], str]:
    """The history stored in a ``meta.json`` (read as ``meta``), validated.

    Returns
    -------
    (list of dict, str)
        The entries, oldest first, and ``""``, or what was wrong (no
        readable ``meta.json``, a ``runs`` that is not a list, entries that
        are not objects or lack their start time, an unknown status); the
        entries that are valid are kept.
    """
    if meta is None:
        return [], ""
    runs = meta.get("runs", [])
    if not isinstance(runs, list):
        return [], f"its runs is a {type(runs).__name__}, not a list"
    good = [
        dict(r)
        for r in runs
        if isinstance(r, Mapping) and isinstance(r.get("started"), str) and status_of(r) in STATUSES
    ]
    dropped = len(runs) - len(good)
    return good, (f"{dropped} of its {len(runs)} run entries are not valid" if dropped else "")


def new_entry(
    *,
    mode: str,
    started: str,
    executor: Mapping[str, Any],
    version: str,
    code: Mapping[str, Any],
    n_cells: int,
) -> dict[str, Any]:
    """The ``running`` entry a sweep writes at its start.

    Parameters
    ----------
    mode : {"fresh", "resume", "overwrite"}
    started : str
        UTC start time (ISO 8601).
    executor : mapping
        :meth:`~dmpbench.engine.executors.Executor.describe`.
    version : str
        The dmpbench version.
    code : mapping
        :func:`~dmpbench.engine.provenance.code_version` of the sweep's code state.
    n_cells : int
        Cells of the sweep's grid.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    return {
        "id": uuid.uuid4().hex[:16],
        "status": RUNNING,
        "mode": mode,
        "resume": mode == "resume",
        "started": started,
        "finished": None,
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "argv": list(sys.argv),
        "package_version": version,
        "code": code.get("sources"),
        "git_commit": code.get("git_commit"),
        **dict(executor),
        "cells": {"total": n_cells, "computed": 0, "reused": 0, "failed": 0, "invalid": 0},
        "computed_cells": [],
    }


def finish_entry(
    entry: dict[str, Any],
    *,
    status: str,
    finished: str | None,
    computed: Iterable[Mapping[str, Any]],
    reused: int,
    invalid: Mapping[str, str],
    error: str = "",
) -> None:
    """Close ``entry`` with its outcome: ``status``, end time and the cells it wrote.

    ``computed`` are the records of the cells the sweep computed (in the
    order it stored them); failed and timed-out ones count as ``failed``.
    """
    done = list(computed)
    entry["status"] = status
    entry["finished"] = finished
    entry["computed_cells"] = [st.cell_key(r["scenario"], r["variant"]) for r in done]
    entry["cells"] = {
        **entry.get("cells", {}),
        "computed": len(done),
        "reused": reused,
        "failed": sum(r.get("status") in ("failed", "timed_out") for r in done),
        "invalid": len(invalid),
    }
    if invalid:
        entry["invalid_cells"] = dict(invalid)
    if error:
        entry["error"] = error


def close_stale(entries: list[dict[str, Any]], out: Path, noticed: str) -> list[str]:
    """Mark the ``running`` entries of ``entries`` ``interrupted``; return their ids.

    Call it holding the directory's lock: no other sweep runs, so a
    ``running`` entry is one whose sweep was killed.  Its cells are counted
    from the finished cell records in ``out`` that name it (``run``); its
    end time stays null (``noticed`` is when the next sweep found it).
    """
    stale = {e["id"]: e for e in entries if status_of(e) == RUNNING and "id" in e}
    for e in entries:
        if status_of(e) == RUNNING and "id" not in e:
            e["status"] = INTERRUPTED
            e["noticed"] = noticed
    if not stale:
        return []
    written: dict[str, list[dict[str, Any]]] = {k: [] for k in stale}
    cells = out / st.CELLS_DIR
    for path in sorted(cells.glob("*.json")) if cells.is_dir() else []:
        if not path.with_suffix(".csv").exists():
            continue  # not finished
        rec = st.read_json(path)
        if rec is not None and rec.get("run") in written and "scenario" in rec:
            written[rec["run"]].append(rec)
    for run_id, e in stale.items():
        cells_before = dict(e.get("cells", {}))
        finish_entry(
            e,
            status=INTERRUPTED,
            finished=None,
            computed=written[run_id],
            reused=int(cells_before.get("reused", 0)),
            invalid=e.get("invalid_cells", {}),
        )
        e["noticed"] = noticed
    return list(stale)


def first_start(entries: Iterable[Mapping[str, Any]]) -> str | None:
    """When the cells now in the directory began: the start of the last non-resume entry
    (the first entry when every one resumed)."""
    entries = list(entries)
    start = entries[0]["started"] if entries else None
    for e in entries:
        if e.get("mode", "resume" if e.get("resume") else "fresh") != "resume":
            start = e["started"]
    return start


def unfinished(entries: Iterable[Mapping[str, Any]]) -> dict[str, Any] | None:
    """The last entry if it did not finish (``running``, ``interrupted``, ``failed``), else None."""
    entries = list(entries)
    if entries and status_of(entries[-1]) != FINISHED:
        return dict(entries[-1])
    return None


def describe_unfinished(entry: Mapping[str, Any]) -> str:
    """A sentence about an unfinished entry, for messages (``report``, ``open_run`` users)."""
    status = status_of(entry)
    how = {
        RUNNING: "has not finished (still running, or killed)",
        INTERRUPTED: "was interrupted before it finished",
        FAILED: f"ended with an error ({entry.get('error', 'unknown')})",
    }.get(status, f"did not finish ({status})")
    return (
        f"its last sweep ({entry.get('mode', 'run')}, started {entry.get('started')}, "
        f"pid {entry.get('pid', '?')} on {entry.get('host', '?')}) {how}; "
        "'dmpbench run --resume' with the same arguments completes it"
    )
