"""The LASA report's tables as readers see them: labels, directions, units, the best in bold.

A LASA table is a pandas frame indexed by variant id.  Its CSV keeps the ids and raw
numbers (for scripts); its Markdown and LaTeX give each variant its label
(``DMP++ (`dmp_pp`)``), each column a direction arrow and unit (``median ↓ [m]``) and
mark the best value of every column that has a direction in bold (ties within 1e-12
relative are all marked).  A column without a direction (a count of cells) has neither
arrow nor mark.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..metrics.registry import badness
from ..variants.registry import is_ranked
from .figures.style import builtin_label
from .metric_tables import LATEX_ARROWS
from .tables import format_value, latex_escape, markdown_grid
from .verdict import ARROWS


@dataclass(frozen=True)
class Columns:
    """How a table's columns read: direction, unit and display title per column.

    Attributes
    ----------
    directions : mapping
        Column -> ``"lower"``, ``"higher"`` or ``"one"``; columns not listed have no
        direction (no arrow, no bold).
    units : mapping
        Column -> unit (``"m"``); columns not listed have none.
    titles : mapping
        Column -> header text (default: the column name).
    """

    directions: Mapping[str, str] = field(default_factory=dict)
    units: Mapping[str, str] = field(default_factory=dict)
    titles: Mapping[str, str] = field(default_factory=dict)

    def header(self, column: str, arrows: Mapping[str, str] = ARROWS) -> str:
        """``title arrow [unit]`` of ``column`` (parts that do not apply left out)."""
        text = str(self.titles.get(column, column))
        how = self.directions.get(column)
        if how is not None:
            text += f" {arrows[how]}"
        u = self.units.get(column, "")
        return f"{text} [{u}]" if u else text


def best_rows(table: pd.DataFrame, columns: Columns) -> dict[str, set[int]]:
    """Column -> positions of the rows holding its best value (columns with a direction).

    Values within 1e-12 (relative) of the best one tie with it: they differ by rounding.

    Only ranked variants can hold the best value: an unranked entry such as
    ``mp_dmp@defaults`` (:func:`dmpbench.variants.registry.is_ranked`) is never marked.
    """
    out: dict[str, set[int]] = {}
    ranked = np.array([is_ranked(str(v)) for v in table.index], dtype=bool)
    for col, how in columns.directions.items():
        if col not in table.columns:
            continue
        vals = pd.to_numeric(table[col], errors="coerce").to_numpy(dtype=float)
        ok = np.isfinite(vals) & ranked
        if not ok.any():
            out[col] = set()
            continue
        bad = np.asarray(badness(vals, how), dtype=float)
        top = float(np.min(bad[ok]))
        out[col] = {int(i) for i in np.flatnonzero(ok) if bad[i] <= top + 1e-12 * abs(top)}
    return out


def _cell(value: object, digits: int) -> str:
    if isinstance(value, str):
        return value
    x = float(value)  # type: ignore[arg-type]
    return "n/a" if math.isnan(x) else format_value(x, digits)


def labelled_markdown(
    table: pd.DataFrame,
    columns: Columns,
    digits: int = 4,
    label: Callable[[str], str] = builtin_label,
) -> str:
    """Markdown of ``table``: labelled variants, headers with arrow and unit, best in bold."""
    best = best_rows(table, columns)
    header = ["variant", *(columns.header(str(c)) for c in table.columns)]
    rows = []
    for i, (v, row) in enumerate(zip(table.index, table.to_numpy(dtype=object), strict=True)):
        cells = [_cell(x, digits) for x in row]
        cells = [
            f"**{c}**" if i in best.get(str(col), ()) else c
            for col, c in zip(table.columns, cells, strict=True)
        ]
        rows.append([f"{label(str(v))} (`{v}`)", *cells])
    return markdown_grid(header, rows)


def labelled_latex(
    table: pd.DataFrame,
    columns: Columns,
    caption: str,
    tex_label: str,
    digits: int = 4,
    label: Callable[[str], str] = builtin_label,
) -> str:
    """A booktabs ``table`` as :func:`labelled_markdown` reads it, ready to ``\\input``."""
    best = best_rows(table, columns)
    head = ["variant"]
    for c in table.columns:
        text = latex_escape(str(columns.titles.get(str(c), c)))
        how = columns.directions.get(str(c))
        if how is not None:
            text += f" {LATEX_ARROWS[how]}"
        if u := columns.units.get(str(c), ""):
            text += f" [{latex_escape(u)}]"
        head.append(text)
    lines = [
        "\\begin{table}[ht]",
        "\\centering",
        f"\\caption{{{latex_escape(caption)}}}",
        f"\\label{{{tex_label}}}",
        f"\\begin{{tabular}}{{l{'r' * len(table.columns)}}}",
        "\\toprule",
        " & ".join(head) + " \\\\",
        "\\midrule",
    ]
    for i, (v, row) in enumerate(zip(table.index, table.to_numpy(dtype=object), strict=True)):
        cells = []
        for col, x in zip(table.columns, row, strict=True):
            text = _cell(x, digits)
            text = {"inf": "$\\infty$", "-inf": "$-\\infty$"}.get(text, latex_escape(text))
            cells.append(f"\\textbf{{{text}}}" if i in best.get(str(col), ()) else text)
        lines.append(" & ".join([latex_escape(label(str(v))), *cells]) + " \\\\")
    lines += ["\\bottomrule", "\\end{tabular}", "\\end{table}"]
    return "\n".join(lines) + "\n"


def write_labelled(
    table: pd.DataFrame,
    stem: Path,
    columns: Columns,
    caption: str,
    digits: int = 4,
    label: Callable[[str], str] = builtin_label,
) -> None:
    """``<stem>.csv`` (ids, 10 significant digits), ``<stem>.md`` and ``<stem>.tex`` (labelled).

    ``label`` maps a variant id to its display label (default: the built-in styles').
    """
    stem.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(stem.with_name(f"{stem.name}.csv"), na_rep="n/a", float_format="%.10g")
    md = f"### {caption}\n\n" + labelled_markdown(table, columns, digits, label)
    stem.with_name(f"{stem.name}.md").write_text(md, encoding="utf-8")
    tex = labelled_latex(table, columns, caption, f"tab:lasa_{stem.name}", digits, label)
    stem.with_name(f"{stem.name}.tex").write_text(tex, encoding="utf-8")


def rank_columns(table: pd.DataFrame, titles: Mapping[str, str] | None = None) -> Columns:
    """Every column of ``table`` is a rank or a count of failures: lower is better."""
    return Columns(directions={str(c): "lower" for c in table.columns}, titles=dict(titles or {}))


__all__ = [
    "Columns",
    "best_rows",
    "labelled_latex",
    "labelled_markdown",
    "rank_columns",
    "write_labelled",
]
