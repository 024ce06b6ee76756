"""Which cells of a run the LASA report ranks: the LASA scenarios, and the variants that ran.

A run directory of any command (``dmpbench run --suite lasa --shapes Angle,Sine``,
``--scenario 'lasa_Angle_*'``, a LASA suite next to the paper suite) holds LASA
cells when its stored scenario definitions carry the ``lasa`` suite tag
(:data:`dmpbench.scenarios.lasa.SUITE`); the LASA report ranks those cells only.
A variant none of whose LASA cells applies (a pose or MPC variant in a run of
every variant) is left out of the rankings and named once, with the reason.
The report's summary of the run's provenance (:func:`trimmed_meta`,
:func:`duration`, :func:`execution`) is here too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..engine.results import Run
from ..scenarios.lasa import SUITE
from ..scenarios.paper import SUITE_TAG


def lasa_scenarios(run: Run) -> list[str]:
    """The run's scenarios of the LASA suite, in run order."""
    return [n for n, sc in run.scenarios.items() if SUITE in (sc.extras.get(SUITE_TAG) or ())]


def variants_that_ran(
    meta: Mapping[str, Any], scenarios: Sequence[str], variants: Sequence[str]
) -> tuple[list[str], dict[str, str]]:
    """Split ``variants`` into those with a cell of ``scenarios`` that applied, and the rest.

    Returns
    -------
    (kept, left_out)
        ``kept`` in the given order; ``left_out`` maps each other variant to the
        note of its first not-applicable cell (why it does not apply).
    """
    cells = meta.get("cells", {})
    kept: list[str] = []
    left_out: dict[str, str] = {}
    for v in variants:
        recs = [cells.get(f"{s}__{v}") for s in scenarios]
        if any(r is None or r.get("status") != "not_applicable" for r in recs):
            kept.append(v)
        else:
            left_out[v] = str(next((r.get("note") for r in recs if r and r.get("note")), ""))
    return kept, left_out


def trimmed_meta(meta: dict[str, Any]) -> dict[str, Any]:
    """Provenance without the per-scenario and per-cell details (kept in the run's meta.json)."""
    status: dict[str, int] = {}
    for rec in meta.get("cells", {}).values():
        status[rec["status"]] = status.get(rec["status"], 0) + 1
    runs = [{k: v for k, v in r.items() if k != "computed_cells"} for r in meta.get("runs", [])]
    keep = ("code", "packages", "machine", "started", "finished", "variants")
    out = {k: meta[k] for k in keep if k in meta}
    out.update(runs=runs, n_scenarios=len(meta.get("scenarios", {})), cell_status=status)
    return out


def duration(meta: dict[str, Any]) -> str:
    """The sweep's wall time from the last run record (1 s resolution)."""
    import datetime as dt

    runs = meta.get("runs") or []
    try:
        a = dt.datetime.fromisoformat(runs[-1]["started"])
        b = dt.datetime.fromisoformat(runs[-1]["finished"])
    except (IndexError, KeyError, TypeError, ValueError):
        return "unknown"
    return f"{(b - a).total_seconds():.0f} s"


def execution(meta: dict[str, Any]) -> str:
    """``executor local, jobs 2`` from the last run record."""
    last = (meta.get("runs") or [{}])[-1]
    return ", ".join(f"{k} {last[k]}" for k in ("executor", "jobs") if k in last) or "n/a"
