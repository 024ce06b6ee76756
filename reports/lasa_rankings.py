"""Rankings of the variants per metric over a sweep (the LASA report's tables).

Statistics of a metric for a variant run over the cells where it has a value
(NaN rows are counted, not averaged).  "Better" follows
:func:`dmpbench.reports.compare.direction`.  Failures come first: a variant
failing a larger share of its cells (``failure.any``, docs/method-metrics.md
§1.8) ranks below one failing fewer, whatever its values; then the mean
*badness* (``value``, ``-value`` or ``|value - 1|``) decides, ties broken by the
median badness; "worst" is the cell value of largest badness.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..metrics.registry import badness as metric_badness
from ..metrics.registry import unit
from ..variants.registry import is_ranked
from .compare import direction
from .lasa_metrics import FAILURE_ROW
from .lasa_tables import Columns, write_labelled
from .tables import describe_metric, safe_file_stem, validated_results

#: How each direction reads in captions.
BETTER = {"lower": "lower is better", "higher": "higher is better", "one": "closest to 1 is best"}


def badness(values: np.ndarray | pd.Series, how: str) -> np.ndarray:
    """How bad values are for a metric of direction ``how`` (``lower``/``higher``/``one``)."""
    if how not in BETTER:
        raise ValueError(f"unknown direction {how!r} (use 'lower', 'higher' or 'one')")
    return np.asarray(metric_badness(np.asarray(values, dtype=float), how))


def ranking(
    results: pd.DataFrame, metric: str, variants: Sequence[str] | None = None
) -> pd.DataFrame:
    """Mean, median and worst of ``metric`` over the sweep per variant, best variant first.

    Parameters
    ----------
    results : pandas.DataFrame
        Tidy results (``scenario, variant, metric, value, note``).
    metric : str
        A metric row, e.g. ``"shape_error.norm"``.
    variants : sequence of str, optional
        Variants to rank (default: all in ``results``, first-appearance order).

    Returns
    -------
    pandas.DataFrame
        Index ``variant``; columns ``rank`` (1 = best; NaN for a variant
        without any value or not ranked, :func:`~dmpbench.variants.registry.is_ranked`,
        listed after the ranked ones), ``mean``, ``median``, ``worst``, ``mean |r-1|``
        (only for ratios), ``failed`` (share of the variant's cells with a failure
        verdict that failed; NaN without verdict rows; the first ranking key),
        ``cells`` (values averaged) and ``n/a`` (NaN rows).

    Raises
    ------
    ValueError
        If ``metric`` is not in ``results``.

    Notes
    -----
    ``n/a`` counts the variant's cells (scenarios in ``results``) without a
    value of ``metric``: a cell that did not run has one NaN row for the whole
    metric family (e.g. ``shape_error``), not one per sub-row.
    """
    df = validated_results(results)
    if metric not in set(df["metric"]):
        raise ValueError(f"metric '{metric}' not in results")
    how = direction(metric)
    names = list(variants) if variants is not None else list(dict.fromkeys(df["variant"]))
    n_cells = df.groupby("variant")["scenario"].nunique()
    sub = df[df["metric"] == metric]
    verdicts = df[df["metric"] == FAILURE_ROW]
    verdicts = verdicts[np.isfinite(verdicts["value"].to_numpy(dtype=float))]
    failed_share = verdicts.groupby("variant")["value"].mean()
    rows: dict[str, dict[str, float]] = {}
    keys: dict[str, tuple[float, float, float]] = {}
    for v in names:
        vals = sub.loc[sub["variant"] == v, "value"].to_numpy(dtype=float)
        ok = vals[np.isfinite(vals)]
        row = {"mean": math.nan, "median": math.nan, "worst": math.nan}
        if how == "one":
            row["mean |r-1|"] = math.nan
        if ok.size:
            bad = badness(ok, how)
            row.update(mean=float(ok.mean()), median=float(np.median(ok)))
            row["worst"] = float(ok[int(np.argmax(bad))])
            if how == "one":
                row["mean |r-1|"] = float(bad.mean())
            share = float(failed_share.get(v, 0.0))
            keys[v] = (share, float(bad.mean()), float(np.median(bad)))
        row["failed"] = float(failed_share.get(v, math.nan))
        row["cells"] = float(ok.size)
        row["n/a"] = float(n_cells.get(v, 0) - ok.size)
        rows[v] = row
    # a second configuration (mp_dmp@defaults) is listed with its statistics, not ranked
    order = sorted((v for v in keys if is_ranked(v)), key=lambda v: (*keys[v], v))
    ranked = order + [v for v in names if v not in order]
    table = pd.DataFrame.from_dict(rows, orient="index").reindex(ranked)
    table.insert(0, "rank", [float(order.index(v) + 1) if v in order else math.nan for v in ranked])
    table.index.name = "variant"
    return table


def ranking_columns(metric: str) -> Columns:
    """How a :func:`ranking` table of ``metric`` reads: directions and units of its columns."""
    how = direction(metric)
    values = ("mean", "median", "worst")
    directions = {"rank": "lower", "mean |r-1|": "lower", "failed": "lower"}
    if how != "neutral":  # a value without a better side has no best to mark
        directions |= {c: how for c in values}
    return Columns(directions=directions, units={c: unit(metric) for c in values})


def write_rankings(
    results: pd.DataFrame,
    out_dir: Path,
    metrics: Sequence[str],
    variants: Sequence[str],
    label: Callable[[str], str] | None = None,
) -> dict[str, pd.DataFrame]:
    """Write ``ranking_<metric>.csv/.md/.tex`` for every metric; return the tables.

    ``label`` maps a variant id to its display label in the Markdown and LaTeX tables.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tables: dict[str, pd.DataFrame] = {}
    for m in metrics:
        table = ranking(results, m, variants)
        stem = f"ranking_{safe_file_stem(m)}"
        caption = f"Ranking over the LASA sweep ({BETTER[direction(m)]}) -- {describe_metric(m)}"
        if label is None:
            write_labelled(table, out / stem, ranking_columns(m), caption)
        else:
            write_labelled(table, out / stem, ranking_columns(m), caption, label=label)
        tables[m] = table
    return tables


def subset_rankings(
    results: pd.DataFrame,
    scenarios: Sequence[str],
    metrics: Sequence[str],
    variants: Sequence[str],
) -> dict[str, pd.DataFrame]:
    """:func:`ranking` of every metric over the cells of ``scenarios`` only.

    Metrics without a finite value in those cells (e.g. the via-point distance on cells
    without via-points) are left out.
    """
    df = validated_results(results)
    sub = df[df["scenario"].isin(set(scenarios))].reset_index(drop=True)
    out: dict[str, pd.DataFrame] = {}
    for m in metrics:
        rows = sub[sub["metric"] == m]
        if rows.empty or not np.isfinite(rows["value"].to_numpy(dtype=float)).any():
            continue
        out[m] = ranking(sub, m, variants)
    return out


def rank_summary(rankings: dict[str, pd.DataFrame], variants: Sequence[str]) -> pd.DataFrame:
    """Variant x metric table of ranks plus the mean rank (NaN ranks skipped), best first."""
    table = pd.DataFrame(
        {m: t["rank"].reindex(list(variants)) for m, t in rankings.items()}, index=list(variants)
    )
    table["mean rank"] = table.mean(axis=1, skipna=True)
    table = table.sort_values(["mean rank"], kind="stable")
    table.index.name = "variant"
    return table
