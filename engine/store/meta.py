"""``meta.json`` and the cell fingerprint: what a run depended on, and its per-cell summary."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ...scenarios.scenario import Scenario
from ..serial import jsonable, scenario_to_dict
from .files import write_json
from .names import LAYOUT, META_FILE, cell_key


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


#: Per-cell keys copied from the records into ``meta.json``.
META_CELL_KEYS = ("scenario", "variant", "status", "note", "params", "n_states", "cell_wall_time")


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
