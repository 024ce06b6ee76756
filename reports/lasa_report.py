"""The LASA sweep report: the variants ranked per metric over the whole sweep.

``build_lasa_report(run_dir, out_dir)`` reads a results directory of the
``lasa`` suite (``results.csv``, ``meta.json``, the trajectory CSVs) and writes::

    out_dir/index.md                    headline ranks, one section per metric, figures
    out_dir/results.csv                 copy of the run's tidy results
    out_dir/meta.json                   provenance (code, packages, machine, run times,
                                        variants, cell status counts)
    out_dir/tables/ranking_<metric>.*   ranking per metric (.csv, .md, .tex)
    out_dir/tables/ranks.*              rank of every variant on every metric
    out_dir/figures/box_<metric>.png    distribution over the sweep, one box per variant
    out_dir/figures/shapes_ring<k>.png  representative shapes at one ring goal

Statistics of a metric for a variant run over the cells where it has a value
(NaN rows -- not applicable, e.g. a via-point for a variant without via-point
support -- are counted, not averaged).  "Better" follows
:func:`dmpbench.reports.compare.direction`: errors are better low, LDLJ high, ratios to
the demonstration close to 1.  Variants are ranked by the mean *badness*
(``value``, ``-value`` or ``|value - 1|``), ties broken by the median badness;
"worst" is the cell value of largest badness.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..scenarios.runner import META_FILE, RESULTS_FILE
from .compare import direction
from .figures import DEMO_STYLE, STYLES, FigureResult, RunData, _save, _style
from .report import clear_generated, provenance, read_results
from .tables import (
    _describe,
    _safe_stem,
    _validated,
    format_value,
    markdown_grid,
    to_latex,
    to_markdown,
)

INDEX = "index.md"
TABLES_DIR = "tables"
FIGURES_DIR = "figures"

#: (metric row, title, headline column) ranked and plotted, in report order.
LASA_METRICS: tuple[tuple[str, str, str], ...] = (
    ("goal_error.position", "final goal error ‖y_end − g‖ [m]", "goal"),
    ("via_point_error.max", "via-point distance [m]", "via-point"),
    ("shape_error.norm", "shape error E_shape [m]", "E_shape"),
    ("rmse_demo.norm", "RMSE to the demo [m]", "RMSE"),
    ("dtw_coarse", "DTW distance to the demo [m]", "DTW"),
    ("frechet_coarse", "Fréchet distance to the demo [m]", "Fréchet"),
    ("amplitude_ratio.overscaling", "overscaling O", "O"),
    ("peak_velocity_ratio.ratio", "peak velocity ratio", "v_max"),
    ("peak_acceleration_ratio.ratio", "peak acceleration ratio", "a_max"),
    ("jerk.ldlj", "smoothness LDLJ", "LDLJ"),
)
#: Metric row that picks the representative shapes of the small multiples.
SHAPE_METRIC = "shape_error.norm"
#: Log-scale a box plot of errors (ratios) when its positive values span more than this.
LOG_SPAN = {"lower": 100.0, "one": 10.0}
#: A path further than this many demo extents from the demo's box leaves the panel's view.
VIEW_FACTOR = 1.0

_BETTER = {"lower": "lower is better", "higher": "higher is better", "one": "closest to 1 is best"}


# --------------------------------------------------------------------------- #
# rankings
# --------------------------------------------------------------------------- #
def badness(values: np.ndarray | pd.Series, how: str) -> np.ndarray:
    """How bad values are for a metric of direction ``how`` (``lower``/``higher``/``one``)."""
    v = np.asarray(values, dtype=float)
    if how == "lower":
        return v
    if how == "higher":
        return -v
    if how == "one":
        return np.abs(v - 1.0)
    raise ValueError(f"unknown direction {how!r} (use 'lower', 'higher' or 'one')")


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
        without any value), ``mean``, ``median``, ``worst``, ``mean |r-1|``
        (only for ratios, the ranking key), ``cells`` (values averaged) and
        ``n/a`` (NaN rows).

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
    df = _validated(results)
    if metric not in set(df["metric"]):
        raise ValueError(f"metric '{metric}' not in results")
    how = direction(metric)
    names = list(variants) if variants is not None else list(dict.fromkeys(df["variant"]))
    n_cells = df.groupby("variant")["scenario"].nunique()
    sub = df[df["metric"] == metric]
    rows: dict[str, dict[str, float]] = {}
    keys: dict[str, tuple[float, float]] = {}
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
            keys[v] = (float(bad.mean()), float(np.median(bad)))
        row["cells"] = float(ok.size)
        row["n/a"] = float(n_cells.get(v, 0) - ok.size)
        rows[v] = row
    order = sorted(keys, key=lambda v: (*keys[v], v))
    ranked = order + [v for v in names if v not in keys]
    table = pd.DataFrame.from_dict(rows, orient="index").reindex(ranked)
    table.insert(0, "rank", [float(order.index(v) + 1) if v in keys else math.nan for v in ranked])
    table.index.name = "variant"
    return table


def write_rankings(
    results: pd.DataFrame, out_dir: Path, metrics: Sequence[str], variants: Sequence[str]
) -> dict[str, pd.DataFrame]:
    """Write ``ranking_<metric>.csv/.md/.tex`` for every metric; return the tables."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tables: dict[str, pd.DataFrame] = {}
    for m in metrics:
        table = ranking(results, m, variants)
        stem = f"ranking_{_safe_stem(m)}"
        caption = f"Ranking over the LASA sweep ({_BETTER[direction(m)]}) -- {_describe(m)}"
        table.to_csv(out / f"{stem}.csv", na_rep="n/a", float_format="%.10g")
        md = f"### {caption}\n\n" + to_markdown(table)
        (out / f"{stem}.md").write_text(md, encoding="utf-8")
        (out / f"{stem}.tex").write_text(
            to_latex(table, caption=caption, label=f"tab:lasa_{stem}"), encoding="utf-8"
        )
        tables[m] = table
    return tables


def rank_summary(rankings: dict[str, pd.DataFrame], variants: Sequence[str]) -> pd.DataFrame:
    """Variant x metric table of ranks plus the mean rank (NaN ranks skipped), best first."""
    table = pd.DataFrame(
        {m: t["rank"].reindex(list(variants)) for m, t in rankings.items()}, index=list(variants)
    )
    table["mean rank"] = table.mean(axis=1, skipna=True)
    table = table.sort_values(["mean rank"], kind="stable")
    table.index.name = "variant"
    return table


# --------------------------------------------------------------------------- #
# figures
# --------------------------------------------------------------------------- #
def _label(variant: str) -> str:
    return str(STYLES.get(variant, {}).get("label", variant))


def _colour(variant: str, k: int) -> Any:
    return STYLES.get(variant, {}).get("color", f"C{k}")


def box_plot(
    results: pd.DataFrame, metric: str, title: str, variants: Sequence[str], path: Path
) -> FigureResult | None:
    """One box per variant of ``metric`` over the sweep (None when nothing has a value)."""
    df = _validated(results)
    sub = df[(df["metric"] == metric) & np.isfinite(df["value"])]
    data = {v: sub.loc[sub["variant"] == v, "value"].to_numpy(dtype=float) for v in variants}
    data = {v: x for v, x in data.items() if x.size}
    if not data:
        return None
    how = direction(metric)
    names = list(data)
    fig, ax = plt.subplots(figsize=(1.5 * len(names) + 2.5, 4.2))
    box = ax.boxplot(
        [data[v] for v in names],
        patch_artist=True,
        widths=0.6,
        medianprops={"color": "black", "lw": 1.4},
        flierprops={"marker": ".", "markersize": 3, "alpha": 0.4},
    )
    for k, (patch, v) in enumerate(zip(box["boxes"], names, strict=True)):
        patch.set_facecolor(_colour(v, k))
        patch.set_alpha(0.55)
    ax.set_xticks(range(1, len(names) + 1), [f"{_label(v)}\n(n={data[v].size})" for v in names])
    allv = np.concatenate(list(data.values()))
    pos = allv[allv > 0]
    span = LOG_SPAN.get(how)
    if span is not None and pos.size and pos.max() > span * pos.min():
        if pos.size == allv.size:
            ax.set_yscale("log")
        else:  # zeros (e.g. no motion for g = y0): linear around 0, logarithmic above
            ax.set_yscale("symlog", linthresh=float(pos.min()), linscale=0.3)
            ax.set_ylim(bottom=0.0, top=2.0 * float(pos.max()))
    if how == "one":
        ax.axhline(1.0, color="tab:green", lw=1.0, ls="--", label="demo (1)")
        ax.legend(loc="best", fontsize=8)
    ax.set_ylabel(metric)
    ax.set_title(f"{title} -- {_BETTER[how]}", fontsize=10)
    missing = [v for v in variants if v not in data]
    if missing:
        ax.set_xlabel(f"not applicable: {', '.join(_label(v) for v in missing)}", fontsize=8)
    ax.grid(axis="y", alpha=0.3, which="both")
    fig.tight_layout()
    _save(fig, path)
    med = {v: float(np.median(badness(data[v], how))) for v in names}
    best, worst = min(med, key=lambda v: (med[v], v)), max(med, key=lambda v: (med[v], v))
    stat = "median" if how != "one" else "median |r−1|"
    reading = (
        f"Best {stat}: {_label(best)} ({format_value(med[best], 3)}); "
        f"worst: {_label(worst)} ({format_value(med[worst], 3)})"
    )
    if how == "higher":
        reading = (
            f"Best median: {_label(best)} ({format_value(-med[best], 3)}); "
            f"worst: {_label(worst)} ({format_value(-med[worst], 3)})"
        )
    if missing:
        reading += f"; no value for {', '.join(_label(v) for v in missing)} (not applicable)"
    return FigureResult(path, title, reading + ".")


def _shape_of(meta: dict[str, Any]) -> dict[str, str]:
    return {
        name: str(sc.get("extras", {}).get("shape", ""))
        for name, sc in meta.get("scenarios", {}).items()
    }


def representative_shapes(results: pd.DataFrame, meta: dict[str, Any], count: int = 6) -> list[str]:
    """``count`` shapes spread from easiest to hardest by median :data:`SHAPE_METRIC`.

    The median runs over every cell of the shape (all scenarios and variants);
    the shapes at evenly spaced positions of that ordering are returned, easiest first.
    """
    df = _validated(results)
    shape = _shape_of(meta)
    sub = df[(df["metric"] == SHAPE_METRIC) & np.isfinite(df["value"])].copy()
    sub["shape"] = sub["scenario"].map(shape)
    sub = sub[sub["shape"].astype(bool)]
    if sub.empty:
        return []
    med = sub.groupby("shape")["value"].median().sort_values(kind="stable")
    idx = np.unique(np.round(np.linspace(0, len(med) - 1, min(count, len(med)))).astype(int))
    return [str(med.index[i]) for i in idx]


def ring_scenario(meta: dict[str, Any], shape: str, ring: int) -> str | None:
    """Name of the ``ring``-th ring-goal scenario of ``shape`` in the run, if present."""
    for name, sc in meta.get("scenarios", {}).items():
        ex = sc.get("extras", {})
        if ex.get("shape") == shape and ex.get("case") == "ring" and name.endswith(f"{ring:02d}"):
            return name
    return None


def small_multiples(
    run: RunData,
    results: pd.DataFrame,
    shapes: Sequence[str],
    variants: Sequence[str],
    ring: int,
    path: Path,
) -> FigureResult | None:
    """Paths of every variant and the demo for ``shapes`` at ring goal ``ring`` (mm)."""
    cases = [(s, ring_scenario(run.meta, s, ring)) for s in shapes]
    cases = [(s, name) for s, name in cases if name is not None]
    if not cases:
        return None
    df = _validated(results)
    err = df[df["metric"] == SHAPE_METRIC].set_index(["scenario", "variant"])["value"]
    ncol = min(3, len(cases))
    nrow = math.ceil(len(cases) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 4.2 * nrow), squeeze=False)
    wins: dict[str, int] = {}
    for ax, (shape, name) in zip(axes.flat, cases, strict=False):
        sc = run.scenarios[name]
        demo = run.demo(name)
        y0 = 1e3 * np.asarray(sc.get("y0") or demo.y0, dtype=float)
        goal = 1e3 * np.asarray(sc["goal"], dtype=float)
        anchor = np.vstack([1e3 * demo.y, y0, goal])
        lo, hi = anchor.min(axis=0), anchor.max(axis=0)
        reach = VIEW_FACTOR * float(np.max(hi - lo))
        ax.plot(*(1e3 * demo.y.T), **DEMO_STYLE)
        scores, off_view = {}, []
        for v in variants:
            tr = run.trajectory(name, v)
            if tr is None:
                continue
            path_mm = 1e3 * tr.y
            ax.plot(*path_mm.T, **_style(v, label=_label(v)))
            if np.all(path_mm >= lo - reach) and np.all(path_mm <= hi + reach):
                anchor = np.vstack([anchor, path_mm])
            else:
                off_view.append(
                    f"{_label(v)} leaves the view (max |y| {np.abs(path_mm).max():.0f} mm)"
                )
            e = float(err.get((name, v), math.nan))
            if math.isfinite(e):
                scores[v] = e
        ax.plot(*y0, "ko", ms=5, label="start")
        ax.plot(*(1e3 * demo.goal), "x", color="tab:green", ms=8, mew=2, label="demo goal")
        ax.plot(*goal, "k*", ms=11, label="new goal g")
        lo, hi = anchor.min(axis=0), anchor.max(axis=0)
        pad = 0.06 * float(np.max(hi - lo)) + 1e-9
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        if off_view:
            ax.text(
                0.02,
                0.02,
                "\n".join(off_view),
                transform=ax.transAxes,
                fontsize=7,
                va="bottom",
                bbox={"fc": "white", "alpha": 0.8, "lw": 0},
            )
        title = shape
        if scores:
            best = min(scores, key=lambda v: (scores[v], v))
            wins[best] = wins.get(best, 0) + 1
            title += f"  (lowest E_shape: {_label(best)}, {1e3 * scores[best]:.2f} mm)"
        ax.set_title(title, fontsize=9)
        ax.set_aspect("equal", adjustable="box")
        ax.grid(alpha=0.3)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
    for ax in list(axes.flat)[len(cases) :]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=9)
    fig.suptitle(f"LASA shapes, easiest to hardest by median E_shape; ring goal #{ring}")
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    _save(fig, path)
    lead = max(wins, key=lambda v: (wins[v], v)) if wins else None
    reading = (
        f"Shapes {', '.join(s for s, _ in cases)} (easiest to hardest by median shape error "
        f"over the sweep) at ring goal #{ring}"
    )
    if lead is not None:
        reading += (
            f"; the lowest shape error in {wins[lead]} of {len(cases)} panels: {_label(lead)}"
        )
    return FigureResult(path, f"Representative shapes at ring goal #{ring}", reading + ".")


# --------------------------------------------------------------------------- #
# the report
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class _Section:
    metric: str
    title: str
    table: pd.DataFrame
    figure: FigureResult | None


def _trimmed_meta(meta: dict[str, Any]) -> dict[str, Any]:
    """Provenance without the per-scenario and per-cell details (kept in the run's meta.json)."""
    status: dict[str, int] = {}
    for rec in meta.get("cells", {}).values():
        status[rec["status"]] = status.get(rec["status"], 0) + 1
    runs = [{k: v for k, v in r.items() if k != "computed_cells"} for r in meta.get("runs", [])]
    keep = ("code", "packages", "machine", "started", "finished", "variants")
    out = {k: meta[k] for k in keep if k in meta}
    out.update(runs=runs, n_scenarios=len(meta.get("scenarios", {})), cell_status=status)
    return out


def _duration(meta: dict[str, Any]) -> str:
    """The sweep's wall time from the last run record (1 s resolution)."""
    import datetime as dt

    runs = meta.get("runs") or []
    try:
        a = dt.datetime.fromisoformat(runs[-1]["started"])
        b = dt.datetime.fromisoformat(runs[-1]["finished"])
    except (IndexError, KeyError, TypeError, ValueError):
        return "unknown"
    return f"{(b - a).total_seconds():.0f} s"


def _execution(meta: dict[str, Any]) -> str:
    """``executor local, jobs 2`` from the last run record."""
    last = (meta.get("runs") or [{}])[-1]
    return ", ".join(f"{k} {last[k]}" for k in ("executor", "jobs") if k in last) or "n/a"


def _rel(path: Path, root: Path) -> str:
    return path.resolve().relative_to(root.resolve()).as_posix()


def _headline(summary: pd.DataFrame, columns: dict[str, str]) -> str:
    header = ["variant", *(columns[m] for m in summary.columns[:-1]), "mean rank"]
    rows = [
        [f"{_label(v)} (`{v}`)", *(format_value(x, 3) for x in row)]
        for v, row in zip(summary.index, summary.to_numpy(), strict=True)
    ]
    return markdown_grid(header, rows)


def build_lasa_report(
    run_dir: str | Path, out_dir: str | Path, ring: int = 4, n_shapes: int = 6
) -> Path:
    """Write the LASA report of results directory ``run_dir`` into ``out_dir``.

    Parameters
    ----------
    run_dir : path
        A results directory of the ``lasa`` suite (``dmpbench run --suite lasa``).
    out_dir : path
        Report directory (created; its generated tables/ and figures/ files are replaced).
    ring : int
        Ring-goal index of the small-multiples figure.
    n_shapes : int
        Number of representative shapes drawn.

    Returns
    -------
    pathlib.Path
        The ``index.md`` written.

    Raises
    ------
    FileNotFoundError
        If ``run_dir`` lacks ``results.csv`` or ``meta.json``.
    ValueError
        If the results hold none of :data:`LASA_METRICS`.
    """
    run = RunData(run_dir)  # FileNotFoundError without meta.json
    df = _validated(read_results(run_dir))
    out = Path(out_dir)
    meta = run.meta
    variants = list(meta.get("variants", {})) or list(dict.fromkeys(df["variant"]))
    present = set(df["metric"])
    chosen = [(m, t) for m, t, _ in LASA_METRICS if m in present]
    if not chosen:
        raise ValueError(
            f"the results hold none of the LASA metrics {[m for m, _, _ in LASA_METRICS]}"
        )
    columns = {m: c for m, _, c in LASA_METRICS}
    # the rows used below: the chosen metric rows and their families' NaN rows of
    # cells that did not run (so every cell of every variant is still counted)
    used = {m for m, _ in chosen} | {m.split(".", 1)[0] for m, _ in chosen}
    df = df[df["metric"].isin(used)].reset_index(drop=True)
    out.mkdir(parents=True, exist_ok=True)
    clear_generated(out)  # the output set is exactly this report's (no stale tables/figures)
    tables_dir, figures_dir = out / TABLES_DIR, out / FIGURES_DIR
    if Path(run_dir).resolve() != out.resolve():
        shutil.copyfile(Path(run_dir) / RESULTS_FILE, out / RESULTS_FILE)
    (out / META_FILE).write_text(json.dumps(_trimmed_meta(meta), indent=1))

    rankings = write_rankings(df, tables_dir, [m for m, _ in chosen], variants)
    summary = rank_summary(rankings, variants)
    summary.to_csv(tables_dir / "ranks.csv", na_rep="n/a", float_format="%.10g")
    (tables_dir / "ranks.md").write_text(to_markdown(summary), encoding="utf-8")
    (tables_dir / "ranks.tex").write_text(
        to_latex(summary, caption="Rank per metric over the LASA sweep", label="tab:lasa_ranks"),
        encoding="utf-8",
    )
    sections = [
        _Section(
            m,
            t,
            rankings[m],
            box_plot(df, m, t, variants, figures_dir / f"box_{_safe_stem(m)}.png"),
        )
        for m, t in chosen
    ]
    shapes = representative_shapes(df, meta, n_shapes)
    multiples = small_multiples(
        run, df, shapes, variants, ring, figures_dir / f"shapes_ring{ring:02d}.png"
    )

    cells = meta.get("cells", {})
    status = {
        s: sum(1 for c in cells.values() if c["status"] == s)
        for s in ("ok", "not_applicable", "failed")
    }
    shape_names = sorted({s for s in _shape_of(meta).values() if s})
    cases: dict[str, int] = {}
    for sc in meta.get("scenarios", {}).values():
        case = sc.get("extras", {}).get("case", "other")
        cases[case] = cases.get(case, 0) + 1
    per_shape = ", ".join(f"{n // max(len(shape_names), 1)} {c}" for c, n in cases.items())
    parts = [
        "# LASA handwriting sweep: variants ranked per metric\n",
        f"{len(shape_names)} shapes × {len(meta.get('scenarios', {})) // max(len(shape_names), 1)} "
        f"scenarios ({per_shape} per shape) × {len(variants)} variants "
        f"({', '.join(f'`{v}`' for v in variants)}) = {len(cells)} cells: {status['ok']} ran, "
        f"{status['not_applicable']} not applicable, {status['failed']} failed. "
        f"Sweep wall time {_duration(meta)} ({_execution(meta)}).\n",
        "This directory is generated by `dmpbench reproduce --suite lasa`; do not edit it by hand. "
        'Statistics per variant run over its cells with a value; "worst" is the cell value '
        "farthest in the bad direction; ranks order the mean badness "
        "(error, −LDLJ, |ratio − 1|).\n",
        "## Headline: rank per metric (1 = best)\n",
        "Mean rank over the metrics a variant has values for (the via-point rank only for "
        "variants with via-point support).\n",
        _headline(summary, columns),
        f"\nAlso as [CSV]({TABLES_DIR}/ranks.csv), [Markdown]({TABLES_DIR}/ranks.md), "
        f"[LaTeX]({TABLES_DIR}/ranks.tex).\n",
    ]
    for sec in sections:
        stem = f"ranking_{_safe_stem(sec.metric)}"
        parts.append(f"## {sec.title}\n")
        parts.append(
            f"`{sec.metric}` ({_BETTER[direction(sec.metric)]}). "
            + (sec.figure.reading if sec.figure else "")
        )
        parts.append("\n" + to_markdown(sec.table))
        parts.append(
            f"Table: [CSV]({TABLES_DIR}/{stem}.csv), [Markdown]({TABLES_DIR}/{stem}.md), "
            f"[LaTeX]({TABLES_DIR}/{stem}.tex).\n"
        )
        if sec.figure is not None:
            parts.append(f"![{sec.title}]({_rel(sec.figure.path, out)})\n")
    if multiples is not None:
        parts.append(f"## {multiples.title}\n")
        parts.append(multiples.reading + "\n")
        parts.append(f"![{multiples.title}]({_rel(multiples.path, out)})\n")
    parts.append("## Provenance\n")
    parts.append(provenance(meta) + "\n")
    parts.append(
        f"Files: [results.csv]({RESULTS_FILE}) (tidy `scenario,variant,metric,value,note`; NaN "
        f"rows carry the reason), [meta.json]({META_FILE}) (code, packages, machine, run times).\n"
    )
    index = out / INDEX
    index.write_text("\n".join(parts), encoding="utf-8")
    return index
