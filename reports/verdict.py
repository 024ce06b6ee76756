"""The verdict: one compact table per scenario group, best values marked, failures in words.

:func:`verdict_markdown` is the first screen of every report (``index.md``) and the
README's summary of the paper suite.  Per :class:`Group` (the paper's Figs. 1, 2,
3-4 and 6 first, :data:`PAPER_GROUPS`), one row per variant with a value there,
one column per (scenario, metric row) that matters in the group, headed by its
direction (:data:`ARROWS`) and unit (both declared in
:mod:`dmpbench.metrics.registry`), the best value in bold, the variants ordered by
the number of their cells that fail, then their mean rank over the columns, and
the failures :func:`failures` finds in the group's cells.  Variants without any
value in a group are left out and listed once, with the reason, below the tables.
Scenarios of no known group (another suite, a plug-in scenario) form one group whose
columns are medians over its scenarios (:func:`groups_for`).
Definitions: docs/method-metrics.md §8.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..metrics.registry import badness, direction, unit
from ..variants.registry import is_ranked
from .cells import state_words
from .failures import FAILURE_KINDS, FAILURE_WORDS, NA, Value, as_value, failures, is_number
from .tables import REQUIRED_COLUMNS, format_value, markdown_grid

__all__ = [
    "ARROWS",
    "FAILURE_KINDS",
    "FAILURE_WORDS",
    "NA",
    "Column",
    "Group",
    "as_value",
    "failures",
    "group_table",
    "groups_for",
    "header",
    "is_number",
    "legend",
    "variant_labels",
    "verdict_markdown",
]

#: How a column header states its direction (``neutral``: describes the run, no better way).
ARROWS: dict[str, str] = {"lower": "↓", "higher": "↑", "one": "→1", "neutral": "(info)"}


@dataclass(frozen=True)
class Column:
    """A verdict column: metric ``row`` on ``scenario`` (None: median over the group)."""

    scenario: str | None
    row: str
    label: str


@dataclass(frozen=True)
class Group:
    """A scenario group of the verdict.

    Attributes
    ----------
    title : str
        First header cell (``"Fig. 1 (1-DoF)"``).
    columns : tuple of Column
        The values shown.
    tags : mapping of str to str
        Scenario -> short name in the failure column (``"1a"``); the scenarios of the group.
    kinds : tuple of str
        Failure words shown for the group.
    """

    title: str
    columns: tuple[Column, ...]
    tags: Mapping[str, str]
    kinds: tuple[str, ...] = FAILURE_WORDS


_NO_MIRROR = tuple(w for w in FAILURE_WORDS if w != "mirrors")
#: The paper suite's groups (docs/method-scenarios.md §1-§4, §8).  Fig. 2 does not flag
#: mirroring: its target c reverses the x direction, so every variant's x residual
#: anticorrelates with the demo's (mirroring is Fig. 1c's test).
PAPER_GROUPS: tuple[Group, ...] = (
    Group(
        "Fig. 1 (1-DoF)",
        (
            Column("close_endpoints", "amplitude_ratio.overscaling", "1a O"),
            Column("goal_at_start", "amplitude_ratio.overscaling", "1b O"),
            Column("mirroring", "mirroring.corr", "1c shape corr."),
        ),
        {"close_endpoints": "1a", "goal_at_start": "1b", "mirroring": "1c"},
    ),
    Group(
        "Fig. 2 (3-D targets)",
        (
            Column("displaced_target_a", "amplitude_ratio.z", "2a z-ratio"),
            Column("displaced_target_b", "amplitude_ratio.z", "2b z-ratio"),
            Column("displaced_target_c", "shape_error.norm", "2c E_shape"),
            Column("displaced_target_d", "shape_error.norm", "2d E_shape"),
        ),
        {f"displaced_target_{c}": f"2{c}" for c in "abcd"},
        _NO_MIRROR,
    ),
    Group(
        "Figs. 3-4 (moving via-points)",
        (
            Column("dynamic_via_points", "via_point_error.max", "via-point err."),
            Column("dynamic_via_points", "goal_error.position", "goal err."),
            Column("dynamic_via_points", "peak_acceleration_ratio.ratio", "peak ‖ÿ‖/demo"),
            Column("dynamic_via_points", "acceleration_jump.ratio", "Δÿ at events/typical"),
        ),
        {"dynamic_via_points": "3-4"},
    ),
    Group(
        "Fig. 6 (kinematic limits)",
        (
            Column("kinematic_limits", "time_outside_soft_limits.any", "time outside soft"),
            Column("kinematic_limits", "limit_violation_integrated.acc", "∫ acc. excess"),
            Column("kinematic_limits", "limit_violation_hard.max", "hard-limit excess"),
        ),
        {"kinematic_limits": "6"},
    ),
    Group(
        "New starts (3-D)",
        (
            Column("new_start", "shape_error.norm", "new start E_shape"),
            Column("translated_start_goal", "shape_error.norm", "translated E_shape"),
        ),
        {"new_start": "new start", "translated_start_goal": "translated"},
    ),
)
#: Columns of a group of other scenarios (medians), shown when they have a value.
DEFAULT_COLUMNS: tuple[tuple[str, str], ...] = (
    ("goal_error.position", "goal err."),
    ("orientation_goal_error_deg", "orient. goal err."),
    ("via_point_error.max", "via-point err."),
    ("orientation_via_point_error_deg.max", "orient. via-point err."),
    ("shape_error.norm", "E_shape"),
    ("amplitude_ratio.overscaling", "O"),
    ("peak_acceleration_ratio.ratio", "peak ‖ÿ‖/demo"),
    ("jerk.ldlj", "LDLJ"),
)


def header(label: str, row: str) -> str:
    """``label ↓ [m]``: a column header with the row's direction and unit."""
    u = unit(row) or "?"
    return f"{label} {ARROWS[direction(row)]} [{u}]"


def _cells(results: pd.DataFrame) -> dict[tuple[str, str], dict[str, Value]]:
    missing = [c for c in REQUIRED_COLUMNS if c not in results.columns]
    if missing:
        raise ValueError(f"results lack the column(s) {missing}; need {list(REQUIRED_COLUMNS)}")
    out: dict[tuple[str, str], dict[str, Value]] = {}
    for sc, var, met, val in zip(
        results["scenario"].astype(str),
        results["variant"].astype(str),
        results["metric"].astype(str),
        results["value"],
        strict=True,
    ):
        out.setdefault((sc, var), {})[met] = as_value(val)
    return out


def groups_for(scenarios: Sequence[str], results: pd.DataFrame | None = None) -> list[Group]:
    """The groups of a run: the :data:`PAPER_GROUPS` it has, then one of the other scenarios.

    A paper group keeps the columns whose scenario the run has.  The scenarios of no
    paper group form one group of :data:`DEFAULT_COLUMNS` medians (those with a
    value in ``results``, when given).
    """
    present = list(dict.fromkeys(scenarios))
    have = set(present)
    out: list[Group] = []
    for g in PAPER_GROUPS:
        cols = tuple(c for c in g.columns if c.scenario in have)
        if cols:
            tags = {s: t for s, t in g.tags.items() if s in have}
            out.append(Group(g.title, cols, tags, g.kinds))
    known = {s for g in PAPER_GROUPS for s in g.tags}
    rest = [s for s in present if s not in known]
    if rest:
        rows = None
        if results is not None:
            sub = results[results["scenario"].astype(str).isin(set(rest))]
            finite = sub[sub["value"].map(lambda v: is_number(as_value(v)))]
            rows = set(finite["metric"].astype(str))
        wanted = [(r, lab) for r, lab in DEFAULT_COLUMNS if rows is None or r in rows]
        cols = tuple(Column(None, r, lab) for r, lab in wanted)
        title = rest[0] if len(rest) == 1 else f"{len(rest)} scenarios (medians)"
        out.append(Group(title, cols, {s: s for s in rest}))
    return out


def _column_values(
    cells: Mapping[tuple[str, str], Mapping[str, Value]], col: Column, group: Group, variant: str
) -> Value:
    if col.scenario is not None:
        return cells.get((col.scenario, variant), {}).get(col.row, math.nan)
    nums = [
        float(v)
        for s in group.tags
        if is_number(v := cells.get((s, variant), {}).get(col.row, math.nan))
    ]
    return float(np.median(nums)) if nums else math.nan


def _fails(cells: Mapping[tuple[str, str], Mapping[str, Value]], group: Group, variant: str) -> str:
    found: dict[str, list[str]] = {}
    for s, tag in group.tags.items():
        for word in failures(cells.get((s, variant), {}), group.kinds):
            found.setdefault(word, []).append(tag)
    if len(group.tags) > 4:  # many scenarios: count them
        return ", ".join(f"{w} ({len(t)}/{len(group.tags)})" for w, t in found.items())
    if len(group.tags) == 1:
        return ", ".join(found)
    return ", ".join(f"{w} ({', '.join(t)})" for w, t in found.items())


def generic_reason(note: str) -> str:
    """A cell's note without the variant's own name and capabilities (to count alike ones)."""
    text = re.sub(r"\s*\(variant '[^']*' has:[^)]*\)", "", note)
    return re.sub(r"variant '[^']*' ", "it ", text).strip() or "no value"


@dataclass
class GroupTable:
    """A rendered verdict group: Markdown table and the variants left out (with reasons)."""

    group: Group
    markdown: str
    left_out: dict[str, list[str]]


def group_table(
    results: pd.DataFrame,
    group: Group,
    labels: Mapping[str, str] | None = None,
    digits: int = 3,
    cells: Mapping[tuple[str, str], Mapping[str, Value]] | None = None,
) -> GroupTable:
    """The verdict table of one group (see the module docstring)."""
    labels = dict(labels or {})
    cells = _cells(results) if cells is None else cells
    # a labelled second configuration (mp_dmp@defaults) is in the full tables, not ranked
    variants = [v for v in dict.fromkeys(results["variant"].astype(str)) if is_ranked(v)]
    grid: dict[str, list[Value]] = {}
    left_out: dict[str, list[str]] = {}
    for v in variants:
        vals = [_column_values(cells, c, group, v) for c in group.columns]
        if all(isinstance(x, float) and math.isnan(x) for x in vals):
            notes = [
                str(n)
                for s in group.tags
                for n in results.loc[
                    (results["scenario"] == s) & (results["variant"] == v), "note"
                ].head(1)
            ]
            why = generic_reason(notes[0]) if notes and notes[0] else "no value in this group"
            left_out.setdefault(why, []).append(labels.get(v, v))
            continue
        grid[v] = vals
    ranks: dict[str, list[float]] = {v: [] for v in grid}
    best: list[set[str]] = []
    for j, c in enumerate(group.columns):
        how = direction(c.row)
        bad = {v: badness(float(x[j]), how) for v, x in grid.items() if is_number(x[j])}
        top = min(bad.values()) if bad else math.nan
        best.append({v for v, b in bad.items() if how != "neutral" and b <= top + 1e-12 * abs(top)})
        if how != "neutral":
            ladder = sorted(bad.values())
            for v, b in bad.items():
                ranks[v].append(1.0 + ladder.index(b))
    mean_rank = {v: (float(np.mean(r)) if r else math.inf) for v, r in ranks.items()}
    # fewer failed cells first, then the mean rank: a failure is not averaged away
    failed = {
        v: sum(1 for s in group.tags if failures(cells.get((s, v), {}), group.kinds)) for v in grid
    }
    order = sorted(grid, key=lambda v: (failed[v], mean_rank[v], labels.get(v, v)))
    head = [group.title, *(header(c.label, c.row) for c in group.columns), "mean rank ↓", "fails"]
    body = []
    for v in order:
        shown = []
        for j, x in enumerate(grid[v]):
            text = format_value(x, digits) if isinstance(x, float) else x
            shown.append(f"**{text}**" if v in best[j] else text)
        rank = format_value(mean_rank[v], 2) if math.isfinite(mean_rank[v]) else NA
        body.append([labels.get(v, v), *shown, rank, _fails(cells, group, v) or "–"])
    return GroupTable(group, markdown_grid(head, body, n_text=1), left_out)


def verdict_markdown(
    results: pd.DataFrame,
    labels: Mapping[str, str] | None = None,
    groups: Sequence[Group] | None = None,
    digits: int = 3,
) -> str:
    """The verdict tables of ``results``, then one footnote on the rows left out.

    Parameters
    ----------
    results : pandas.DataFrame
        Tidy results (``scenario, variant, metric, value, note``); a value may
        be a word (a cell state), shown as it is.
    labels : mapping of str to str, optional
        Variant name -> label shown (default: the names).
    groups : sequence of Group, optional
        Default: :func:`groups_for` the run's scenarios.
    digits : int
        Significant digits.

    Raises
    ------
    ValueError
        If ``results`` lack a column or are empty.
    """
    if results.empty:
        raise ValueError("results are empty: no verdict")
    cells = _cells(state_words(results))
    if groups is None:
        groups = groups_for(list(results["scenario"].astype(str)), results)
    parts: list[str] = []
    notes: dict[tuple[str, tuple[str, ...]], list[str]] = {}
    for g in groups:
        t = group_table(results, g, labels, digits, cells)
        parts.append(t.markdown)
        for why, names in t.left_out.items():
            notes.setdefault((why, tuple(names)), []).append(g.title.split(" (")[0])
    text = "\n".join(parts)
    shown = dict(labels or {})
    unranked = [shown.get(v, v) for v in dict.fromkeys(results["variant"].astype(str))
                if not is_ranked(v)]  # fmt: skip
    if unranked:
        listed = ", ".join(unranked)
        text += f"\nNot ranked (second configurations, in the full tables): {listed}.\n"
    if notes:
        said = [
            f"{', '.join(names)} in {', '.join(where)} ({why})"
            for (why, names), where in notes.items()
        ]
        text += "\nNot shown, as none of their cells there applies: " + "; ".join(said) + ".\n"
    return text


def legend() -> str:
    """One paragraph: the arrows, the bold best value and the failure thresholds."""
    rules = "; ".join(f"*{k.word}*: {k.rule}" for k in FAILURE_KINDS)
    return (
        "↓ lower is better, ↑ higher is better, →1 closest to 1 is best; the best value of a "
        "column is **bold**; mean rank over the columns (1 = best in all). Failures "
        f"(`fails`): {rules}."
    )


def variant_labels(meta: Mapping[str, Any]) -> dict[str, str]:
    """Variant name -> label from a run's ``meta.json`` (the name when it has none)."""
    out = {}
    for name, info in meta.get("variants", {}).items():
        label = info.get("label", "") if isinstance(info, dict) else ""
        out[str(name)] = str(label) or str(name)
    return out
