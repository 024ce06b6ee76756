"""Figures of the LASA report: per-metric box plots and small multiples of representative shapes.

Drawn on :class:`matplotlib.figure.Figure` objects (no pyplot, no backend
switch) from a :class:`dmpbench.engine.results.Run` and its tidy results.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ...engine.results import Run
from ...scenarios.scenario import Scenario
from ...variants.registry import is_ranked
from ..compare import direction
from ..lasa_rankings import BETTER, badness
from ..tables import format_value, validated_results
from .style import DEMO_STYLE, FigureResult, FigureVariants, builtin_label, save_figure

#: Metric row that picks the representative shapes of the small multiples.
SHAPE_METRIC = "shape_error.norm"
#: Log-scale a box plot of errors (ratios) when its positive values span more than this.
LOG_SPAN = {"lower": 100.0, "one": 10.0}
#: A path further than this many demo extents from the demo's box leaves the panel's view.
VIEW_FACTOR = 1.0


def variant_label(variant: str, styles: FigureVariants | None = None) -> str:
    """Legend label of ``variant``: from ``styles`` if given, else :data:`STYLES` or the name."""
    if styles is not None:
        return styles.label(variant)
    return builtin_label(variant)


def variant_colour(variant: str, styles: FigureVariants | None) -> Any:
    """Line colour of ``variant`` in ``styles`` (default: the built-in styles)."""
    return (styles or FigureVariants()).style(variant)["color"]


def box_plot(
    results: pd.DataFrame,
    metric: str,
    title: str,
    variants: Sequence[str],
    path: Path,
    styles: FigureVariants | None = None,
) -> FigureResult | None:
    """One box per variant of ``metric`` over the sweep (None when nothing has a value).

    ``styles`` gives the labels and colours of variants without a built-in style.
    """
    lbl = (styles or FigureVariants()).label
    df = validated_results(results)
    sub = df[(df["metric"] == metric) & np.isfinite(df["value"])]
    data = {v: sub.loc[sub["variant"] == v, "value"].to_numpy(dtype=float) for v in variants}
    data = {v: x for v, x in data.items() if x.size}
    if not data:
        return None
    how = direction(metric)
    names = list(data)
    fig = Figure(figsize=(1.5 * len(names) + 2.5, 4.2))
    ax = fig.subplots()
    box = ax.boxplot(
        [data[v] for v in names],
        patch_artist=True,
        widths=0.6,
        medianprops={"color": "black", "lw": 1.4},
        flierprops={"marker": ".", "markersize": 3, "alpha": 0.4},
    )
    for patch, v in zip(box["boxes"], names, strict=True):
        patch.set_facecolor(variant_colour(v, styles))
        patch.set_alpha(0.55)
    ax.set_xticks(range(1, len(names) + 1), [f"{lbl(v)}\n(n={data[v].size})" for v in names])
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
    ax.set_title(f"{title} -- {BETTER[how]}", fontsize=10)
    missing = [v for v in variants if v not in data]
    if missing:
        ax.set_xlabel(f"not applicable: {', '.join(lbl(v) for v in missing)}", fontsize=8)
    ax.grid(axis="y", alpha=0.3, which="both")
    fig.tight_layout()
    save_figure(fig, path)
    ranked = [v for v in names if is_ranked(v)] or names  # best/worst among the ranked
    med = {v: float(np.median(badness(data[v], how))) for v in ranked}
    best, worst = min(med, key=lambda v: (med[v], v)), max(med, key=lambda v: (med[v], v))
    stat = "median" if how != "one" else "median |r−1|"
    reading = (
        f"Best {stat}: {lbl(best)} ({format_value(med[best], 3)}); "
        f"worst: {lbl(worst)} ({format_value(med[worst], 3)})"
    )
    if how == "higher":
        reading = (
            f"Best median: {lbl(best)} ({format_value(-med[best], 3)}); "
            f"worst: {lbl(worst)} ({format_value(-med[worst], 3)})"
        )
    if missing:
        reading += f"; no value for {', '.join(lbl(v) for v in missing)} (not applicable)"
    return FigureResult(path, title, reading + ".")


def scenario_shapes(scenarios: Mapping[str, Scenario]) -> dict[str, str]:
    """LASA shape of every scenario, by scenario name (``""`` when it has none)."""
    return {name: str(sc.extras.get("shape", "")) for name, sc in scenarios.items()}


def representative_shapes(
    results: pd.DataFrame, scenarios: Mapping[str, Scenario], count: int = 6
) -> list[str]:
    """``count`` shapes spread from easiest to hardest by median :data:`SHAPE_METRIC`.

    The median runs over every cell of the shape (all scenarios and variants);
    the shapes at evenly spaced positions of that ordering are returned, easiest first.
    """
    df = validated_results(results)
    shape = scenario_shapes(scenarios)
    sub = df[(df["metric"] == SHAPE_METRIC) & np.isfinite(df["value"])].copy()
    sub["shape"] = sub["scenario"].map(shape)
    sub = sub[sub["shape"].astype(bool)]
    if sub.empty:
        return []
    med = sub.groupby("shape")["value"].median().sort_values(kind="stable")
    idx = np.unique(np.round(np.linspace(0, len(med) - 1, min(count, len(med)))).astype(int))
    return [str(med.index[i]) for i in idx]


def ring_scenario(scenarios: Mapping[str, Scenario], shape: str, ring: int) -> str | None:
    """Name of the ``ring``-th ring-goal scenario of ``shape`` in the run, if present."""
    for name, sc in scenarios.items():
        ex = sc.extras
        if ex.get("shape") == shape and ex.get("case") == "ring" and name.endswith(f"{ring:02d}"):
            return name
    return None


def small_multiples(
    run: Run,
    results: pd.DataFrame,
    shapes: Sequence[str],
    variants: Sequence[str],
    ring: int,
    path: Path,
    styles: FigureVariants | None = None,
) -> FigureResult | None:
    """Paths of every variant and the demo for ``shapes`` at ring goal ``ring`` (mm).

    ``styles`` gives the labels and styles of variants without a built-in one.
    """
    sel = styles or FigureVariants()
    lbl = sel.label
    found = [(s, ring_scenario(run.scenarios, s, ring)) for s in shapes]
    cases = [(s, name) for s, name in found if name is not None]
    if not cases:
        return None
    df = validated_results(results)
    err = df[df["metric"] == SHAPE_METRIC].set_index(["scenario", "variant"])["value"]
    ncol = min(3, len(cases))
    nrow = math.ceil(len(cases) / ncol)
    fig = Figure(figsize=(4.6 * ncol, 4.2 * nrow))
    axes = fig.subplots(nrow, ncol, squeeze=False)
    wins: dict[str, int] = {}
    for ax, (shape, name) in zip(axes.flat, cases, strict=False):
        sc = run.scenarios[name]
        demo = run.demo(name)
        y0 = 1e3 * sc.start(demo)
        goal = 1e3 * np.asarray(sc.goal, dtype=float)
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
            ax.plot(*path_mm.T, **sel.style(v))
            if np.all(path_mm >= lo - reach) and np.all(path_mm <= hi + reach):
                anchor = np.vstack([anchor, path_mm])
            else:
                off_view.append(
                    f"{lbl(v)} leaves the view (max |y| {np.abs(path_mm).max():.0f} mm)"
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
            title += f"  (lowest E_shape: {lbl(best)}, {1e3 * scores[best]:.2f} mm)"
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
    save_figure(fig, path)
    lead = max(wins, key=lambda v: (wins[v], v)) if wins else None
    reading = (
        f"Shapes {', '.join(s for s, _ in cases)} (easiest to hardest by median shape error "
        f"over the sweep) at ring goal #{ring}"
    )
    if lead is not None:
        reading += f"; the lowest shape error in {wins[lead]} of {len(cases)} panels: {lbl(lead)}"
    return FigureResult(path, f"Representative shapes at ring goal #{ring}", reading + ".")
