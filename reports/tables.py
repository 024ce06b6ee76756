"""Table building blocks for the tidy results (``scenario, variant, metric, value, note``).

Validation, the variant × scenario pivot (:func:`metric_table`), number
formatting and the Markdown and LaTeX (booktabs) renderers the reports share.
The report's own tables are :mod:`dmpbench.reports.verdict` (the first screen)
and :mod:`dmpbench.reports.metric_tables` (one table per metric).  Missing
values print as ``n/a``; row and column order is the order of first appearance
in ``results`` (the runner's order).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import pandas as pd

#: Columns of the runner's ``results.csv``.
REQUIRED_COLUMNS = ("scenario", "variant", "metric", "value", "note")
#: How missing values print.
NA = "n/a"

_LATEX_SPECIAL = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    # the report's Unicode symbols, for pdflatex
    "²": r"\textsuperscript{2}",
    "³": r"\textsuperscript{3}",
    "⁵": r"\textsuperscript{5}",
    "·": r"$\cdot$",
    "µ": r"$\mu$",
    "‖": r"$\|$",
    "−": r"$-$",
    "Δ": r"$\Delta$",
    "∫": r"$\int$",
    "×": r"$\times$",
    "ÿ": r"$\ddot{y}$",
    "→": r"$\to$",
    "↓": r"$\downarrow$",
    "↑": r"$\uparrow$",
}


# --------------------------------------------------------------------------- #
# validation and pivoting
# --------------------------------------------------------------------------- #
def _validated(results: pd.DataFrame) -> pd.DataFrame:
    if not isinstance(results, pd.DataFrame):
        raise TypeError(f"results must be a pandas DataFrame, got {type(results).__name__}")
    missing = [c for c in REQUIRED_COLUMNS if c not in results.columns]
    if missing:
        raise ValueError(f"results lack the column(s) {missing}; need {list(REQUIRED_COLUMNS)}")
    df = results.loc[:, list(REQUIRED_COLUMNS)].copy()
    for col in ("scenario", "variant", "metric"):
        df[col] = df[col].astype(str)
    df["value"] = pd.to_numeric(df["value"], errors="coerce").astype(float)
    df["note"] = df["note"].fillna("").astype(str)
    dup = df.duplicated(["scenario", "variant", "metric"], keep=False)
    if dup.any():
        first = df.loc[dup].iloc[0]
        raise ValueError(
            f"results have {int(dup.sum())} duplicate rows, e.g. scenario "
            f"'{first.scenario}', variant '{first.variant}', metric '{first.metric}'"
        )
    return df


def metric_table(results: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Variant × scenario table of ``metric`` (NaN where missing).

    Parameters
    ----------
    results : pandas.DataFrame
        Tidy results with columns ``scenario, variant, metric, value, note``.
    metric : str
        A value of the ``metric`` column (e.g. ``"goal_error.position"``).

    Returns
    -------
    pandas.DataFrame
        Index ``variant``, columns ``scenario``, in first-appearance order of
        all variants and scenarios in ``results``.
    """
    df = _validated(results)
    if metric not in set(df["metric"]):
        raise ValueError(f"metric '{metric}' not in results")
    return _pivot(df, metric)


def _pivot(df: pd.DataFrame, metric: str) -> pd.DataFrame:
    rows = list(dict.fromkeys(df["variant"]))
    cols = list(dict.fromkeys(df["scenario"]))
    sub = df[df["metric"] == metric]
    table = sub.pivot(index="variant", columns="scenario", values="value")
    table = table.reindex(index=rows, columns=cols).astype(float)
    table.index.name, table.columns.name = "variant", "scenario"
    return table


# --------------------------------------------------------------------------- #
# formatting
# --------------------------------------------------------------------------- #
def format_value(value: float, digits: int = 4) -> str:
    """``digits`` significant digits; integers without decimals; NaN as ``n/a``."""
    v = float(value)
    if math.isnan(v):
        return NA
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == int(v) and abs(v) < 1e6:
        return str(int(v))
    return f"{v:.{digits}g}"


def latex_escape(text: str) -> str:
    """Escape LaTeX special characters in ``text``."""
    return "".join(_LATEX_SPECIAL.get(ch, ch) for ch in str(text))


def _md_cell(text: str) -> str:
    return str(text).replace("|", r"\|").replace("\n", " ")


def markdown_grid(
    header: Sequence[str], rows: Sequence[Sequence[str]], n_label: int = 1, n_text: int = 0
) -> str:
    """A GitHub Markdown table: values right-aligned, labels and text left-aligned.

    The first ``n_label`` and the last ``n_text`` columns are left-aligned
    (labels, words), the others right-aligned (values).
    """
    if any(len(r) != len(header) for r in rows):
        raise ValueError("every row needs one cell per header column")
    n = len(header)
    align = [":---" if i < n_label or i >= n - n_text else "---:" for i in range(n)]
    lines = [
        "| " + " | ".join(_md_cell(h) for h in header) + " |",
        "| " + " | ".join(align) + " |",
    ]
    lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def to_markdown(table: pd.DataFrame, digits: int = 4) -> str:
    """Markdown for a variant × scenario table (values via :func:`format_value`)."""
    header = [str(table.index.name or ""), *map(str, table.columns)]
    rows = [
        [str(idx), *(format_value(v, digits) for v in row)]
        for idx, row in zip(table.index, table.to_numpy(), strict=True)
    ]
    return markdown_grid(header, rows)


def _latex_value(value: float, digits: int) -> str:
    text = format_value(value, digits)
    if text in ("inf", "-inf"):
        return "$\\infty$" if text == "inf" else "$-\\infty$"
    return latex_escape(text)


def to_latex(
    table: pd.DataFrame, caption: str | None = None, label: str | None = None, digits: int = 4
) -> str:
    """A booktabs ``table`` environment for a variant × scenario table (names escaped)."""
    ncol = len(table.columns)
    lines = ["\\begin{table}[ht]", "\\centering"]
    if caption:
        lines.append(f"\\caption{{{latex_escape(caption)}}}")
    if label:
        lines.append(f"\\label{{{label}}}")
    lines += [
        f"\\begin{{tabular}}{{l{'r' * ncol}}}",
        "\\toprule",
        " & ".join([latex_escape(str(table.index.name or "")), *map(latex_escape, table.columns)])
        + " \\\\",
        "\\midrule",
    ]
    for idx, row in zip(table.index, table.to_numpy(), strict=True):
        cells = [latex_escape(idx), *(_latex_value(v, digits) for v in row)]
        lines.append(" & ".join(cells) + " \\\\")
    lines += ["\\bottomrule", "\\end{tabular}", "\\end{table}"]
    return "\n".join(lines) + "\n"


def _describe(metric: str) -> str:
    """``metric [units]: description`` from the metric registry, when registered."""
    try:
        from .. import metrics  # noqa: F401  (registers the built-in metrics)
        from ..metrics.registry import get

        m = get(metric.split(".", 1)[0])
    except (ImportError, ValueError):
        return metric
    units = f" [{m.units}]" if m.units else ""
    return f"{metric}{units}: {m.description}" if m.description else f"{metric}{units}"


def _safe_stem(metric: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", metric).strip("._") or "metric"
