"""Significance of the LASA rankings: Friedman test over the shapes, Nemenyi post-hoc, bands.

Definitions (docs/method-metrics.md, "Statistics over the shapes"):

* **Blocks.** One block per LASA shape.  For a metric, the compared variants are those
  with a finite value or a failed cell somewhere; the cells are the scenarios in which *every*
  compared variant has a verdict (a complete block design): a finite value, or a failed
  cell.  A cell fails when the variant's run failed or timed out, when the metric says
  ``not reached``, or when the cell's failure verdict (``failure.any``) is 1; a failed
  cell has the worst badness (``+inf``, failures tie), whatever value it has.  Cells
  where a compared variant does not apply (``n/a``, ``undefined``) are left out.  A
  variant's score in a block is the median *badness*
  (:func:`dmpbench.reports.lasa_rankings.badness`) over the shape's cells, so every
  shape weighs the same whatever its number of cells.
* **Omnibus test.** The Friedman test (``scipy.stats.friedmanchisquare``) over the
  variants, the shapes as blocks; with only two variants the two-sided Wilcoxon
  signed-rank test on the block scores instead.
* **Post-hoc test.** Nemenyi's all-pairs test for a blocked design
  (``scikit_posthocs.posthoc_nemenyi_friedman``), which controls the family-wise error of
  all pairs through the studentized range distribution; pairs are told apart at
  ``p < alpha`` (0.05), and only when the omnibus test rejects at ``alpha``.
* **Rank band.** Ranks inside a block are 1 = least bad (ties share the mean rank); the
  *mean rank* averages them over the blocks.  A variant's band is ``lo–hi`` with
  ``lo = 1 + #(variants significantly better)`` and
  ``hi = k − #(variants significantly worse)``: every rank it could take that the test
  does not contradict.  Variants that cannot be told apart share (overlapping) bands.
* **Interval on the median.** The median of the metric's values over all the variant's
  cells, with a 95 % percentile bootstrap interval that resamples whole shapes (the cells
  of one shape are not independent), seeded (:data:`SEED`), :data:`N_RESAMPLES` resamples.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from ..engine.store import FAILED, NOT_REACHED, TIMED_OUT
from .compare import direction
from .lasa_metrics import FAILURE_ROW
from .lasa_rankings import badness
from .tables import validated_results

#: Significance level of the omnibus and post-hoc tests.
ALPHA = 0.05
#: Seed and number of resamples of the bootstrap intervals.
SEED = 20261223
N_RESAMPLES = 2000
#: Coverage of the bootstrap intervals.
LEVEL = 0.95


@dataclass(frozen=True)
class MetricStatistics:
    """The significance analysis of one metric over the shapes.

    Attributes
    ----------
    metric : str
        The metric row.
    test : str
        ``"friedman"``, ``"wilcoxon"`` (two variants) or ``"none"`` (fewer than two
        variants or blocks).
    statistic, p_value : float
        The omnibus test's statistic and p-value (NaN without a test).
    n_blocks, n_cells : int
        Shapes and scenarios used (complete blocks).
    mean_ranks : pandas.Series
        Mean rank per compared variant (1 = best), ascending.
    p_values : pandas.DataFrame
        Pairwise post-hoc p-values (1 on the diagonal; all 1 when the omnibus test does
        not reject, so that nothing is told apart).
    bands : pandas.Series
        ``"lo–hi"`` (or ``"lo"``) per compared variant, in ``mean_ranks`` order.
    """

    metric: str
    test: str
    statistic: float
    p_value: float
    n_blocks: int
    n_cells: int
    mean_ranks: pd.Series
    p_values: pd.DataFrame
    bands: pd.Series

    def significant(self, a: str, b: str) -> bool:
        """True when variants ``a`` and ``b`` differ at :data:`ALPHA`."""
        i, j = self.p_values.index.get_loc(a), self.p_values.columns.get_loc(b)
        return bool(self.p_values.to_numpy(dtype=float)[i, j] < ALPHA)


#: Result states that make a cell a failure of the variant (store.MISSING_STATES).
FAILED_STATES = frozenset({FAILED, TIMED_OUT})


def failed_cells(results: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Scenario x variant: True where the cell is a failure for ``metric``.

    A cell fails when any of its rows is ``failed`` or ``timed out`` (the run did not
    finish), when its ``metric`` row is ``not reached``, or when its failure verdict
    :data:`FAILURE_ROW` is 1.  Cells with no such row are absent (not False).
    """
    df = validated_results(results)
    hit = (
        df["state"].isin(FAILED_STATES)
        | ((df["metric"] == metric) & (df["state"] == NOT_REACHED))
        | ((df["metric"] == FAILURE_ROW) & (df["value"] == 1.0))
    )
    flagged = df.loc[hit, ["scenario", "variant"]].drop_duplicates().assign(failed=True)
    return flagged.pivot(index="scenario", columns="variant", values="failed")


def block_scores(
    results: pd.DataFrame,
    metric: str,
    shape_of: Mapping[str, str],
    variants: Sequence[str],
) -> tuple[pd.DataFrame, int]:
    """Shapes x variants of the median badness of ``metric`` over the complete cells.

    Returns
    -------
    (scores, n_cells)
        ``scores``: index shape, one column per compared variant (those with any finite
        value, in ``variants`` order); ``n_cells``: the scenarios used.

    Raises
    ------
    ValueError
        If a scenario of ``results`` has no shape in ``shape_of``.
    """
    df = validated_results(results)
    df = df[df["variant"].isin(set(variants))]
    sub = df[df["metric"] == metric]
    wide = sub.pivot_table(
        index="scenario", columns="variant", values="value", aggfunc="first", dropna=False
    )  # dropna=False: a variant whose every value is missing keeps its column
    wide = wide.astype(float)
    every_failure = failed_cells(df, metric)
    failing = set(every_failure.columns)
    compared = [
        v for v in variants if v in wide.columns and (np.isfinite(wide[v]).any() or v in failing)
    ]  # a variant failing every cell is compared (and ranks last), never dropped
    wide = wide[compared]
    failed = every_failure.reindex(index=wide.index, columns=compared).notna()
    verdict = np.isfinite(wide.to_numpy()) | failed.to_numpy()
    keep = verdict.all(axis=1) if compared else np.zeros(len(wide), dtype=bool)
    wide, failed = wide[keep], failed[keep]
    missing = sorted(set(wide.index) - set(shape_of))
    if missing:
        raise ValueError(f"scenarios without a shape: {missing[:5]}")
    how = direction(metric)
    with np.errstate(invalid="ignore"):
        values = np.where(failed.to_numpy(), np.inf, badness(wide.to_numpy(), how))
    bad = pd.DataFrame(values, index=wide.index, columns=compared)
    bad["shape"] = [shape_of[s] for s in bad.index]
    scores = bad.groupby("shape", sort=True)[compared].median()
    return scores, len(wide)


def _bands(mean_ranks: pd.Series, p_values: pd.DataFrame) -> pd.Series:
    names = list(mean_ranks.index)
    k = len(names)
    out = {}
    for v in names:
        better = sum(
            1 for u in names if mean_ranks[u] < mean_ranks[v] and p_values.loc[u, v] < ALPHA
        )
        worse = sum(
            1 for u in names if mean_ranks[u] > mean_ranks[v] and p_values.loc[u, v] < ALPHA
        )
        lo, hi = 1 + better, k - worse
        out[v] = f"{lo}" if lo == hi else f"{lo}–{hi}"
    return pd.Series(out, name="band")


def _finite(scores: pd.DataFrame) -> pd.DataFrame:
    """``scores`` with every failed block (``+inf``) worth more than every finite score.

    Ranks within a block are unchanged (failures still tie with each other and rank
    last); the libraries' tests then see finite numbers, and the signed-rank test finite
    differences: two failed blocks differ by 0, a failed and a finite one by more than
    any two finite scores do.
    """
    values = scores.to_numpy(dtype=float)
    finite = values[np.isfinite(values)]
    worst = 2.0 * float(np.max(np.abs(finite))) + 1.0 if finite.size else 1.0
    return pd.DataFrame(
        np.where(np.isposinf(values), worst, values), index=scores.index, columns=scores.columns
    )


def analyse(scores: pd.DataFrame, metric: str, n_cells: int) -> MetricStatistics:
    """Omnibus test, post-hoc p-values, mean ranks and bands of block ``scores``.

    Parameters
    ----------
    scores : pandas.DataFrame
        Blocks x variants of badness (:func:`block_scores`).
    metric : str
        The metric row (for the record).
    n_cells : int
        Scenarios behind the blocks (for the record).
    """
    names = [str(c) for c in scores.columns]
    k, n = len(names), len(scores)
    scores = _finite(scores)
    ranks = scores.rank(axis=1, method="average")
    mean_ranks = ranks.mean(axis=0).sort_values(kind="stable") if n else pd.Series(dtype=float)
    ones = pd.DataFrame(1.0, index=names, columns=names)
    test, statistic, p = "none", math.nan, math.nan
    p_values = ones
    if k >= 3 and n >= 2:
        test = "friedman"
        if (ranks.nunique(axis=1) <= 1).all():  # every block a tie: nothing to test
            statistic, p = 0.0, 1.0
        else:
            res = stats.friedmanchisquare(*(scores[c].to_numpy() for c in names))
            statistic, p = float(res.statistic), float(res.pvalue)
        if p < ALPHA:
            import scikit_posthocs as sp  # heavy (statsmodels, seaborn): only when needed

            p_values = sp.posthoc_nemenyi_friedman(scores.to_numpy())
            p_values.index, p_values.columns = names, names
            p_values = p_values.astype(float)
    elif k == 2 and n >= 1:
        test = "wilcoxon"
        diff = scores[names[0]].to_numpy() - scores[names[1]].to_numpy()
        if np.any(diff != 0):
            res = stats.wilcoxon(diff, zero_method="wilcox", alternative="two-sided")
            statistic, p = float(res.statistic), float(res.pvalue)
        else:
            statistic, p = 0.0, 1.0
        if p < ALPHA:
            p_values = ones.copy()
            p_values.loc[names[0], names[1]] = p_values.loc[names[1], names[0]] = p
    if np.isnan(p):
        p_values = ones
    p_values = p_values.reindex(index=list(mean_ranks.index), columns=list(mean_ranks.index))
    return MetricStatistics(
        metric=metric,
        test=test,
        statistic=statistic,
        p_value=p,
        n_blocks=n,
        n_cells=n_cells,
        mean_ranks=mean_ranks,
        p_values=p_values,
        bands=_bands(mean_ranks, p_values) if len(mean_ranks) else pd.Series(dtype=str),
    )


def metric_statistics(
    results: pd.DataFrame,
    metric: str,
    shape_of: Mapping[str, str],
    variants: Sequence[str],
) -> MetricStatistics:
    """:func:`analyse` of :func:`block_scores` (the whole analysis of one metric)."""
    scores, n_cells = block_scores(results, metric, shape_of, variants)
    return analyse(scores, metric, n_cells)


def bootstrap_median(
    values: pd.Series,
    groups: pd.Series,
    *,
    seed: int = SEED,
    n_resamples: int = N_RESAMPLES,
    level: float = LEVEL,
) -> tuple[float, float, float]:
    """Median of ``values`` and its percentile bootstrap interval resampling whole groups.

    Parameters
    ----------
    values : pandas.Series
        Finite values (one per cell).
    groups : pandas.Series
        The group (shape) of each value, same index.
    seed, n_resamples, level
        Generator seed, number of resamples, coverage.

    Returns
    -------
    (median, low, high)
        NaN for all three when there is no value.
    """
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    if n_resamples < 1:
        raise ValueError(f"n_resamples must be >= 1, got {n_resamples}")
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return math.nan, math.nan, math.nan
    if not np.isfinite(v).all():
        raise ValueError("bootstrap_median needs finite values")
    codes, uniques = pd.factorize(np.asarray(groups))
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(uniques), size=(n_resamples, len(uniques)))
    meds = _resampled_medians(v, codes, picks)
    tail = 100.0 * (1.0 - level) / 2.0
    low, high = np.percentile(meds, [tail, 100.0 - tail])
    return float(np.median(v)), float(low), float(high)


def _resampled_medians(values: np.ndarray, codes: np.ndarray, picks: np.ndarray) -> np.ndarray:
    """Median of every resample: the groups ``picks[r]`` drawn, their values concatenated.

    Equal, bit for bit, to ``np.median`` of each concatenation, without building them:
    a resample holds ``counts[r, c]`` copies of every value of group ``c``, so on the
    sorted values its cumulative copy counts locate the two middle order statistics
    (one when the total is odd), whose mean is the median.
    """
    n = len(picks)
    counts = np.zeros((n, int(codes.max()) + 1), dtype=np.int64)
    np.add.at(counts, (np.arange(n)[:, None], picks), 1)
    order = np.argsort(values, kind="stable")
    ordered = values[order]
    cum = np.cumsum(counts[:, codes[order]], axis=1)
    total = cum[:, -1:]
    lower = (cum <= (total - 1) // 2).sum(axis=1)
    upper = (cum <= total // 2).sum(axis=1)
    return (ordered[lower] + ordered[upper]) / 2.0


def median_intervals(
    results: pd.DataFrame,
    metric: str,
    shape_of: Mapping[str, str],
    variants: Sequence[str],
    **kwargs: float,
) -> pd.DataFrame:
    """Per variant: cells, median of ``metric`` and its bootstrap interval (shapes resampled).

    Every finite value of the variant counts (not only the complete blocks of
    :func:`block_scores`), as in the ranking tables' median.
    """
    df = validated_results(results)
    sub = df[(df["metric"] == metric) & np.isfinite(df["value"].to_numpy(dtype=float))]
    rows = {}
    for v in variants:
        cells = sub[sub["variant"] == v]
        shapes = cells["scenario"].map(lambda s: shape_of.get(s, s))
        med, lo, hi = bootstrap_median(cells["value"], shapes, **kwargs)  # type: ignore[arg-type]
        rows[v] = {"cells": float(len(cells)), "median": med, "95% low": lo, "95% high": hi}
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "variant"
    return table


def statistics_table(st: MetricStatistics, intervals: pd.DataFrame) -> pd.DataFrame:
    """One metric's table: band, mean rank, median and its interval, by mean rank."""
    order = list(st.mean_ranks.index) + [v for v in intervals.index if v not in st.mean_ranks]
    table = intervals.reindex(order)
    table.insert(0, "mean rank", st.mean_ranks.reindex(order))
    table.insert(0, "band", st.bands.reindex(order).fillna("n/a"))
    table.index.name = "variant"
    return table


def headline_bands(
    analyses: Mapping[str, MetricStatistics], variants: Sequence[str]
) -> pd.DataFrame:
    """Variant x metric bands, then the mean and spread of the variants' positions.

    The position of a variant on a metric is its place (1..k) in the mean-rank order; the
    last two columns are the mean and the standard deviation (``ddof=0``) of its positions
    over the metrics that compare the most variants (a place among 3 and a place among 8
    are not the same number: the via-point metric, which few variants have, is left out of
    the mean).  Rows: by mean position, ties by name.
    """
    bands = pd.DataFrame(
        {m: st.bands.reindex(list(variants)) for m, st in analyses.items()}, index=list(variants)
    ).fillna("n/a")
    widest = max((len(st.mean_ranks) for st in analyses.values()), default=0)
    positions = pd.DataFrame(
        {
            m: pd.Series(np.arange(1, len(st.mean_ranks) + 1, dtype=float), st.mean_ranks.index)
            for m, st in analyses.items()
            if len(st.mean_ranks) == widest
        }
    ).reindex(list(variants))
    bands["mean position"] = positions.mean(axis=1, skipna=True)
    bands["sd"] = positions.std(axis=1, ddof=0, skipna=True)
    bands = bands.assign(_name=bands.index).sort_values(["mean position", "_name"])
    bands = bands.drop(columns="_name")
    bands.index.name = "variant"
    return bands


def omnibus_table(analyses: Mapping[str, MetricStatistics]) -> pd.DataFrame:
    """Per metric: the test, its statistic and p-value, blocks, cells, variants compared."""
    rows = {
        m: {
            "test": st.test,
            "statistic": st.statistic,
            "p-value": st.p_value,
            "shapes": float(st.n_blocks),
            "cells": float(st.n_cells),
            "variants": float(len(st.mean_ranks)),
        }
        for m, st in analyses.items()
    }
    table = pd.DataFrame.from_dict(rows, orient="index")
    table.index.name = "metric"
    return table
