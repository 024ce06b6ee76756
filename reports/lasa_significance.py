"""The LASA report's significance and held-out sections (tables, figures and their text).

:func:`significance` runs :mod:`dmpbench.reports.lasa_statistics` on every headline metric
(rank bands, Friedman p-values, critical-difference diagrams, median intervals);
:func:`heldout_tables` scores the variants against the held-out human demonstrations
(the scenarios of case :data:`dmpbench.scenarios.lasa.HELDOUT_CASE`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .figures import FigureResult
from .figures.lasa import variant_label
from .figures.lasa_cd import cd_diagram
from .lasa_statistics import (
    ALPHA,
    LEVEL,
    N_RESAMPLES,
    SEED,
    MetricStatistics,
    headline_bands,
    median_intervals,
    metric_statistics,
    omnibus_table,
    statistics_table,
)
from .tables import format_value, markdown_grid, safe_file_stem

#: The held-out section's metrics: (row, column label).
HELDOUT_METRICS: tuple[tuple[str, str], ...] = (
    ("dtw_coarse", "DTW"),
    ("frechet_coarse", "Fréchet"),
    ("shape_error.norm", "E_shape"),
    ("goal_error.position", "endpoint"),
)


def _cell(value: object, digits: int = 3) -> str:
    if isinstance(value, str):
        return value
    return format_value(float(value), digits)  # type: ignore[arg-type]


def grid_markdown(table: pd.DataFrame, digits: int = 3, label: bool = False) -> str:
    """Markdown of a table mixing text (bands) and numbers; ``label``: variant labels."""
    header = [str(table.index.name or ""), *map(str, table.columns)]
    rows = [
        [f"{variant_label(str(i))} (`{i}`)" if label else str(i), *(_cell(v, digits) for v in row)]
        for i, row in zip(table.index, table.to_numpy(dtype=object), strict=True)
    ]
    return markdown_grid(header, rows)


def write_table(table: pd.DataFrame, path_stem: Path, digits: int = 4) -> None:
    """``<stem>.csv`` (10 significant digits) and ``<stem>.md`` of ``table``."""
    path_stem.parent.mkdir(parents=True, exist_ok=True)
    csv, md = (path_stem.parent / f"{path_stem.name}{ext}" for ext in (".csv", ".md"))
    table.to_csv(csv, na_rep="n/a", float_format="%.10g")
    md.write_text(grid_markdown(table, digits), encoding="utf-8")


@dataclass(frozen=True)
class Significance:
    """The significance analysis of a set of cells.

    Attributes
    ----------
    analyses : dict
        Metric row -> :class:`MetricStatistics`.
    bands : pandas.DataFrame
        :func:`headline_bands` of the analyses.
    omnibus : pandas.DataFrame
        :func:`omnibus_table` of the analyses.
    tables : dict
        Metric row -> :func:`statistics_table` (band, mean rank, median, interval).
    figures : dict
        Metric row -> its critical-difference diagram (when drawn).
    """

    analyses: dict[str, MetricStatistics]
    bands: pd.DataFrame
    omnibus: pd.DataFrame
    tables: dict[str, pd.DataFrame]
    figures: dict[str, FigureResult]


def significance(
    results: pd.DataFrame,
    metrics: Sequence[tuple[str, str]],
    shape_of: Mapping[str, str],
    variants: Sequence[str],
    tables_dir: Path,
    figures_dir: Path | None = None,
    stem: str = "",
) -> Significance | None:
    """Analyse, write and draw every metric of ``metrics`` over the cells of ``results``.

    Parameters
    ----------
    results : pandas.DataFrame
        Tidy results of the cells to compare (one scenario family or several).
    metrics : sequence of (row, title)
        The metrics, in report order; those without a finite value are left out.
    shape_of : mapping
        Scenario -> its shape (the blocks).
    variants : sequence of str
        Variants in report order.
    tables_dir, figures_dir : pathlib.Path
        Where ``<stem>bands``, ``<stem>friedman`` and ``<stem>stats_<metric>`` tables and
        the ``<stem>cd_<metric>.png`` diagrams go (no diagrams without ``figures_dir``).
    stem : str
        File-name prefix (e.g. ``"new_starts_"``).

    Returns
    -------
    Significance or None
        None when no metric has a finite value in ``results``.
    """
    analyses: dict[str, MetricStatistics] = {}
    tables: dict[str, pd.DataFrame] = {}
    figures: dict[str, FigureResult] = {}
    for m, title in metrics:
        rows = results[results["metric"] == m]
        if rows.empty or not np.isfinite(rows["value"].to_numpy(dtype=float)).any():
            continue
        st = metric_statistics(results, m, shape_of, variants)
        if not len(st.mean_ranks):
            continue
        analyses[m] = st
        tables[m] = statistics_table(st, median_intervals(results, m, shape_of, variants))
        write_table(tables[m], tables_dir / f"{stem}stats_{safe_file_stem(m)}")
        if figures_dir is not None:
            fig = cd_diagram(st, title, figures_dir / f"{stem}cd_{safe_file_stem(m)}.png")
            if fig is not None:
                figures[m] = fig
    if not analyses:
        return None
    bands = headline_bands(analyses, variants)
    omnibus = omnibus_table(analyses)
    write_table(bands, tables_dir / f"{stem}bands", digits=3)
    write_table(omnibus, tables_dir / f"{stem}friedman")
    significant_pairs(analyses).to_csv(
        tables_dir / f"{stem}{PAIRS_STEM}.csv", index=False, float_format="%.10g"
    )
    return Significance(analyses, bands, omnibus, tables, figures)


#: File stem of the table of significant pairs (``<stem>pairs.csv``).
PAIRS_STEM = "pairs"
PAIR_COLUMNS = ("metric", "better", "worse", "p-value")


def significant_pairs(analyses: Mapping[str, MetricStatistics]) -> pd.DataFrame:
    """Every pair the post-hoc test tells apart: metric, better, worse, p-value.

    ``better`` has the lower mean rank; the rows follow the metrics' order, then the
    mean-rank order of ``better`` and of ``worse``.  A metric whose omnibus test does
    not reject has no row.
    """
    rows = []
    for m, st in analyses.items():
        order = list(st.mean_ranks.index)
        for i, a in enumerate(order):
            for b in order[i + 1 :]:
                p = float(st.p_values.loc[a, b])
                if p < ALPHA:
                    rows.append((m, a, b, p))
    return pd.DataFrame(rows, columns=list(PAIR_COLUMNS))


def findings(pairs: pd.DataFrame, metrics: Sequence[str], columns: Mapping[str, str]) -> list[str]:
    """One sentence per metric saying which differences the post-hoc test supports.

    ``pairs`` is :func:`significant_pairs` (or its CSV); ``metrics`` are the metrics
    analysed, in report order; ``columns`` their short labels.  A metric without a
    significant pair says so, so that no order is read into its ranks.
    """
    out = []
    for m in metrics:
        sub = pairs[pairs["metric"] == m]
        name = columns.get(m, m)
        if sub.empty:
            out.append(f"**{name}**: no difference is significant.")
            continue
        parts = []
        for better, group in sub.groupby("better", sort=False):
            worse = ", ".join(f"`{w}`" for w in group["worse"])
            parts.append(f"`{better}` better than {worse}")
        out.append(f"**{name}**: " + "; ".join(parts) + ".")
    return out


def findings_markdown(sig: Significance, columns: Mapping[str, str]) -> str:
    """:func:`findings` of an analysis as a Markdown list."""
    lines = findings(significant_pairs(sig.analyses), list(sig.analyses), columns)
    return "\n".join(f"- {line}" for line in lines)


def bands_markdown(sig: Significance, columns: Mapping[str, str]) -> str:
    """The headline: band per metric, mean position ± sd, variants labelled."""
    table = sig.bands.copy()
    spread = [
        f"{format_value(m, 3)} ± {format_value(s, 2)}"
        for m, s in zip(table.pop("mean position"), table.pop("sd"), strict=True)
    ]
    table.columns = [columns.get(str(c), str(c)) for c in table.columns]
    table["mean position ± sd"] = spread
    return grid_markdown(table, label=True)


def friedman_line(sig: Significance, columns: Mapping[str, str]) -> str:
    """One sentence with every metric's omnibus p-value."""
    parts = [
        f"{columns.get(str(m), str(m))} {format_value(float(r['p-value']), 3)}"
        for m, r in sig.omnibus.iterrows()
    ]
    return "Friedman p-values over the shapes: " + "; ".join(parts) + "."


def method_text() -> str:
    """How the bands and intervals are computed (one paragraph of the report)."""
    return (
        "Blocks are the shapes: per shape a variant's score is its median badness (error, "
        "−LDLJ, |ratio − 1|) over the shape's cells in which every compared variant has a "
        "value or failed (a failed cell, not reached or with a failure verdict, has the worst "
        "badness; cells where a variant does not apply are left out); ranks within a shape "
        "(1 = best) are averaged over the shapes. The Friedman "
        "test asks whether the variants differ at all; Nemenyi's post-hoc test "
        "(scikit-posthocs, family-wise over all pairs) tells pairs apart at p < "
        f"{ALPHA}. A band lo–hi spans the ranks the tests do not contradict: lo = 1 + the "
        "variants significantly better, hi = the number of variants − those significantly "
        "worse, so variants that cannot be told apart share ranks. Medians carry "
        f"{100 * LEVEL:.0f} % bootstrap intervals resampling whole shapes ({N_RESAMPLES} "
        f"resamples, seed {SEED}). The mean position over the metrics is shown only with its "
        "spread (sd over the metrics): the metrics measure different things."
    )


def heldout_tables(
    results: pd.DataFrame,
    shape_of: Mapping[str, str],
    variants: Sequence[str],
    tables_dir: Path,
    figures_dir: Path | None,
) -> tuple[pd.DataFrame, Significance | None] | None:
    """Medians with intervals and the significance bands against the held-out demos.

    Returns
    -------
    (medians, significance) or None
        ``medians``: per variant, for every :data:`HELDOUT_METRICS` row, the median, its
        interval bounds and the cell count; None when ``results`` holds no held-out cell.
    """
    if results.empty:
        return None
    columns: dict[str, list[float]] = {}
    cells = np.zeros(len(variants))
    for m, label in HELDOUT_METRICS:
        iv = median_intervals(results, m, shape_of, variants)
        columns[label] = list(iv["median"])
        columns[f"{label} 95% low"] = list(iv["95% low"])
        columns[f"{label} 95% high"] = list(iv["95% high"])
        cells = np.maximum(cells, iv["cells"].to_numpy(dtype=float))
    medians = pd.DataFrame(columns, index=list(variants))
    medians.insert(0, "cells", cells)
    medians.index.name = "variant"
    sig = significance(
        results,
        [(m, f"held-out {label}") for m, label in HELDOUT_METRICS],
        shape_of,
        variants,
        tables_dir,
        figures_dir,
        stem="heldout_",
    )
    if sig is not None:
        order = list(sig.analyses[HELDOUT_METRICS[0][0]].mean_ranks.index)
        medians = medians.reindex(order + [v for v in medians.index if v not in order])
    write_table(medians, tables_dir / "heldout_medians")
    return medians, sig


def interval_markdown(medians: pd.DataFrame, labels: Sequence[str], scale: float = 1e3) -> str:
    """``median [low, high]`` per label (in mm by default), variants labelled."""
    header = ["variant", *(f"{lb} [mm]" for lb in labels)]
    rows = []
    for v, r in medians.iterrows():
        cells = []
        for lb in labels:
            med, lo, hi = (float(r[c]) * scale for c in (lb, f"{lb} 95% low", f"{lb} 95% high"))
            cells.append(
                "n/a"
                if math.isnan(med)
                else f"{format_value(med, 3)} [{format_value(lo, 3)}, {format_value(hi, 3)}]"
            )
        rows.append([f"{variant_label(str(v))} (`{v}`)", *cells])
    return markdown_grid(header, rows)
