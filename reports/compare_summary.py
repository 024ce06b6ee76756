"""What ``dmpbench compare`` prints: the verdicts summed per variant x metric, and its CLI.

:func:`aggregate` sums the cell verdicts of a
:class:`~dmpbench.reports.compare.Comparison` per ``(variant, metric)``: how many
cells got worse, better, changed (metrics without a better direction), stayed
unchanged, were added or removed, and the median relative change of the cells
with a value in both runs.  :func:`summary_text` is the terminal output: one
line of counts, the thresholds, then either ``no change`` or the
variant x metric rows with a change, worst first, at most ``top`` of them;
``--cells`` adds the table of every changed cell.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .compare import Comparison, compare_runs, to_markdown, to_text

#: The aggregate's count columns and the verdict each counts.
COUNTS: tuple[tuple[str, str], ...] = (
    ("worse", "regression"),
    ("better", "improvement"),
    ("changed", "changed"),
    ("added", "added"),
    ("removed", "removed"),
    ("unchanged", "unchanged"),
)
#: Variant x metric rows printed by default (``--top``).
TOP = 20


def aggregate(cmp: Comparison) -> pd.DataFrame:
    """Cell verdicts per ``(variant, metric)``, the rows with a change first (worst first).

    Returns
    -------
    pandas.DataFrame
        Index ``(variant, metric)``; integer columns of :data:`COUNTS` and ``median
        change``, the median of ``(new - old) / |old|`` over the cells with a nonzero
        old value and a value in both runs (NaN when none).
    """
    t = cmp.table
    cols = [c for c, _ in COUNTS]
    if t.empty:
        empty = pd.DataFrame(columns=[*cols, "median change"])
        empty.index = pd.MultiIndex.from_tuples([], names=["variant", "metric"])
        return empty
    counts = pd.crosstab([t["variant"], t["metric"]], t["verdict"])
    out = pd.DataFrame(
        {col: counts[v] if v in counts else 0 for col, v in COUNTS}, index=counts.index
    ).astype(int)
    rel = t["relative"].where(np.isfinite(t["relative"].to_numpy(dtype=float)))
    out["median change"] = rel.groupby([t["variant"], t["metric"]]).median()
    changed = out[["worse", "better", "changed", "added", "removed"]].sum(axis=1)
    out["_changed"] = changed
    out = out.sort_values(
        ["_changed", "worse", "better", "changed"], ascending=False, kind="stable"
    )
    return out.drop(columns="_changed")


def _percent(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{100 * x:+.3g} %"


def _grid(header: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)).rstrip()]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    return lines


def _thresholds(cmp: Comparison) -> str:
    return (
        f"a change: more than {100 * cmp.threshold:g} % of the old badness, more than "
        f"{cmp.atol:g} and more than {100 * cmp.floor:g} % of the metric's typical magnitude"
    )


def summary_rows(cmp: Comparison) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the variant x metric aggregates that changed."""
    agg = aggregate(cmp)
    moved = agg[agg[["worse", "better", "changed", "added", "removed"]].sum(axis=1) > 0]
    header = ["variant", "metric", *(c for c, _ in COUNTS), "median change"]
    rows = [
        [str(v), str(m), *(str(int(r[c])) for c, _ in COUNTS), _percent(r["median change"])]
        for (v, m), (_, r) in zip(moved.index.tolist(), moved.iterrows(), strict=True)
    ]
    return header, rows


def summary_text(cmp: Comparison, top: int = TOP) -> str:
    """The terminal summary: counts, thresholds, ``no change`` or the changed aggregates."""
    what = f"`{cmp.run_a}` (old) -> `{cmp.run_b}` (new)"
    if cmp.variants is not None:
        a, b = cmp.variants
        what = f"variant {a} of `{cmp.run_a}` (old) -> variant {b} of `{cmp.run_b}` (new)"
    lines = [f"compare {what}", cmp.summary(), _thresholds(cmp)]
    header, rows = summary_rows(cmp)
    if not rows:
        lines.append("no change" if len(cmp.table) else "nothing to compare")
        return "\n".join(lines) + "\n"
    lines.append(f"{len(rows)} variant x metric row(s) with a change (cells per verdict):")
    lines += _grid(header, rows[:top])
    if len(rows) > top:
        lines.append(f"... and {len(rows) - top} more (--top N shows more, --cells every cell)")
    return "\n".join(lines) + "\n"


def summary_markdown(cmp: Comparison) -> str:
    """The variant x metric aggregates that changed, as a Markdown section."""
    header, rows = summary_rows(cmp)
    lines = ["## Per variant and metric", "", _thresholds(cmp) + ".", ""]
    if not rows:
        return "\n".join([*lines, "No change.", ""])
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "---|" * len(header))
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- #
# CLI
# --------------------------------------------------------------------------- #
def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``dmpbench compare``."""
    p.add_argument("run_a", type=Path, help="the old run directory")
    p.add_argument(
        "run_b", type=Path, nargs="?", help="the new run directory (default: RUN_A, --variants)"
    )
    p.add_argument(
        "--variants",
        nargs=2,
        metavar=("A", "B"),
        help="compare variant A (old) with variant B (new) cell by cell, in one run or two",
    )
    p.add_argument("--threshold", type=float, default=0.1, help="relative change flagged (0.1)")
    p.add_argument("--atol", type=float, default=1e-9, help="absolute changes ignored (1e-9)")
    p.add_argument(
        "--floor",
        type=float,
        default=0.01,
        help="changes up to this fraction of the metric's typical |value| are ignored (0.01)",
    )
    p.add_argument(
        "--ignore",
        action="append",
        default=None,
        metavar="PATTERN",
        help="metric name pattern to leave out (repeatable; default: the timing metrics)",
    )
    p.add_argument("--cells", action="store_true", help="also print every changed cell")
    p.add_argument("--changed-only", action="store_true", help="the same as --cells")
    p.add_argument("--top", type=int, default=TOP, help=f"variant x metric rows shown ({TOP})")
    p.add_argument("--markdown", type=Path, help="also write the comparison as Markdown here")
    p.add_argument(
        "--fail-on-regression",
        action="store_true",
        help="exit with status 1 on any regression or removed row",
    )
    p.add_argument(
        "--allow-removed",
        action="store_true",
        help="with --fail-on-regression: rows of the old run missing from the new one pass",
    )


def run(args: argparse.Namespace) -> int:
    """Execute ``dmpbench compare`` (a missing or malformed run raises ``FileNotFoundError``
    or ``ValueError``, which the command line reports as a user error)."""
    ignore = tuple(args.ignore) if args.ignore is not None else None
    variants = (str(args.variants[0]), str(args.variants[1])) if args.variants else None
    if args.top < 0:
        raise ValueError(f"--top must be >= 0, got {args.top}")
    if args.markdown is not None and not args.markdown.parent.is_dir():
        raise ValueError(
            f"--markdown {args.markdown}: folder {args.markdown.parent} does not exist"
        )
    cmp = compare_runs(
        args.run_a,
        args.run_b,
        args.threshold,
        args.atol,
        ignore,
        floor=args.floor,
        variants=variants,
    )
    print(summary_text(cmp, args.top), end="")
    cells = args.cells or args.changed_only
    if cells and not cmp.unchanged:
        print(to_text(cmp, changed_only=True), end="")
    if args.markdown is not None:
        args.markdown.write_text(to_markdown(cmp, cells) + "\n" + summary_markdown(cmp))
    problems = cmp.gate(allow_removed=getattr(args, "allow_removed", False))
    if args.fail_on_regression and problems:
        print("dmpbench: compare: gate failed: " + "; ".join(problems), file=sys.stderr)
        return 1
    return 0
