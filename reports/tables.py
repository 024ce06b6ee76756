"""Table building blocks for the tidy results (``scenario, variant, metric, value, note``).

:func:`write_tables` writes, for every metric, a variant × scenario table as
CSV, Markdown and LaTeX (booktabs): the timing tables under a report's
``timings/`` (:mod:`dmpbench.reports.volatile`); the report's own tables are
:mod:`dmpbench.reports.metric_tables` and its first screen
:mod:`dmpbench.reports.verdict`.  A missing value prints as its state (``n/a``
does not apply, ``not reached``, ``failed``, ``timed out``, ``undefined``:
docs/run-directory.md §2); the Markdown tables list the notes explaining them
(e.g. "variant does not support via_points").  Row and column order is the order
of first appearance in ``results`` (the runner's order).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from .cells import NA, format_value, shown_value, states_like, to_csv_text

#: Columns of the runner's ``results.csv``.
REQUIRED_COLUMNS = ("scenario", "variant", "metric", "value", "note")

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
def validated_results(results: pd.DataFrame) -> pd.DataFrame:
    """A typed copy of tidy ``results``: the :data:`REQUIRED_COLUMNS` and ``state``.

    Names are text, ``value`` float (NaN where missing), ``note`` text; a missing
    value without a state gets ``n/a``, a number the state ``""``.

    Raises
    ------
    TypeError
        If ``results`` is not a DataFrame.
    ValueError
        If a required column is missing.
    """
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
    if "state" in results.columns:
        df["state"] = results["state"].fillna("").astype(str).to_numpy()
    else:  # a frame without states: every missing value is n/a
        df["state"] = ""
    df.loc[df["value"].isna() & (df["state"] == ""), "state"] = NA
    df.loc[df["value"].notna(), "state"] = ""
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
    df = validated_results(results)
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


def _state_pivot(df: pd.DataFrame, metric: str) -> pd.DataFrame:
    """The states of :func:`_pivot`'s cells: ``""`` for a value, ``n/a`` for a cell without row."""
    rows = list(dict.fromkeys(df["variant"]))
    cols = list(dict.fromkeys(df["scenario"]))
    sub = df[df["metric"] == metric]
    table = sub.pivot(index="variant", columns="scenario", values="state")
    return table.reindex(index=rows, columns=cols).astype(object).fillna(NA).astype(str)


def state_table(results: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Variant × scenario table of the states of ``metric`` (``""`` where it has a value).

    Parameters
    ----------
    results : pandas.DataFrame
        Tidy results (a ``state`` column as :func:`dmpbench.engine.store.read_results`
        gives; without one every missing value is ``n/a``).
    metric : str
        A value of the ``metric`` column.
    """
    df = validated_results(results)
    if metric not in set(df["metric"]):
        raise ValueError(f"metric '{metric}' not in results")
    return _state_pivot(df, metric)


# --------------------------------------------------------------------------- #
# formatting
# --------------------------------------------------------------------------- #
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


def to_markdown(table: pd.DataFrame, digits: int = 4, states: pd.DataFrame | None = None) -> str:
    """Markdown for a variant × scenario table (values via :func:`format_value`).

    ``states`` (:func:`state_table`) names the missing values; without it they print ``n/a``.
    """
    header = [str(table.index.name or ""), *map(str, table.columns)]
    rows = [
        [str(idx), *(shown_value(v, st, digits) for v, st in zip(row, st_row, strict=True))]
        for idx, row, st_row in zip(
            table.index, table.to_numpy(), states_like(table, states), strict=True
        )
    ]
    return markdown_grid(header, rows)


def _latex_value(value: float, digits: int, state: str = NA) -> str:
    if math.isnan(value):
        return latex_escape(state or NA)
    text = format_value(value, digits)
    if text in ("inf", "-inf"):
        return "$\\infty$" if text == "inf" else "$-\\infty$"
    return latex_escape(text)


def to_latex(
    table: pd.DataFrame,
    caption: str | None = None,
    label: str | None = None,
    digits: int = 4,
    states: pd.DataFrame | None = None,
) -> str:
    """A booktabs ``table`` environment for a variant × scenario table (names escaped).

    ``states`` (:func:`state_table`) names the missing values; without it they print ``n/a``.
    """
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
    for idx, row, st_row in zip(
        table.index, table.to_numpy(), states_like(table, states), strict=True
    ):
        cells = [
            latex_escape(idx),
            *(_latex_value(v, digits, st) for v, st in zip(row, st_row, strict=True)),
        ]
        lines.append(" & ".join(cells) + " \\\\")
    lines += ["\\bottomrule", "\\end{tabular}", "\\end{table}"]
    return "\n".join(lines) + "\n"


def describe_metric(metric: str) -> str:
    """``metric [units]: description`` from the metric registry, when registered."""
    try:
        from .. import metrics  # noqa: F401  (registers the built-in metrics)
        from ..metrics.registry import get

        m = get(metric.split(".", 1)[0])
    except (ImportError, ValueError):
        return metric
    units = f" [{m.units}]" if m.units else ""
    return f"{metric}{units}: {m.description}" if m.description else f"{metric}{units}"


def _notes(df: pd.DataFrame, metric: str) -> list[str]:
    """``- state (cells): note`` per distinct (state, note) of ``metric``'s missing values."""
    sub = df[(df["metric"] == metric) & df["value"].isna() & (df["note"] != "")]
    by_note: dict[tuple[str, str], list[str]] = {}
    for r in sub.itertuples():
        by_note.setdefault((str(r.state), str(r.note)), []).append(f"{r.variant} × {r.scenario}")
    return [f"- {state} ({', '.join(cells)}): {note}" for (state, note), cells in by_note.items()]


def safe_file_stem(metric: str) -> str:
    """``metric`` as a file stem: runs of other characters than ``[A-Za-z0-9._-]`` become ``_``."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", metric).strip("._") or "metric"


# --------------------------------------------------------------------------- #
# public writers
# --------------------------------------------------------------------------- #
def write_tables(
    results: pd.DataFrame, out_dir: Path, metrics: list[str] | None = None
) -> list[Path]:
    """Write ``<metric>.csv``, ``<metric>.md`` and ``<metric>.tex`` per metric.

    Parameters
    ----------
    results : pandas.DataFrame
        Tidy results with columns ``scenario, variant, metric, value, note``
        (the runner's ``results.csv``).
    out_dir : pathlib.Path
        Directory to write into (created if needed).  Existing files are
        overwritten but never deleted: a caller that owns the directory
        removes stale tables first (:func:`dmpbench.reports.report.build_report` does).
    metrics : list of str, optional
        Metric rows to tabulate (default: every one in ``results``, in order of
        appearance).

    Returns
    -------
    list of pathlib.Path
        The files written, three per metric (csv, md, tex).

    Raises
    ------
    ValueError
        If columns are missing, a (scenario, variant, metric) repeats or a
        requested metric is absent.
    """
    df = validated_results(results)
    present = list(dict.fromkeys(df["metric"]))
    names = present if metrics is None else list(dict.fromkeys(metrics))
    unknown = [m for m in names if m not in set(present)]
    if unknown:
        raise ValueError(f"metric(s) {unknown} not in results")
    stems: dict[str, str] = {}
    for m in names:
        stem = safe_file_stem(m)
        if stem in stems:
            raise ValueError(f"metrics '{stems[stem]}' and '{m}' map to one file name '{stem}'")
        stems[stem] = m
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for stem, m in stems.items():
        table, states = _pivot(df, m), _state_pivot(df, m)
        caption = describe_metric(m)
        csv_path = out / f"{stem}.csv"
        csv_path.write_text(to_csv_text(table, states), encoding="utf-8")
        md_path = out / f"{stem}.md"
        notes = _notes(df, m)
        md = f"### {_md_cell(caption)}\n\n" + to_markdown(table, states=states)
        if notes:
            md += "\n" + "\n".join(notes) + "\n"
        md_path.write_text(md, encoding="utf-8")
        tex_path = out / f"{stem}.tex"
        tex = to_latex(table, caption=caption, label=f"tab:{stem}", states=states)
        tex_path.write_text(tex, encoding="utf-8")
        written += [csv_path, md_path, tex_path]
    return written
