"""Verdicts per scenario family of the LASA sweep: failures counted, then ranks.

A failed cell (``failure.any = 1``: a position jump at an event, a goal not reached, a
reported state that does not match its positions; docs/method-metrics.md §1.8) is a
verdict on the variant, not a value to average: it is counted per variant and per
scenario family (:data:`FAMILIES`), and within a family a variant that fails more of
its cells never ranks above one that fails fewer.  Among variants failing equally
often, the mean of their per-metric ranks over the family's cells decides
(:func:`dmpbench.reports.lasa_rankings.ranking`); a defect in one family is not
hidden by the others.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..metrics.builtin import FAILURE_REASONS
from .failures import REASON_WORDS
from .lasa_metrics import FAILURE_ROW
from .lasa_rankings import rank_summary, subset_rankings
from .lasa_tables import Columns, labelled_markdown, rank_columns, write_labelled
from .tables import markdown_grid, validated_results

#: Scenario families of the LASA sweep: (label, the ``extras["case"]`` values it pools).
FAMILIES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("static goal", ("ring", "line")),
    ("new start", ("start_ring", "start_goal")),
    ("moving goal", ("dynamic_goal",)),
    ("via-points", ("via_point",)),
)


def family_of(case: str) -> str | None:
    """The family label of a scenario case (None for a case in no family)."""
    for label, members in FAMILIES:
        if case in members:
            return label
    return None


def _members(cases: Mapping[str, str], family: str) -> list[str]:
    return [n for n, c in cases.items() if family_of(c) == family]


def failure_counts(
    results: pd.DataFrame, cases: Mapping[str, str], variants: Sequence[str]
) -> pd.DataFrame:
    """Failed cells per variant and family, with the count of each named reason.

    Returns
    -------
    pandas.DataFrame
        Index ``variant``; per family the columns ``<family>: failed`` and
        ``<family>: cells`` (cells with a verdict), then ``<family>: <reason>`` for
        every reason of :data:`dmpbench.metrics.builtin.FAILURE_REASONS`; the
        column ``all: failed`` sums the families.
    """
    df = validated_results(results)
    df = df[np.isfinite(df["value"].to_numpy(dtype=float))]
    table: dict[str, list[float]] = {}
    total = np.zeros(len(variants))
    for family, _ in FAMILIES:
        names = set(_members(cases, family))
        sub = df[df["scenario"].isin(names)]
        any_rows = sub[sub["metric"] == FAILURE_ROW]
        failed = any_rows.groupby("variant")["value"].sum()
        cells = any_rows.groupby("variant")["value"].count()
        table[f"{family}: failed"] = [float(failed.get(v, 0.0)) for v in variants]
        table[f"{family}: cells"] = [float(cells.get(v, 0.0)) for v in variants]
        for reason in FAILURE_REASONS:
            r = sub[sub["metric"] == f"failure.{reason}"].groupby("variant")["value"].sum()
            table[f"{family}: {reason}"] = [float(r.get(v, 0.0)) for v in variants]
        total += np.asarray(table[f"{family}: failed"])
    table["all: failed"] = list(total)
    out = pd.DataFrame(table, index=list(variants))
    out.index.name = "variant"
    return out


def family_rankings(
    results: pd.DataFrame,
    cases: Mapping[str, str],
    metrics: Sequence[str],
    variants: Sequence[str],
) -> dict[str, pd.DataFrame]:
    """Per family: the verdict rank, failed cells, each metric's rank and the mean rank.

    Returns
    -------
    dict of str to pandas.DataFrame
        Family label -> table indexed by ``variant``, best first, with the columns
        ``rank`` (1 = best: fewest failed cells, then lowest mean rank), ``failed``
        (failed cells / cells with a verdict, as a fraction), ``failed cells``, one rank
        column per metric and ``mean rank``.  Families without cells are left out.
    """
    df = validated_results(results)
    counts = failure_counts(df, cases, variants)
    out: dict[str, pd.DataFrame] = {}
    for family, _ in FAMILIES:
        names = _members(cases, family)
        if not set(names) & set(df["scenario"]):
            continue
        ranks = rank_summary(subset_rankings(df, names, metrics, variants), variants)
        failed = counts[f"{family}: failed"].reindex(ranks.index)
        cells = counts[f"{family}: cells"].reindex(ranks.index)
        frac = (failed / cells.where(cells > 0)).fillna(0.0)
        ranks.insert(0, "failed cells", failed)
        ranks.insert(0, "failed", frac)
        key = pd.DataFrame({"f": frac, "m": ranks["mean rank"].fillna(np.inf)})
        order = key.sort_values(["f", "m"], kind="stable").index
        table = ranks.reindex(order)
        table.insert(0, "rank", np.arange(1.0, len(order) + 1))
        table.index.name = "variant"
        out[family] = table
    return out


def _safe(label: str) -> str:
    return label.replace(" ", "_").replace("-", "_")


def families_section(
    results: pd.DataFrame,
    cases: Mapping[str, str],
    metrics: Sequence[str],
    variants: Sequence[str],
    columns: Mapping[str, str],
    tables_dir: Path,
    label: Mapping[str, str],
) -> list[str]:
    """Write the failure and per-family tables into ``tables_dir``; their report section.

    ``columns`` maps metric rows to headline column names, ``label`` variants to their
    display labels.  Empty when the results hold no ``failure`` rows.
    """
    df = validated_results(results)
    if FAILURE_ROW not in set(df["metric"]):
        return []
    counts = failure_counts(df, cases, variants)
    per_family = family_rankings(df, cases, metrics, variants)
    files = [("failures", counts, "Failed cells per variant and scenario family (LASA)")]
    files += [
        (f"family_{_safe(f)}", t, f"Verdict ranks over the LASA {f} cells")
        for f, t in per_family.items()
    ]

    def name(v: str) -> str:
        return label.get(v, v)

    for stem, table, caption in files:
        cols = Columns(
            directions={str(c): "lower" for c in table.columns if not str(c).endswith(": cells")},
            titles=columns,
        )
        write_labelled(table, tables_dir / stem, cols, caption, label=name)
    fams = [f for f, _ in FAMILIES if f in per_family]
    head = ["variant", *(f"{f}: failed / cells" for f in fams), "reasons"]
    grid = {c: counts[c].to_numpy(dtype=float) for c in counts.columns}
    rows = []
    for i, v in enumerate(variants):
        totals = {r: sum(grid[f"{f}: {r}"][i] for f in fams) for r in FAILURE_REASONS}
        reasons = [f"{REASON_WORDS.get(r, r)} {int(n)}" for r, n in totals.items() if n > 0]
        rows.append(
            [
                f"{label.get(v, v)} (`{v}`)",
                *(f"{int(grid[f'{f}: failed'][i])} / {int(grid[f'{f}: cells'][i])}" for f in fams),
                ", ".join(reasons) or "none",
            ]
        )
    parts = [
        "## Verdicts: failures and ranks per scenario family\n",
        "A cell fails when its execution is physically impossible or misses its task: a "
        "jump in position at an event, the goal not reached by the end of the run (within "
        "1 mm at under 5 mm/s, the executed velocity), or a reported state that does not "
        "integrate to the positions (docs/method-metrics.md §1.8). Failures are counted, "
        "never averaged; within each family a variant failing a larger share of its cells "
        "ranks below one failing fewer, and the mean of the per-metric ranks over the "
        "family's cells orders the rest.\n",
        markdown_grid(head, rows),
        f"\nTable: [CSV]({tables_dir.name}/failures.csv).\n",
    ]
    for f in fams:
        t = per_family[f]
        shown = [m for m in metrics if m in t.columns]
        shown_table = t[["rank", "failed", *shown, "mean rank"]]
        parts += [
            f"### {f}\n",
            labelled_markdown(shown_table, rank_columns(shown_table, columns), 3, name),
            f"\nTable: [CSV]({tables_dir.name}/family_{_safe(f)}.csv).\n",
        ]
    return parts
