"""Results history: compare two run directories (``dmpbench compare RUN_A RUN_B``).

Every run directory is self-describing (``results.csv`` with tidy rows
``scenario, variant, metric, value, note`` and ``meta.json``).  The comparison
joins the two on ``(scenario, variant, metric)`` and, per row, reports the old
value, the new value, the change and a verdict:

* ``regression`` -- the new value is worse by more than the relative
  threshold (and more than ``atol``), or a value turned into NaN (a cell that
  ran before no longer does);
* ``improvement`` -- the same in the good direction;
* ``changed`` -- an informational value (no better direction) moved by more
  than the threshold;
* ``unchanged``, ``added`` (only in B), ``removed`` (only in A).

``--fail-on-regression`` fails (exit 1) on a regression and on removed rows
(a cell or metric of the old run the new one lacks), unless
``--allow-removed``, and on a comparison of no rows.  Both runs are checked
first, as ``--resume`` checks the cells it keeps
(:func:`dmpbench.engine.integrity.check_run`): a damaged run (a cut or
edited ``results.csv``, an edited cell record, a missing or unreadable
``meta.json``) or one whose last sweep did not finish is an error naming the
file (exit 2), never compared.

"Worse" follows the direction each metric declares (:func:`direction`, read
from :func:`dmpbench.metrics.metric`'s ``better``/``sub_better``): most metrics
are errors (lower is better); scores and pass flags are better high (LDLJ, the
mirroring sign/correlation, ``goal_error.reached``, ``via_point_error.passed``);
the ratios to the demonstration are best at 1 (``amplitude_ratio.*``,
``path_length_ratio``, ``peak_*_ratio.ratio``); and values that only describe
the run (absolute peaks such as ``peak_velocity_ratio.peak`` and
``.demo_peak``, counts such as ``via_point_error.n_counted``, the typical step
change of the jump metrics, the motion extent) are neutral.  A row of a metric
that is not registered counts as an error.  Metrics declared ``timing``
(``us_per_step``) are left out by default (``--ignore`` replaces that):
machines differ, and timing regressions are gated on instruction counts instead
(``dmpbench bench gate``, docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..metrics import registry as metric_registry

KEYS = ["scenario", "variant", "metric"]


def direction(metric: str) -> str:
    """Which way is better for the result row ``metric`` (e.g. ``"goal_error.reached"``).

    Returns
    -------
    str
        ``"lower"`` (errors, violations, costs), ``"higher"`` (scores, pass
        flags), ``"one"`` (ratios to the demonstration) or ``"neutral"`` (no
        better direction), as the metric declares it
        (:func:`dmpbench.metrics.registry.direction`); ``"lower"`` for a
        metric that is not registered.
    """
    return metric_registry.direction(metric)


def _badness(value: float, how: str) -> float:
    if how == "higher":
        return -value
    if how == "one":
        return abs(value - 1.0)
    return value


def _verdict(old: float, new: float, how: str, threshold: float, atol: float) -> str:
    old_nan, new_nan = math.isnan(old), math.isnan(new)
    if old_nan and new_nan:
        return "unchanged"
    if new_nan:
        return "regression"
    if old_nan:
        return "improvement"
    b_old, b_new = _badness(old, how), _badness(new, how)
    delta = b_new - b_old
    if abs(delta) <= atol or abs(delta) <= threshold * abs(b_old):
        return "unchanged"
    if how == "neutral":
        return "changed"
    return "regression" if delta > 0 else "improvement"


@dataclass
class Comparison:
    """The joined table and the settings that produced it."""

    table: pd.DataFrame
    threshold: float
    run_a: Path
    run_b: Path

    @property
    def regressions(self) -> pd.DataFrame:
        """Rows flagged as regressions."""
        return self.table[self.table["verdict"] == "regression"]

    @property
    def removed(self) -> pd.DataFrame:
        """Rows of the old run missing from the new one."""
        return self.table[self.table["verdict"] == "removed"]

    def gate(self, allow_removed: bool = False) -> list[str]:
        """Why ``--fail-on-regression`` fails (empty: it passes).

        Regressions fail it, and so do removed rows (cells or metrics of the
        old run that the new one lacks) unless ``allow_removed``, and a
        comparison of no rows at all (nothing was checked).
        """
        problems = []
        if not len(self.table):
            problems.append("no rows to compare (both runs hold no metric rows)")
        if len(self.regressions):
            problems.append(f"{len(self.regressions)} regression(s)")
        if len(self.removed) and not allow_removed:
            cells = self.removed[["scenario", "variant"]].drop_duplicates()
            problems.append(
                f"{len(self.removed)} row(s) of {len(cells)} cell(s) of the old run are missing "
                "from the new one (--allow-removed accepts that)"
            )
        return problems

    def summary(self) -> str:
        """One line counting the verdicts."""
        counts = self.table["verdict"].value_counts()
        parts = [f"{counts.get(k, 0)} {k}" for k in ("regression", "improvement", "unchanged")]
        optional = ("changed", "added", "removed")
        parts += [f"{counts.get(k, 0)} {k}" for k in optional if counts.get(k, 0)]
        return f"{len(self.table)} rows compared: " + ", ".join(parts)


def read_results(run: str | Path) -> pd.DataFrame:
    """``run/results.csv``, read only once the whole run directory checked out.

    The run is validated as ``--resume`` validates the cells it keeps and as
    ``dmpbench report`` reads it (:func:`dmpbench.engine.integrity.check_run`):
    a damaged file (a cut or edited ``results.csv``, an edited cell record, an
    unreadable ``meta.json``) raises, naming it.  So does a run whose last
    sweep did not finish (the directory holds the run before it, in part).

    Raises
    ------
    FileNotFoundError
        If ``run`` has no ``meta.json`` or ``results.csv``.
    ValueError
        If the run is damaged (:class:`~dmpbench.engine.integrity.DamagedRunError`)
        or its last sweep did not finish.
    """
    from ..engine import history
    from ..engine.integrity import check_run

    checked = check_run(run)
    last = history.unfinished(history.read_history(checked.meta)[0])
    if last is not None:
        raise ValueError(
            f"{run}: {history.describe_unfinished(last)}; its files show the directory as the "
            "sweep left it: finish it with --resume before comparing"
        )
    return checked.results


def compare_runs(
    run_a: str | Path,
    run_b: str | Path,
    threshold: float = 0.1,
    atol: float = 1e-9,
    ignore: tuple[str, ...] | None = None,
) -> Comparison:
    """Join two runs and give each ``(scenario, variant, metric)`` a verdict.

    Parameters
    ----------
    run_a, run_b : path
        The old and the new run directory.
    threshold : float
        Relative change (of the metric's badness) that counts as a change.
    atol : float
        Absolute changes at or below this are never flagged.
    ignore : tuple of str, optional
        ``fnmatch`` patterns of metric names to leave out; default: the rows
        of metrics declared ``timing`` (:func:`dmpbench.metrics.registry.is_timing`).

    Returns
    -------
    Comparison
    """
    if not threshold >= 0:
        raise ValueError(f"threshold must be >= 0, got {threshold!r}")

    def left_out(metric: str) -> bool:
        if ignore is None:
            return metric_registry.is_timing(metric)
        return any(fnmatch.fnmatch(metric, p) for p in ignore)

    def kept(df: pd.DataFrame) -> pd.DataFrame:
        drop = df["metric"].map(left_out)
        return df[~drop.astype(bool)]

    a, b = kept(read_results(run_a)), kept(read_results(run_b))
    for run, df in ((run_a, a), (run_b, b)):
        dup = df[df.duplicated(KEYS, keep=False)]
        if len(dup):
            first = dup.iloc[0]
            raise ValueError(
                f"{run}: {len(dup)} rows repeat a (scenario, variant, metric), e.g. "
                f"({first['scenario']}, {first['variant']}, {first['metric']}): "
                "results.csv is damaged or was concatenated; not comparing"
            )
    merged = pd.merge(
        a[[*KEYS, "value"]],
        b[[*KEYS, "value"]],
        on=KEYS,
        how="outer",
        suffixes=("_old", "_new"),
        indicator=True,
    )
    verdicts = []
    for old, new, side, metric in zip(
        merged["value_old"], merged["value_new"], merged["_merge"], merged["metric"], strict=True
    ):
        if side == "left_only":
            verdicts.append("removed")
        elif side == "right_only":
            verdicts.append("added")
        else:
            verdicts.append(_verdict(float(old), float(new), direction(metric), threshold, atol))
    merged["verdict"] = verdicts
    old, new = merged["value_old"].to_numpy(float), merged["value_new"].to_numpy(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        merged["change"] = new - old
        merged["relative"] = np.where(old != 0, (new - old) / np.abs(old), np.nan)
    verdicts_order = ("regression", "improvement", "changed", "added", "removed", "unchanged")
    order = {v: i for i, v in enumerate(verdicts_order)}
    merged["_o"] = merged["verdict"].map(order)
    table = (
        merged.sort_values(["_o", *KEYS])
        .drop(columns=["_merge", "_o"])
        .rename(columns={"value_old": "old", "value_new": "new"})
        .reset_index(drop=True)
    )
    return Comparison(table, threshold, Path(run_a), Path(run_b))


def _fmt(x: float) -> str:
    return "n/a" if isinstance(x, float) and math.isnan(x) else f"{x:.6g}"


def to_markdown(cmp: Comparison, changed_only: bool = False) -> str:
    """The comparison as a Markdown document (header with both runs' code versions)."""
    lines = [f"# Comparison of `{cmp.run_a}` (old) and `{cmp.run_b}` (new)", ""]
    for label, run in (("old", cmp.run_a), ("new", cmp.run_b)):
        meta = Path(run) / "meta.json"
        if meta.is_file():
            info = json.loads(meta.read_text())
            version = info.get("code_version", info.get("code", {}))
            lines.append(f"- {label}: `{json.dumps(version, sort_keys=True)}`")
    lines += ["", cmp.summary() + f" (threshold {cmp.threshold:g} relative).", ""]
    lines.append("| scenario | variant | metric | old | new | change | verdict |")
    lines.append("|---|---|---|---|---|---|---|")
    for row in _rows(cmp, changed_only):
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def _rows(cmp: Comparison, changed_only: bool) -> list[list[str]]:
    t = cmp.table
    if changed_only:
        t = t[t["verdict"] != "unchanged"]
    old, new, change = (t[c].to_numpy(dtype=float) for c in ("old", "new", "change"))
    columns = (t["scenario"], t["variant"], t["metric"], old, new, change, t["verdict"])
    return [
        [str(s), str(v), str(m), _fmt(o), _fmt(n), _fmt(c), str(verdict)]
        for s, v, m, o, n, c, verdict in zip(*columns, strict=True)
    ]


def to_text(cmp: Comparison, changed_only: bool = False) -> str:
    """A fixed-width table for the terminal, regressions first."""
    header = ["scenario", "variant", "metric", "old", "new", "change", "verdict"]
    rows = _rows(cmp, changed_only)
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(header)]
    out = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    out.append(cmp.summary())
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- #
# CLI
# --------------------------------------------------------------------------- #
def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``dmpbench compare``."""
    p.add_argument("run_a", type=Path, help="the old run directory")
    p.add_argument("run_b", type=Path, help="the new run directory")
    p.add_argument("--threshold", type=float, default=0.1, help="relative change flagged (0.1)")
    p.add_argument("--atol", type=float, default=1e-9, help="absolute changes ignored (1e-9)")
    p.add_argument(
        "--ignore",
        action="append",
        default=None,
        metavar="PATTERN",
        help="metric name pattern to leave out (repeatable; default: the timing metrics)",
    )
    p.add_argument("--changed-only", action="store_true", help="print only changed rows")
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
    cmp = compare_runs(args.run_a, args.run_b, args.threshold, args.atol, ignore)
    if args.markdown is not None and not args.markdown.parent.is_dir():
        raise ValueError(
            f"--markdown {args.markdown}: folder {args.markdown.parent} does not exist"
        )
    print(to_text(cmp, args.changed_only), end="")
    if args.markdown is not None:
        args.markdown.write_text(to_markdown(cmp, args.changed_only))
    problems = cmp.gate(allow_removed=getattr(args, "allow_removed", False))
    if args.fail_on_regression and problems:
        print("dmpbench: compare: gate failed: " + "; ".join(problems), file=sys.stderr)
        return 1
    return 0
