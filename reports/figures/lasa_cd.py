"""Critical-difference diagrams of the LASA report (one per headline metric).

The mean ranks over the shapes on one axis (1 = best); variants that the post-hoc test
cannot tell apart are joined by a bar (``scikit_posthocs.critical_difference_diagram``,
drawn on a :class:`matplotlib.figure.Figure`, no pyplot state used).  Definitions:
:mod:`dmpbench.reports.lasa_statistics`.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from ..lasa_statistics import ALPHA, MetricStatistics
from ..tables import format_value
from .lasa import variant_colour, variant_label
from .style import FigureResult, save_figure


def cd_diagram(st: MetricStatistics, title: str, path: Path) -> FigureResult | None:
    """The critical-difference diagram of ``st`` (None with fewer than two variants).

    Parameters
    ----------
    st : MetricStatistics
        One metric's analysis (:func:`dmpbench.reports.lasa_statistics.metric_statistics`).
    title : str
        The metric's title.
    path : pathlib.Path
        The PNG to write.
    """
    if len(st.mean_ranks) < 2:
        return None
    import scikit_posthocs as sp  # heavy (statsmodels, seaborn): only when drawing

    labels = {v: variant_label(str(v)) for v in st.mean_ranks.index}
    ranks = st.mean_ranks.rename(index=labels)
    sig = st.p_values.rename(index=labels, columns=labels)
    colours = {labels[v]: variant_colour(str(v), None) for v in st.mean_ranks.index}
    fig = Figure(figsize=(8.0, 1.2 + 0.32 * len(ranks)))
    ax = fig.subplots()
    sp.critical_difference_diagram(
        ranks, sig, alpha=ALPHA, ax=ax, color_palette=colours, label_props={"fontsize": 8}
    )
    p = "n/a" if st.p_value != st.p_value else format_value(st.p_value, 3)
    ax.set_title(
        f"{title}: mean rank over {st.n_blocks} shapes ({st.test} p = {p}; "
        f"bars join variants not told apart at {ALPHA})",
        fontsize=9,
        pad=22,
    )
    fig.tight_layout()
    save_figure(fig, path)
    lead = str(st.mean_ranks.index[0])
    tied = [str(v) for v in st.mean_ranks.index[1:] if not st.significant(lead, str(v))]
    reading = (
        f"Best mean rank: {variant_label(lead)} ({format_value(float(st.mean_ranks.iloc[0]), 3)}); "
        + (
            "not told apart from it: " + ", ".join(variant_label(v) for v in tied)
            if tied
            else "significantly better than every other variant"
        )
    )
    return FigureResult(path, f"{title}: critical difference", reading + ".")
