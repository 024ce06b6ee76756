"""Results history: compare two run directories (``dmpbench compare RUN_A RUN_B``).

Every run directory is self-describing (``results.csv`` with tidy rows
``scenario, variant, metric, value, note`` and ``meta.json``).  The comparison
joins the two on ``(scenario, variant, metric)`` (with ``--variants A B``: the
rows of variant A, old, with those of variant B, new, on ``(scenario, metric)``,
in one run or two) and, per row, reports the old value, the new value, the
change and a verdict.  A missing value shows its state (``n/a``, ``not
reached``, ``failed``, ``timed out``, ``undefined``: the ``state`` column of
``results.csv``).  Rows without a value in both runs and in the same state
(n/a -> n/a) are left out and only counted; a row whose state changed (n/a ->
not reached, not reached -> failed) is a change like any other.  A change of
a value counts when it passes all three thresholds, each on the metric's own
scale: more than ``threshold`` relative to the old
badness, more than ``atol``, and more than ``floor`` times the metric's typical
magnitude (the median ``|value|`` of that metric row over both runs), so that
a ratio moving from 0.9963 to 0.9953 (badness 27 % higher, but 0.1 % of the
ratio) is unchanged:

* ``regression`` -- the new value is worse by more than the thresholds, a
  value turned into a missing one (a cell that ran before no longer does), or
  a missing value's state turned into ``failed`` or ``timed out``;
* ``improvement`` -- the same in the good direction (a value where there was
  none; ``failed`` or ``timed out`` turned into another state);
* ``changed`` -- an informational value (no better direction) moved by more
  than the threshold, or a missing value's state changed otherwise
  (``n/a`` -> ``not reached``);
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

import fnmatch
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..engine import store
from ..metrics import registry as metric_registry
from ..metrics.registry import badness

KEYS = ["scenario", "variant", "metric"]
#: States of a missing value that say the cell did not finish (worse than any other state).
UNFINISHED = (store.FAILED, store.TIMED_OUT)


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


def _verdict(
    old: float,
    new: float,
    how: str,
    threshold: float,
    atol: float,
    floor: float = 0.0,
    states: tuple[str, str] = (store.NOT_APPLICABLE, store.NOT_APPLICABLE),
) -> str:
    """The verdict of one row; ``floor`` is the smallest value change that counts.

    ``states`` are the old and new states of missing values (:data:`store.MISSING_STATES`);
    a row missing in both runs in the same state is ``"n/a"`` (left out).

    Examples
    --------
    >>> _verdict(float("nan"), float("nan"), "lower", 0.1, 1e-9, states=("n/a", "n/a"))
    'n/a'
    >>> _verdict(float("nan"), float("nan"), "lower", 0.1, 1e-9, states=("n/a", "not reached"))
    'changed'
    >>> _verdict(float("nan"), float("nan"), "lower", 0.1, 1e-9, states=("not reached", "failed"))
    'regression'
    """
    old_nan, new_nan = math.isnan(old), math.isnan(new)
    if old_nan and new_nan:
        was, now = states
        if was == now:
            return "n/a"
        if now in UNFINISHED:
            return "regression"
        return "improvement" if was in UNFINISHED else "changed"
    if new_nan:
        return "regression"
    if old_nan:
        return "improvement"
    b_old, b_new = badness(old, how), badness(new, how)
    delta = b_new - b_old
    if abs(delta) <= atol or abs(delta) <= threshold * abs(b_old) or abs(new - old) <= floor:
        return "unchanged"
    if how == "neutral":
        return "changed"
    return "regression" if delta > 0 else "improvement"


def metric_scales(*frames: pd.DataFrame) -> dict[str, float]:
    """The typical magnitude of every metric row: median ``|value|`` over its finite values."""
    rows = pd.concat([f[["metric", "value"]] for f in frames], ignore_index=True)
    size = rows["value"].to_numpy(dtype=float)
    ok = np.isfinite(size)
    finite = pd.DataFrame({"metric": rows["metric"][ok], "size": np.abs(size[ok])})
    return {str(k): float(v) for k, v in finite.groupby("metric")["size"].median().items()}


@dataclass
class Comparison:
    """The joined table and the settings that produced it.

    ``table`` holds every row with a value in at least one run or whose state
    changed, with the states of missing values in ``state_old`` and
    ``state_new`` (``""`` for a value); ``n_both_na`` counts the rows without a
    value in either, in the same state (n/a -> n/a), left out.
    ``variants`` is ``(A, B)`` for a comparison of variant A with variant B.
    """

    table: pd.DataFrame
    threshold: float
    run_a: Path
    run_b: Path
    atol: float = 1e-9
    floor: float = 0.0
    n_both_na: int = 0
    variants: tuple[str, str] | None = None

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
            problems.append("no rows to compare (both runs hold no metric row with a value)")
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
        na = (
            f" ({self.n_both_na} n/a in both left out: no value, the same state)"
            if self.n_both_na
            else ""
        )
        return f"{len(self.table)} rows compared{na}: " + ", ".join(parts)

    @property
    def unchanged(self) -> bool:
        """True when every row compared is ``unchanged`` (no row added or removed)."""
        return bool((self.table["verdict"] == "unchanged").all())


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


def _variant_rows(df: pd.DataFrame, run: str | Path, variant: str, label: str) -> pd.DataFrame:
    """The rows of ``variant`` in ``df``, relabelled ``label`` so that two variants join."""
    import difflib

    known = list(dict.fromkeys(df["variant"]))
    if variant not in known:
        near = difflib.get_close_matches(variant, known, n=3, cutoff=0.4)
        hint = f"; closest: {', '.join(near)}" if near else ""
        raise ValueError(
            f"--variants: {run} has no variant '{variant}'{hint} (it has {', '.join(known)})"
        )
    return df[df["variant"] == variant].assign(variant=label)


def compare_runs(
    run_a: str | Path,
    run_b: str | Path | None = None,
    threshold: float = 0.1,
    atol: float = 1e-9,
    ignore: tuple[str, ...] | None = None,
    floor: float = 0.01,
    variants: tuple[str, str] | None = None,
) -> Comparison:
    """Join two runs and give each ``(scenario, variant, metric)`` a verdict.

    Parameters
    ----------
    run_a, run_b : path
        The old and the new run directory (``run_b`` defaults to ``run_a``, for
        ``variants`` within one run).
    threshold : float
        Relative change (of the metric's badness) that counts as a change.
    atol : float
        Absolute changes at or below this are never flagged.
    ignore : tuple of str, optional
        ``fnmatch`` patterns of metric names to leave out; default: the rows
        of metrics declared ``timing`` (:func:`dmpbench.metrics.registry.is_timing`).
    floor : float
        Value changes at or below this fraction of the metric's typical magnitude
        (:func:`metric_scales` over both runs) are never flagged.
    variants : (str, str), optional
        Compare variant ``A`` of ``run_a`` (old) with variant ``B`` of ``run_b`` (new)
        per ``(scenario, metric)``; the table's variant column reads ``B vs A``.

    Returns
    -------
    Comparison
    """
    if not threshold >= 0:
        raise ValueError(f"threshold must be >= 0, got {threshold!r}")
    if not floor >= 0:
        raise ValueError(f"floor must be >= 0, got {floor!r}")
    if run_b is None:
        if variants is None:
            raise ValueError("compare needs a second run directory, or --variants A B")
        run_b = run_a

    def left_out(metric: str) -> bool:
        if ignore is None:
            return metric_registry.is_timing(metric)
        return any(fnmatch.fnmatch(metric, p) for p in ignore)

    def kept(df: pd.DataFrame) -> pd.DataFrame:
        drop = df["metric"].map(left_out)
        return df[~drop.astype(bool)]

    a, b = kept(read_results(run_a)), kept(read_results(run_b))
    if variants is not None:
        label = f"{variants[1]} vs {variants[0]}"
        a = _variant_rows(a, run_a, variants[0], label)
        b = _variant_rows(b, run_b, variants[1], label)
    for run, df in ((run_a, a), (run_b, b)):
        dup = df[df.duplicated(KEYS, keep=False)]
        if len(dup):
            first = dup.iloc[0]
            raise ValueError(
                f"{run}: {len(dup)} rows repeat a (scenario, variant, metric), e.g. "
                f"({first['scenario']}, {first['variant']}, {first['metric']}): "
                "results.csv is damaged or was concatenated; not comparing"
            )
    scales = metric_scales(a, b)
    merged = pd.merge(
        _with_states(a)[[*KEYS, "value", "state"]],
        _with_states(b)[[*KEYS, "value", "state"]],
        on=KEYS,
        how="outer",
        suffixes=("_old", "_new"),
        indicator=True,
    )
    merged["state_old"] = merged["state_old"].fillna("").astype(str)
    merged["state_new"] = merged["state_new"].fillna("").astype(str)
    verdicts = []
    for old, new, side, metric, was, now in zip(
        merged["value_old"],
        merged["value_new"],
        merged["_merge"],
        merged["metric"],
        merged["state_old"],
        merged["state_new"],
        strict=True,
    ):
        if side == "left_only":  # between variants, a row without value on one side is n/a
            lost = variants is not None and math.isnan(float(old))
            verdicts.append("n/a" if lost else "removed")
        elif side == "right_only":
            verdicts.append("n/a" if variants is not None and math.isnan(float(new)) else "added")
        else:
            least = floor * scales.get(str(metric), 0.0)
            verdicts.append(
                _verdict(
                    float(old), float(new), direction(metric), threshold, atol, least, (was, now)
                )
            )
    merged["verdict"] = verdicts
    n_both_na = int((merged["verdict"] == "n/a").sum())
    merged = merged[merged["verdict"] != "n/a"]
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
    return Comparison(table, threshold, Path(run_a), Path(run_b), atol, floor, n_both_na, variants)


def _with_states(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with a ``state`` column: ``""`` for a value, the missing value's state otherwise
    (``n/a`` where a frame without states has none)."""
    state = df["state"].fillna("").astype(str) if "state" in df.columns else ""
    out = df.assign(state=state)
    missing = out["value"].isna() & (out["state"] == "")
    return out.assign(state=out["state"].where(~missing, store.NOT_APPLICABLE))


def _fmt(x: float, state: str = "") -> str:
    """A value with 6 significant digits, or the state of a missing one (``n/a`` if unknown)."""
    if isinstance(x, float) and math.isnan(x):
        return state or store.NOT_APPLICABLE
    return f"{x:.6g}"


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
    was, now = t["state_old"], t["state_new"]
    columns = (t["scenario"], t["variant"], t["metric"], old, was, new, now, change, t["verdict"])
    return [
        [str(s), str(v), str(m), _fmt(o, w), _fmt(n, x), _fmt(c, "–"), str(verdict)]
        for s, v, m, o, w, n, x, c, verdict in zip(*columns, strict=True)
    ]


def to_text(cmp: Comparison, changed_only: bool = False) -> str:
    """A fixed-width table of the cells for the terminal, regressions first.

    ``dmpbench compare`` prints the per variant x metric summary
    (:func:`dmpbench.reports.compare_summary.summary_text`) and this table only with
    ``--cells``.
    """
    header = ["scenario", "variant", "metric", "old", "new", "change", "verdict"]
    rows = _rows(cmp, changed_only)
    widths = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(header)]
    out = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    out.append(cmp.summary())
    return "\n".join(out) + "\n"
