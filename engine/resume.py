"""Resuming a run: which finished cells a sweep keeps, and why it refuses to mix runs.

A finished cell is kept when its fingerprint (scenario definition, variant,
parameters, metric list, dmpbench version, code state) still matches, recomputed
when its own definition changed or its files are invalid, and a cell computed
with another metric list, dmpbench version or code state makes the resume
refuse, naming the difference (``docs/run-directory.md`` §3).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from . import provenance
from . import store as st
from .compute import FAILED_STATUSES, CellSpec


def load_finished_record(
    out: Path,
    spec: CellSpec,
    old_code: provenance.CodeState | None,
    code: provenance.CodeState,
    invalid: dict[str, str],
) -> dict[str, Any] | None:
    """The finished record of ``spec`` in ``out``, or None if absent, invalid or stale.

    An invalid cell (:func:`dmpbench.engine.store.read_cell`) is added to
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
    clash = run_settings_clash(record, spec, old_code, code)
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


def run_settings_clash(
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
