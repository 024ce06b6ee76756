"""The LASA sweep report: the variants ranked per metric over the whole sweep.

``build_lasa_report(run_dir, out_dir)`` reads a results directory of the
``lasa`` suite (``results.csv``, ``meta.json``, the trajectory CSVs) and writes::

    out_dir/index.md                    headline rank bands, one section per metric, figures
    out_dir/results.csv                 copy of the run's tidy results
    out_dir/meta.json                   provenance (code, packages, machine, run times,
                                        variants, cell status counts)
    out_dir/tables/ranking_<metric>.*   ranking per metric (.csv, .md, .tex)
    out_dir/tables/ranks.*              rank of every variant on every metric
    out_dir/tables/new_starts_ranks.*   the same over the cells with a new start only
    out_dir/tables/new_starts_medians.* median shape and goal errors, demo start vs new starts
    out_dir/tables/failures.*           failed cells per variant and scenario family
    out_dir/tables/family_<family>.*    verdict ranks per family (failures first)
    out_dir/tables/bands.*, friedman.*  rank bands (Friedman over the shapes, Nemenyi post-hoc)
                                        and each metric's test (lasa_statistics.py)
    out_dir/tables/stats_<metric>.*     mean rank, band, median and its 95 % interval
    out_dir/tables/new_starts_bands.*   the same over the cells with a new start only
    out_dir/tables/heldout_*            scores against the held-out human demonstrations
    out_dir/figures/box_<metric>.png    distribution over the sweep, one box per variant
    out_dir/figures/cd_<metric>.png     critical-difference diagram per headline metric
    out_dir/figures/shapes_ring<k>.png  representative shapes at one ring goal

Statistics of a metric for a variant run over the cells where it has a value
(NaN rows -- not applicable, e.g. a via-point for a variant without via-point
support -- are counted, not averaged).  "Better" follows
:func:`dmpbench.reports.compare.direction`: errors are better low, LDLJ high, ratios to
the demonstration close to 1.  Variants are ranked by the mean *badness*
(``value``, ``-value`` or ``|value - 1|``), ties broken by the median badness;
"worst" is the cell value of largest badness.  The headline gives the rank bands that
the significance tests allow (docs/method-metrics.md §5); the held-out cells (case
``heldout``), scored against another demonstration, are left out of every ranking but
their own section.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..engine.results import open_run
from ..engine.store import META_FILE, RESULTS_FILE
from ..scenarios.lasa import HELDOUT_CASE, NEW_START_CASES
from ..variants.registry import is_ranked
from .compare import direction
from .figures import FigureResult, FigureVariants
from .figures.lasa import (
    SHAPE_METRIC,
    box_plot,
    representative_shapes,
    ring_scenario,
    scenario_shapes,
    small_multiples,
    variant_label,
)
from .figures.style import variant_labels
from .lasa_cells import duration, execution, lasa_scenarios, trimmed_meta, variants_that_ran
from .lasa_families import families_section
from .lasa_metrics import LASA_COLUMNS, LASA_METRICS
from .lasa_rankings import (
    BETTER,
    badness,
    rank_summary,
    ranking,
    ranking_columns,
    subset_rankings,
    write_rankings,
)
from .lasa_readme import readme_findings, readme_heldout_table, readme_table
from .lasa_sections import headline_section, headline_table, heldout_section, relative_path
from .lasa_significance import (
    bands_markdown,
    findings_markdown,
    friedman_line,
    heldout_tables,
    significance,
)
from .lasa_tables import Columns, labelled_markdown, rank_columns, write_labelled
from .report import clear_generated, provenance
from .tables import format_value, safe_file_stem, validated_results

__all__ = [
    "LASA_METRICS",
    "SHAPE_METRIC",
    "badness",
    "box_plot",
    "build_lasa_report",
    "new_start_tables",
    "rank_summary",
    "ranking",
    "readme_findings",
    "readme_heldout_table",
    "readme_table",
    "representative_shapes",
    "ring_scenario",
    "small_multiples",
    "write_rankings",
]

INDEX = "index.md"
TABLES_DIR = "tables"
FIGURES_DIR = "figures"


# --------------------------------------------------------------------------- #
# the report
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class _Section:
    metric: str
    title: str
    table: pd.DataFrame
    figure: FigureResult | None


def _left_out_note(left_out: dict[str, str], other_scenarios: int) -> list[str]:
    """One paragraph naming the variants and scenarios of the run that are not ranked."""
    parts = []
    if left_out:
        why = "; ".join(f"`{v}`: {note or 'not applicable'}" for v, note in left_out.items())
        parts.append(f"Not ranked, no LASA cell applies to them: {why}.")
    if other_scenarios > 0:
        parts.append(f"The run's {other_scenarios} other scenarios are not LASA cells.")
    return [" ".join(parts) + "\n"] if parts else []


#: Metric rows of the new-start medians table (column label, row).
NEW_START_MEDIANS: tuple[tuple[str, str], ...] = (
    ("E_shape", SHAPE_METRIC),
    ("goal error", "goal_error.position"),
)
#: Column groups of the new-start medians table: label and the cases it pools.
CASE_GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("demo start", ()),  # every case not in NEW_START_CASES
    ("start ring", ("start_ring",)),
    ("start + goal", ("start_goal",)),
)


def new_start_tables(
    results: pd.DataFrame,
    cases: dict[str, str],
    metrics: list[str],
    variants: list[str],
) -> tuple[pd.DataFrame, pd.DataFrame] | None:
    """Ranks over the new-start cells and median errors per start group (None without any).

    Parameters
    ----------
    results : pandas.DataFrame
        Tidy results of a LASA run.
    cases : dict
        Scenario name -> its ``extras["case"]``.
    metrics, variants : list of str
        Metric rows to rank, variants in report order.

    Returns
    -------
    (ranks, medians) or None
        ``ranks``: :func:`rank_summary` of the rankings over the cells of
        :data:`dmpbench.scenarios.lasa.NEW_START_CASES` only; ``medians``: per variant, the
        median of each :data:`NEW_START_MEDIANS` row at the demo's start and per start group.
    """
    df = validated_results(results)
    new = [n for n, c in cases.items() if c in NEW_START_CASES]
    if not new or not set(new) & set(df["scenario"]):
        return None
    rankings = subset_rankings(df, new, metrics, variants)
    ranks = rank_summary(rankings, variants)
    medians: dict[str, list[float]] = {}
    for label, row in NEW_START_MEDIANS:
        vals = df[(df["metric"] == row) & np.isfinite(df["value"].to_numpy(dtype=float))]
        for group, members in CASE_GROUPS:
            names = {
                n
                for n, c in cases.items()
                if (c in members if members else c not in NEW_START_CASES)
            }
            sub = vals[vals["scenario"].isin(names)]
            med = sub.groupby("variant")["value"].median()
            medians[f"{label}: {group}"] = [float(med.get(v, np.nan)) for v in variants]
    table = pd.DataFrame(medians, index=list(variants))
    table.index.name = "variant"
    return ranks, table.reindex(ranks.index)


def median_columns(medians: pd.DataFrame) -> Columns:
    """The new-start medians read as errors: lower is better, in metres."""
    cols = [str(c) for c in medians.columns]
    return Columns(directions=dict.fromkeys(cols, "lower"), units=dict.fromkeys(cols, "m"))


def _new_start_section(
    tables: tuple[pd.DataFrame, pd.DataFrame],
    cases: dict[str, str],
    n_shapes: int,
    columns: dict[str, str],
    label: Callable[[str], str] = variant_label,
) -> list[str]:
    ranks, medians = tables
    count = {
        c: sum(1 for x in cases.values() if x == c) // max(n_shapes, 1) for c in NEW_START_CASES
    }
    lead = ranks.index[0]
    ratio = {
        v: medians.loc[v, "E_shape: start ring"] / medians.loc[v, "E_shape: demo start"]
        for v in medians.index
    }
    return [
        "## New start points\n",
        f"Per shape, {count['start_ring']} starts on a ring around the demo's start (goal: "
        f"the demo's) and {count['start_goal']} cases with start and goal displaced together, "
        "one of them a pure translation of both, which every variant reproduces exactly up to "
        "the translation (`tests/test_lasa_new_starts.py`; docs/method-scenarios.md §6). "
        "These cells count in the headline ranks and in every per-metric section below; here "
        "they are ranked alone "
        f"(1 = best). Best mean rank: {label(lead)} "
        f"({format_value(ranks.loc[lead, 'mean rank'], 3)}).\n",
        headline_table(ranks, columns, label),
        f"\nAlso as [CSV]({TABLES_DIR}/new_starts_ranks.csv), "
        f"[Markdown]({TABLES_DIR}/new_starts_ranks.md), "
        f"[LaTeX]({TABLES_DIR}/new_starts_ranks.tex).\n",
        "Median shape error and final goal error [m] over the cells at the demo's start and "
        "over each group of new starts. Median E_shape on the start ring / at the demo's start: "
        + ", ".join(f"{label(v)} {format_value(r, 3)}" for v, r in ratio.items())
        + ".\n",
        labelled_markdown(medians, median_columns(medians), digits=3, label=label),
        f"Table: [CSV]({TABLES_DIR}/new_starts_medians.csv), "
        f"[Markdown]({TABLES_DIR}/new_starts_medians.md), "
        f"[LaTeX]({TABLES_DIR}/new_starts_medians.tex).\n",
    ]


def build_lasa_report(
    run_dir: str | Path,
    out_dir: str | Path,
    ring: int = 4,
    n_shapes: int = 6,
    figure_variants: Sequence[str] | None = None,
) -> Path:
    """Write the LASA report of the LASA cells of results directory ``run_dir`` into ``out_dir``.

    Parameters
    ----------
    run_dir : path
        A results directory with LASA cells (``dmpbench run --suite lasa``, with
        ``--shapes`` or ``--scenario 'lasa_*'`` for a part of the suite); its other
        cells are not ranked (:mod:`dmpbench.reports.lasa_cells`).
    out_dir : path
        Report directory (created; its generated tables/ and figures/ files are replaced).
    ring : int
        Ring-goal index of the small-multiples figure.
    n_shapes : int
        Number of representative shapes drawn.
    figure_variants : sequence of str, optional
        ``--figure-variants``: the variants the small multiples draw (default: every
        ranked one; ``+name`` adds one; :class:`~dmpbench.reports.figures.FigureVariants`).

    Returns
    -------
    pathlib.Path
        The ``index.md`` written.

    Raises
    ------
    FileNotFoundError
        If ``run_dir`` lacks ``results.csv`` or ``meta.json``.
    ValueError
        If the run holds no LASA cell, or the results none of :data:`LASA_METRICS`.
    """
    run = open_run(run_dir)  # FileNotFoundError without meta.json
    names = lasa_scenarios(run)
    if not names:
        raise ValueError(
            f"{run_dir} holds no LASA cells (run them with dmpbench run --suite lasa, "
            "--shapes NAME,... or --scenario 'lasa_*')"
        )
    scenarios = {n: run.scenarios[n] for n in names}
    df = validated_results(run.results())
    df = df[df["scenario"].isin(set(names))].reset_index(drop=True)
    out = Path(out_dir)
    meta = run.meta
    listed = list(meta.get("variants", {})) or list(dict.fromkeys(df["variant"]))
    variants, left_out = variants_that_ran(meta, names, listed)
    ranked = [v for v in variants if is_ranked(v)]  # mp_dmp@defaults: in the tables, not ranked
    df = df[df["variant"].isin(set(variants))].reset_index(drop=True)
    styles = FigureVariants.parse(figure_variants).bind(variants, variant_labels(meta))
    present = set(df["metric"])
    chosen = [(m, t) for m, t, _ in LASA_METRICS if m in present]
    if not chosen:
        raise ValueError(
            f"the results hold none of the LASA metrics {[m for m, _, _ in LASA_METRICS]}"
        )
    columns = dict(LASA_COLUMNS)
    # the rows used below: the chosen metric rows and their families' NaN rows of
    # cells that did not run (so every cell of every variant is still counted)
    used = {m for m, _ in chosen} | {m.split(".", 1)[0] for m, _ in chosen}
    used |= {m for m in present if m.split(".", 1)[0] == "failure"}  # the verdicts
    df = df[df["metric"].isin(used)].reset_index(drop=True)
    out.mkdir(parents=True, exist_ok=True)
    clear_generated(out)  # the output set is exactly this report's (no stale tables/figures)
    tables_dir, figures_dir = out / TABLES_DIR, out / FIGURES_DIR
    if Path(run_dir).resolve() != out.resolve():
        shutil.copyfile(Path(run_dir) / RESULTS_FILE, out / RESULTS_FILE)
    (out / META_FILE).write_text(json.dumps(trimmed_meta(meta), indent=1))
    cases_of = {n: str(sc.extras.get("case", "other")) for n, sc in scenarios.items()}
    shape_of = scenario_shapes(scenarios)
    # the held-out demos are scored against another reference: their own section only
    is_heldout = df["scenario"].map(lambda n: cases_of.get(n) == HELDOUT_CASE).astype(bool)
    heldout_df, df = df[is_heldout].reset_index(drop=True), df[~is_heldout].reset_index(drop=True)

    rankings = write_rankings(df, tables_dir, [m for m, _ in chosen], variants, styles.label)
    sig = significance(df, chosen, shape_of, ranked, tables_dir, figures_dir)
    summary = rank_summary(rankings, ranked)
    write_labelled(
        summary,
        tables_dir / "ranks",
        rank_columns(summary, columns),
        "Rank per metric over the LASA sweep (1 = best)",
        label=styles.label,
    )
    sections = [
        _Section(
            m,
            t,
            rankings[m],
            box_plot(df, m, t, variants, figures_dir / f"box_{safe_file_stem(m)}.png", styles),
        )
        for m, t in chosen
    ]
    new_starts = new_start_tables(df, cases_of, [m for m, _ in chosen], ranked)
    new_sig = None
    if new_starts is not None:
        new = df[df["scenario"].map(lambda n: cases_of.get(n) in NEW_START_CASES).astype(bool)]
        new_sig = significance(new, chosen, shape_of, ranked, tables_dir, stem="new_starts_")
        write_labelled(
            new_starts[0],
            tables_dir / "new_starts_ranks",
            rank_columns(new_starts[0], columns),
            "Rank per metric over the LASA new-start cells (1 = best)",
            label=styles.label,
        )
        write_labelled(
            new_starts[1],
            tables_dir / "new_starts_medians",
            median_columns(new_starts[1]),
            "Median errors at the demo's start and at new starts (LASA)",
            label=styles.label,
        )
    heldout = heldout_tables(heldout_df, shape_of, ranked, tables_dir, figures_dir)
    shapes = representative_shapes(df, scenarios, n_shapes)
    path = figures_dir / f"shapes_ring{ring:02d}.png"
    multiples = small_multiples(run, df, shapes, styles.pick(variants), ring, path, styles)

    every = meta.get("cells", {})
    cells = {k: every[k] for n in names for v in variants if (k := f"{n}__{v}") in every}
    status = {
        s: sum(1 for c in cells.values() if c["status"] == s)
        for s in ("ok", "not_applicable", "failed")
    }
    shape_names = sorted({s for s in scenario_shapes(scenarios).values() if s})
    cases: dict[str, int] = {}
    for sc in scenarios.values():
        case = sc.extras.get("case", "other")
        cases[case] = cases.get(case, 0) + 1
    per_shape = ", ".join(f"{n // max(len(shape_names), 1)} {c}" for c, n in cases.items())
    parts = [
        "# LASA handwriting sweep: variants ranked per metric\n",
        f"{len(shape_names)} shapes × {len(scenarios) // max(len(shape_names), 1)} "
        f"scenarios ({per_shape} per shape) × {len(variants)} variants "
        f"({', '.join(f'`{v}`' for v in variants)}) = {len(cells)} cells: {status['ok']} ran, "
        f"{status['not_applicable']} not applicable, {status['failed']} failed. "
        f"Sweep wall time {duration(meta)} ({execution(meta)}).\n",
        *_left_out_note(left_out, len(meta.get("scenarios", {})) - len(names)),
        "This directory is generated by `dmpbench reproduce --suite lasa`; do not edit it by hand. "
        'Statistics per variant run over its cells with a value; "worst" is the cell value '
        "farthest in the bad direction; ranks order the mean badness "
        "(error, −LDLJ, |ratio − 1|).\n",
    ]
    parts += headline_section(sig, summary, columns, out)
    labels = {v: variant_label(v) for v in variants}
    chosen_rows = [m for m, _ in chosen]
    parts += families_section(df, cases_of, chosen_rows, ranked, columns, tables_dir, labels)
    if new_starts is not None:
        parts += _new_start_section(new_starts, cases_of, len(shape_names), columns, styles.label)
        if new_sig is not None:
            parts += [
                "Rank bands over the new-start cells alone (same tests, shapes as blocks; "
                f"[CSV]({TABLES_DIR}/new_starts_bands.csv)). "
                + friedman_line(new_sig, columns)
                + "\n",
                bands_markdown(new_sig, columns),
                "\nSupported differences "
                f"([new_starts_pairs.csv]({TABLES_DIR}/new_starts_pairs.csv)):\n",
                findings_markdown(new_sig, columns),
            ]
    if heldout is not None:
        parts += heldout_section(heldout, cases_of, len(shape_names), out)
    for sec in sections:
        stem = f"ranking_{safe_file_stem(sec.metric)}"
        parts.append(f"## {sec.title}\n")
        parts.append(
            f"`{sec.metric}` ({BETTER[direction(sec.metric)]}). "
            + (sec.figure.reading if sec.figure else "")
        )
        table_md = labelled_markdown(sec.table, ranking_columns(sec.metric), label=styles.label)
        parts.append("\n" + table_md)
        parts.append(
            f"Table: [CSV]({TABLES_DIR}/{stem}.csv), [Markdown]({TABLES_DIR}/{stem}.md), "
            f"[LaTeX]({TABLES_DIR}/{stem}.tex).\n"
        )
        if sec.figure is not None:
            parts.append(f"![{sec.title}]({relative_path(sec.figure.path, out)})\n")
    if multiples is not None:
        parts.append(f"## {multiples.title}\n")
        parts.append(multiples.reading + "\n")
        parts.append(f"![{multiples.title}]({relative_path(multiples.path, out)})\n")
    parts.append("## Provenance\n")
    parts.append(provenance(meta) + "\n")
    parts.append(
        f"Files: [results.csv]({RESULTS_FILE}) (tidy `scenario,variant,metric,value,note`; NaN "
        f"rows carry the reason), [meta.json]({META_FILE}) (code, packages, machine, run times).\n"
    )
    index = out / INDEX
    index.write_text("\n".join(parts), encoding="utf-8")
    return index
