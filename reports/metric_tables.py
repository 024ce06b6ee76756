"""The full tables: one per metric, Markdown and LaTeX, events as rows.

:func:`write_tables` writes, for every metric (a registry name such as
``goal_error``) with at least one value, ``<metric>.md`` and ``<metric>.tex``:
one row per (scenario, variant) cell with a value, one column per sub-row
(``position``, ``overrun``, ...) headed by its direction and unit, the best
value of each column within a scenario in bold.  Rows of the values a metric
takes at each event (``acceleration_jump.at_1.8s``) form a second table of the
same file with an ``event`` column, instead of one column per event time.  Rows
and columns without any value are left out; the left-out cells are counted
once, by reason, under the Markdown table.  The LaTeX file is a ``table``
environment with booktabs rules, ready to ``\\input``.  The machine-readable
values are the report's tidy ``results.csv``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from ..metrics.registry import badness, direction, unit
from .tables import describe_metric, format_value, latex_escape, markdown_grid, safe_file_stem
from .verdict import ARROWS, NA, Value, as_value, generic_reason, header, is_number

#: A sub-row holding the value at one event (``at_1.8s``): its time in seconds.
EVENT_ROW = re.compile(r"^at_(?P<t>.+)s$")
#: Direction marks in LaTeX headers.
LATEX_ARROWS = {"lower": r"$\downarrow$", "higher": r"$\uparrow$", "one": r"$\to 1$"}
LATEX_ARROWS["neutral"] = "(info)"


class _Table:
    """One table: label columns, value columns (rows of results), best cells marked."""

    def __init__(
        self, labels: list[str], columns: list[tuple[str, str]], compare: tuple[int, ...] = (0,)
    ) -> None:
        self.labels = labels  # label column headers
        self.compare = compare  # label columns whose rows are compared (the variant's is not)
        self.columns = columns  # (header label, metric row) per value column
        self.rows: list[tuple[list[str], list[Value]]] = []
        self._best: tuple[int, list[set[int]]] | None = None

    def best(self) -> list[set[int]]:
        """Per column, the row indices holding the best value among the rows they compare with.

        Rows compare when their :attr:`compare` labels agree (the same scenario, and
        the same event): variants are compared, never a cell with itself.  Computed once
        per number of rows (the Markdown and the LaTeX table share it).
        """
        if self._best is not None and self._best[0] == len(self.rows):
            return self._best[1]
        out: list[set[int]] = []
        for j, (_, row) in enumerate(self.columns):
            how = direction(row)
            chosen: set[int] = set()
            if how != "neutral":
                by_scenario: dict[tuple[str, ...], list[tuple[float, int]]] = {}
                for i, (lab, vals) in enumerate(self.rows):
                    if is_number(vals[j]):
                        bad = badness(float(vals[j]), how)
                        key = tuple(lab[k] for k in self.compare)
                        by_scenario.setdefault(key, []).append((bad, i))
                for items in by_scenario.values():
                    if len(items) > 1:
                        top = min(b for b, _ in items)
                        chosen |= {i for b, i in items if b <= top + 1e-12 * abs(top)}
            out.append(chosen)
        self._best = (len(self.rows), out)
        return out

    def markdown(self) -> str:
        best = self.best()
        head = [*self.labels, *(header(lab, row) for lab, row in self.columns)]
        body = []
        for i, (lab, vals) in enumerate(self.rows):
            cells = [_text(v) for v in vals]
            body.append([*lab, *(f"**{c}**" if i in best[j] else c for j, c in enumerate(cells))])
        return markdown_grid(head, body, n_label=len(self.labels))

    def latex(self) -> list[str]:
        best = self.best()
        head = [latex_escape(x) for x in self.labels]
        for name, row in self.columns:
            u = latex_escape(unit(row) or "?")
            head.append(f"{latex_escape(name)} {LATEX_ARROWS[direction(row)]} [{u}]")
        lines = [
            f"\\begin{{tabular}}{{{'l' * len(self.labels)}{'r' * len(self.columns)}}}",
            "\\toprule",
            " & ".join(head) + " \\\\",
            "\\midrule",
        ]
        for i, (lab, vals) in enumerate(self.rows):
            cells = [_latex_text(v) for v in vals]
            cells = [f"\\textbf{{{c}}}" if i in best[j] else c for j, c in enumerate(cells)]
            lines.append(" & ".join([*map(latex_escape, lab), *cells]) + " \\\\")
        return [*lines, "\\bottomrule", "\\end{tabular}"]


def _text(v: Value) -> str:
    return format_value(v) if isinstance(v, float) else str(v)


def _latex_text(v: Value) -> str:
    text = _text(v)
    if text in ("inf", "-inf"):
        return "$\\infty$" if text == "inf" else "$-\\infty$"
    return latex_escape(text)


def _family(row: str) -> tuple[str, str]:
    family, _, sub = row.partition(".")
    return family, sub


def metric_table(
    results: pd.DataFrame, family: str, labels: Mapping[str, str] | None = None
) -> tuple[_Table | None, _Table | None, dict[str, int]]:
    """The value table and event table of metric ``family``, and the cells left out by reason.

    Either table is None when it would have no row.
    """
    labels = dict(labels or {})
    rows = results[results["metric"].map(lambda r: _family(str(r))[0] == family)]
    subs = list(dict.fromkeys(_family(str(r))[1] for r in rows["metric"]))
    plain = [s for s in subs if not EVENT_ROW.match(s) and (s or len(subs) == 1)]
    events = [s for s in subs if EVENT_ROW.match(s)]
    cells: dict[tuple[str, str], dict[str, Value]] = {}
    notes: dict[tuple[str, str], str] = {}
    for sc, var, met, val, note in rows.itertuples(index=False, name=None):
        key = (str(sc), str(var))
        cells.setdefault(key, {})[_family(str(met))[1]] = as_value(val)
        if note and key not in notes:
            notes[key] = str(note)
    has = {s for vals in cells.values() for s, v in vals.items() if not _is_na(v)}
    plain = [s for s in plain if s in has]
    left: dict[str, int] = {}
    main = _Table(
        ["scenario", "variant"], [(s or family, f"{family}.{s}" if s else family) for s in plain]
    )
    for (sc, var), vals in cells.items():
        shown = [vals.get(s, math.nan) for s in plain]
        if plain and not all(_is_na(v) for v in shown):
            main.rows.append(([sc, labels.get(var, var)], shown))
        elif not any(not _is_na(vals.get(s, math.nan)) for s in events):
            why = generic_reason(notes.get((sc, var), ""))
            left[why] = left.get(why, 0) + 1
    # the value at an event is of the kind of the maximum over the events
    ev = _Table(["scenario", "variant", "event t [s]"], [("at the event", f"{family}.max")], (0, 2))
    for (sc, var), vals in cells.items():
        for s in events:
            v = vals.get(s, math.nan)
            if not _is_na(v):
                m = EVENT_ROW.match(s)
                ev.rows.append(([sc, labels.get(var, var), m["t"] if m else s], [v]))
    return (main if main.rows else None), (ev if ev.rows else None), left


def _is_na(v: Value) -> bool:
    return isinstance(v, float) and math.isnan(v)


def write_tables(
    results: pd.DataFrame,
    out_dir: Path,
    labels: Mapping[str, str] | None = None,
    metrics: Sequence[str] | None = None,
) -> list[Path]:
    """Write ``<metric>.md`` and ``<metric>.tex`` for every metric with a value.

    Parameters
    ----------
    results : pandas.DataFrame
        Tidy results (``scenario, variant, metric, value, note``); a value may
        be a word (a cell state), written as it is.
    out_dir : pathlib.Path
        Directory to write into (created).  Existing files are overwritten,
        never deleted (:func:`dmpbench.reports.report.build_report` clears
        the directory it owns).
    labels : mapping of str to str, optional
        Variant name -> label shown (default: the names).
    metrics : sequence of str, optional
        Metric names (families, e.g. ``"goal_error"``) to write; default: every
        one in ``results``.

    Returns
    -------
    list of pathlib.Path
        The files written, two per metric with a value.

    Raises
    ------
    ValueError
        If a column is missing, a (scenario, variant, metric) repeats or a
        requested metric is not in the results.
    """
    from .cells import state_words
    from .tables import REQUIRED_COLUMNS

    missing = [c for c in REQUIRED_COLUMNS if c not in results.columns]
    if missing:
        raise ValueError(f"results lack the column(s) {missing}; need {list(REQUIRED_COLUMNS)}")
    df = state_words(results).loc[:, list(REQUIRED_COLUMNS)].copy()
    df["note"] = df["note"].fillna("").astype(str)
    dup = df.duplicated(["scenario", "variant", "metric"], keep=False)
    if dup.any():
        first = df.loc[dup].iloc[0]
        raise ValueError(
            f"results have {int(dup.sum())} duplicate rows, e.g. scenario "
            f"'{first.scenario}', variant '{first.variant}', metric '{first.metric}'"
        )
    present = list(dict.fromkeys(_family(str(m))[0] for m in df["metric"]))
    names = present if metrics is None else list(dict.fromkeys(metrics))
    unknown = [m for m in names if m not in set(present)]
    if unknown:
        raise ValueError(f"metric(s) {unknown} not in results")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    # each family's rows once (in their order), not a scan of every row per family
    by_family = dict(iter(df.groupby(df["metric"].map(lambda m: _family(str(m))[0]), sort=False)))
    for family in names:
        main, events, left = metric_table(by_family[family], family, labels)
        if main is None and events is None:
            continue
        stem = safe_file_stem(family)
        caption = describe_metric(family)
        md = [f"### {caption}", ""]
        tex = ["\\begin{table}[ht]", "\\centering", f"\\caption{{{latex_escape(caption)}}}"]
        tex.append(f"\\label{{tab:{stem}}}")
        if main is not None:
            md.append(main.markdown())
            tex += main.latex()
        if events is not None:
            md += ["Values at each event:", "", events.markdown()]
            tex += (["\\par\\medskip"] if main is not None else []) + events.latex()
        if left:
            said = "; ".join(f"{n} ({why})" for why, n in left.items())
            md.append(f"Cells without a value, not shown: {said}.\n")
        tex.append("\\end{table}")
        md_path, tex_path = out / f"{stem}.md", out / f"{stem}.tex"
        md_path.write_text("\n".join(md), encoding="utf-8")
        tex_path.write_text("\n".join(tex) + "\n", encoding="utf-8")
        written += [md_path, tex_path]
    return written


__all__ = ["ARROWS", "EVENT_ROW", "NA", "metric_table", "write_tables"]
