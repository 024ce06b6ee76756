"""Significance of the LASA rankings: Friedman over the shapes, Nemenyi, bands, intervals."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scikit_posthocs as sp
from dmpbench.reports.lasa_significance import findings, significance, significant_pairs
from dmpbench.reports.lasa_statistics import (
    ALPHA,
    analyse,
    block_scores,
    bootstrap_median,
    headline_bands,
    median_intervals,
    metric_statistics,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats


def _tidy(values: dict[str, np.ndarray], metric: str = "shape_error.norm", per_shape: int = 3):
    """Tidy rows: ``values[v]`` has one value per cell; cells are grouped into shapes."""
    rows = []
    for v, vals in values.items():
        for i, x in enumerate(vals):
            rows.append((f"s{i // per_shape:02d}_c{i % per_shape}", v, metric, float(x), ""))
    df = pd.DataFrame(rows, columns=["scenario", "variant", "metric", "value", "note"])
    shape_of = {s: s.split("_", 1)[0] for s in df["scenario"]}
    return df, shape_of


def _separated(n_shapes: int = 20, per_shape: int = 3, seed: int = 0):
    rng = np.random.default_rng(seed)
    n = n_shapes * per_shape
    return {
        "good": rng.uniform(0.0, 1.0, n),
        "mid": rng.uniform(10.0, 11.0, n),
        "bad": rng.uniform(20.0, 21.0, n),
    }


def test_clearly_separated_variants_get_distinct_bands_and_a_tiny_friedman_p() -> None:
    df, shape_of = _tidy(_separated())
    st_ = metric_statistics(df, "shape_error.norm", shape_of, ["bad", "mid", "good"])
    assert st_.test == "friedman" and st_.n_blocks == 20 and st_.n_cells == 60
    assert st_.p_value < 1e-6
    assert list(st_.mean_ranks.index) == ["good", "mid", "bad"]
    assert list(st_.bands) == ["1", "2", "3"]
    assert st_.significant("good", "bad")


def test_friedman_and_nemenyi_are_the_libraries_on_the_shape_medians() -> None:
    rng = np.random.default_rng(3)
    n = 15 * 4
    values = {v: rng.normal(loc, 1.0, n) ** 2 for v, loc in (("a", 0.0), ("b", 0.6), ("c", 1.5))}
    df, shape_of = _tidy(values, per_shape=4)
    scores, n_cells = block_scores(df, "shape_error.norm", shape_of, ["a", "b", "c"])
    wide = df.pivot(index="scenario", columns="variant", values="value")
    wide["shape"] = [shape_of[s] for s in wide.index]
    expected = wide.groupby("shape")[["a", "b", "c"]].median()
    pd.testing.assert_frame_equal(scores, expected, check_names=False)
    assert n_cells == n
    st_ = analyse(scores, "shape_error.norm", n_cells)
    ref = stats.friedmanchisquare(*(expected[c] for c in "abc"))
    assert st_.p_value == pytest.approx(ref.pvalue, rel=1e-12)
    assert st_.p_value < ALPHA
    nem = sp.posthoc_nemenyi_friedman(expected.to_numpy())
    nem.index = nem.columns = ["a", "b", "c"]
    for u in "abc":
        for v in "abc":
            assert st_.p_values.loc[u, v] == pytest.approx(float(nem.loc[u, v]), rel=1e-12)


def test_indistinguishable_variants_share_one_band() -> None:
    rng = np.random.default_rng(1)
    same = rng.uniform(0.0, 1.0, 30)
    df, shape_of = _tidy({"a": same, "b": same.copy(), "c": same.copy()})
    st_ = metric_statistics(df, "shape_error.norm", shape_of, ["a", "b", "c"])
    assert st_.p_value == 1.0
    assert set(st_.bands) == {"1–3"}
    assert (st_.p_values.to_numpy() == 1.0).all()  # nothing told apart without the omnibus


def test_badness_direction_decides_the_order() -> None:
    """LDLJ is better high: the variant with the largest values ranks first."""
    vals = _separated()
    df, shape_of = _tidy(vals, metric="jerk.ldlj")
    st_ = metric_statistics(df, "jerk.ldlj", shape_of, list(vals))
    assert list(st_.mean_ranks.index) == ["bad", "mid", "good"]


def test_a_missing_cell_drops_that_scenario_for_every_variant() -> None:
    vals = _separated(n_shapes=5)
    vals["mid"][0] = np.nan
    df, shape_of = _tidy(vals)
    _, n_cells = block_scores(df, "shape_error.norm", shape_of, list(vals))
    assert n_cells == 14
    vals["none"] = np.full(15, np.nan)  # a variant without any value is not compared
    df, shape_of = _tidy(vals)
    scores, _ = block_scores(df, "shape_error.norm", shape_of, list(vals))
    assert "none" not in scores.columns


def test_a_not_reached_value_ranks_worst_instead_of_dropping_the_cell() -> None:
    vals = _separated(n_shapes=5)
    vals["good"][:3] = np.nan  # shape s00: never reached
    df, shape_of = _tidy(vals)
    df["state"] = np.where(df["value"].isna(), "not reached", "")
    scores, n_cells = block_scores(df, "shape_error.norm", shape_of, list(vals))
    assert n_cells == 15  # no cell dropped
    assert scores.loc["s00", "good"] == np.inf
    assert scores.loc["s00"].idxmax() == "good" and scores.loc["s01"].idxmin() == "good"


def test_a_failed_cell_ranks_worst_whatever_its_value() -> None:
    """The best values, on cells whose failure verdict is 1, earn the last rank."""
    vals = _separated()
    df, shape_of = _tidy(vals)
    verdicts = df[df["variant"] == "good"].assign(metric="failure.any", value=1.0)
    df = pd.concat([df, verdicts], ignore_index=True)
    st_ = metric_statistics(df, "shape_error.norm", shape_of, list(vals))
    assert st_.n_cells == 60
    assert list(st_.mean_ranks.index) == ["mid", "bad", "good"]
    assert st_.significant("good", "mid")


def test_a_failed_or_timed_out_run_ranks_worst_and_n_a_is_left_out() -> None:
    vals = _separated(n_shapes=6)
    vals["good"][:3], vals["mid"][3:6], vals["bad"][6:9] = np.nan, np.nan, np.nan
    df, shape_of = _tidy(vals)
    state = {"good": "failed", "mid": "timed out", "bad": "n/a"}
    df["state"] = [
        state[v] if np.isnan(x) else "" for v, x in zip(df["variant"], df["value"], strict=True)
    ]
    scores, n_cells = block_scores(df, "shape_error.norm", shape_of, list(vals))
    assert n_cells == 15  # only the three n/a cells are left out
    assert scores.loc["s00", "good"] == scores.loc["s01", "mid"] == np.inf
    assert "s02" not in scores.index  # every cell of shape s02 was n/a for "bad"


def test_two_variants_use_the_wilcoxon_signed_rank_test() -> None:
    vals = _separated()
    del vals["mid"]
    df, shape_of = _tidy(vals)
    st_ = metric_statistics(df, "shape_error.norm", shape_of, list(vals))
    assert st_.test == "wilcoxon" and st_.p_value < ALPHA
    assert list(st_.bands) == ["1", "2"]


@settings(max_examples=30, deadline=None)
@given(
    st.lists(
        st.lists(st.floats(0.0, 10.0, allow_nan=False), min_size=4, max_size=4),
        min_size=3,
        max_size=12,
    )
)
def test_every_band_contains_the_variants_place_in_the_mean_rank_order(rows) -> None:
    scores = pd.DataFrame(rows, columns=["a", "b", "c", "d"])
    st_ = analyse(scores, "shape_error.norm", len(rows))
    for place, v in enumerate(st_.mean_ranks.index, start=1):
        band = str(st_.bands[v])
        lo, _, hi = band.partition("–")
        assert int(lo) <= place <= int(hi or lo)


def test_bootstrap_is_seeded_and_brackets_the_median() -> None:
    rng = np.random.default_rng(5)
    values = pd.Series(rng.lognormal(size=90))
    groups = pd.Series(np.repeat(np.arange(30), 3))
    a = bootstrap_median(values, groups)
    b = bootstrap_median(values, groups)
    assert a == b
    med, lo, hi = a
    assert med == pytest.approx(float(np.median(values)))
    assert lo <= med <= hi and lo < hi
    assert bootstrap_median(values, groups, seed=1) != a


def test_bootstrap_resamples_whole_shapes() -> None:
    """Identical shapes: every resample has the same median, the interval collapses."""
    one_shape = np.array([1.0, 2.0, 7.0])
    values = pd.Series(np.tile(one_shape, 10))
    groups = pd.Series(np.repeat(np.arange(10), 3))
    med, lo, hi = bootstrap_median(values, groups)
    assert med == lo == hi == 2.0


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.integers(0, 7), min_size=1, max_size=60),
    st.integers(0, 2**32 - 1),
    st.booleans(),
)
def test_bootstrap_interval_is_the_percentiles_of_concatenated_resamples(
    group_list: list[int], seed: int, ties: bool
) -> None:
    """Without concatenating, the resampled medians are those of the concatenations, exactly."""
    rng = np.random.default_rng(seed)
    groups = pd.Series(group_list)
    values = rng.standard_normal(len(groups))
    values = np.round(values, 1) if ties else values
    codes, uniques = pd.factorize(groups.to_numpy())
    by_group = [values[codes == i] for i in range(len(uniques))]
    picks = np.random.default_rng(3).integers(0, len(uniques), size=(50, len(uniques)))
    naive = [np.median(np.concatenate([by_group[i] for i in row])) for row in picks]
    tail = 100.0 * (1.0 - 0.95) / 2.0  # as bootstrap_median computes the 95 % tails
    expected = (float(np.median(values)), *np.percentile(naive, [tail, 100.0 - tail]))
    got = bootstrap_median(pd.Series(values), groups, seed=3, n_resamples=50)
    assert got == tuple(float(x) for x in expected)


def test_bootstrap_bad_input_is_a_clear_error() -> None:
    v, g = pd.Series([1.0, 2.0]), pd.Series([0, 1])
    with pytest.raises(ValueError, match="level"):
        bootstrap_median(v, g, level=1.5)
    with pytest.raises(ValueError, match="n_resamples"):
        bootstrap_median(v, g, n_resamples=0)
    with pytest.raises(ValueError, match="finite"):
        bootstrap_median(pd.Series([1.0, np.nan]), g)
    assert all(math.isnan(x) for x in bootstrap_median(pd.Series([], dtype=float), g[:0]))


def test_median_intervals_count_every_finite_cell() -> None:
    vals = _separated(n_shapes=4)
    vals["mid"][:2] = np.nan
    df, shape_of = _tidy(vals)
    iv = median_intervals(df, "shape_error.norm", shape_of, list(vals))
    assert iv.loc["mid", "cells"] == 10 and iv.loc["good", "cells"] == 12
    assert iv.loc["good", "median"] == pytest.approx(float(np.median(vals["good"])))


def test_headline_shows_mean_position_only_with_its_spread(tmp_path: Path) -> None:
    vals = _separated()
    df1, shape_of = _tidy(vals, metric="shape_error.norm")
    df2, _ = _tidy({"good": vals["bad"], "mid": vals["mid"], "bad": vals["good"]}, "rmse_demo.norm")
    df = pd.concat([df1, df2], ignore_index=True)
    sig = significance(
        df,
        [("shape_error.norm", "E"), ("rmse_demo.norm", "R")],
        shape_of,
        ["good", "mid", "bad"],
        tmp_path,
        tmp_path / "figures",
    )
    assert sig is not None
    bands = headline_bands(sig.analyses, ["good", "mid", "bad"])
    assert bands.loc["good", "mean position"] == 2.0 and bands.loc["good", "sd"] == 1.0
    assert bands.loc["mid", "sd"] == 0.0
    assert (tmp_path / "bands.csv").is_file() and (tmp_path / "friedman.csv").is_file()
    assert (tmp_path / "stats_shape_error.norm.csv").is_file()
    png = tmp_path / "figures" / "cd_shape_error.norm.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_significant_pairs_are_exactly_the_pairs_the_post_hoc_test_tells_apart() -> None:
    df, shape_of = _tidy(_separated())
    st_ = metric_statistics(df, "shape_error.norm", shape_of, ["bad", "mid", "good"])
    pairs = significant_pairs({"shape_error.norm": st_})
    expected = {
        (a, b)
        for a in st_.mean_ranks.index
        for b in st_.mean_ranks.index
        if st_.mean_ranks[a] < st_.mean_ranks[b] and st_.significant(a, b)
    }
    assert set(zip(pairs["better"], pairs["worse"], strict=True)) == expected
    assert ("good", "bad") in expected
    assert (pairs["p-value"] < ALPHA).all()
    [sentence] = findings(pairs, ["shape_error.norm"], {"shape_error.norm": "E_shape"})
    assert sentence.startswith("**E_shape**: `good` better than ")
    assert "`bad`" in sentence


def test_findings_say_so_when_no_difference_is_significant() -> None:
    rng = np.random.default_rng(1)
    same = rng.uniform(0.0, 1.0, 30)
    df, shape_of = _tidy({"a": same, "b": same.copy(), "c": same.copy()})
    st_ = metric_statistics(df, "shape_error.norm", shape_of, ["a", "b", "c"])
    pairs = significant_pairs({"shape_error.norm": st_})
    assert pairs.empty
    assert findings(pairs, ["shape_error.norm"], {}) == [
        "**shape_error.norm**: no difference is significant."
    ]


def test_a_variant_that_fails_every_cell_is_compared_and_ranks_last() -> None:
    vals = _separated(n_shapes=10)
    vals["bad"][:] = np.nan
    df, shape_of = _tidy(vals)
    df["state"] = np.where(df["value"].isna(), "timed out", "")
    st_ = metric_statistics(df, "shape_error.norm", shape_of, list(vals))
    assert list(st_.mean_ranks.index) == ["good", "mid", "bad"]
    assert st_.test == "friedman" and st_.significant("good", "bad")
