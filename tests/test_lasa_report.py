"""The LASA sweep report and ``dmpbench reproduce --suite lasa``.

A small real sweep (2 shapes x 8 scenarios x the 5 position variants, run with
``run_sweep`` and the suite's metric list) is reported once per module; the
ranking tables are checked against statistics computed here directly from
``results.csv``.
"""

from __future__ import annotations

import csv
import math
import os
import re
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.engine.sweep import run_sweep
from dmpbench.metrics.builtin import COARSE_GRID, SIMILARITY_GRID
from dmpbench.metrics.registry import evaluate
from dmpbench.reports import cli
from dmpbench.reports.cli import reproduce
from dmpbench.reports.figures import STYLES
from dmpbench.reports.lasa_report import LASA_METRICS, build_lasa_report, ranking
from dmpbench.scenarios import lasa
from dmpbench.scenarios import scenario as registry
from dmpbench.variants import peers

from dmpbench import metrics, variants
from dmpbench.source import committed_results_dir, repository_root

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
VARIANTS = ["dmp", "dmp_bio_plus", "dmp_pp", "dmp_rot", "vmp"]
#: ... and, with the ``peers`` extra, the peers' position variants (not the pose-only one).
SUITE_VARIANTS = sorted(
    VARIANTS
    + [
        p.name
        for p in peers.installed_peers()
        if "orientation" not in variants.get(p.name).requires
    ]
)
CASES = (
    "ring04",
    "ring10",
    "line01",
    "line06",
    "dynamic_goal",
    "via_point",
    "start02",
    "startgoal_translate",
    "heldout2",  # scored against human demonstration 2: its own section, not in the rankings
)
SHAPES = ("Angle", "Sine")
#: line01 is alpha = 0 (goal at the start: the classical DMPs do not move).
SCENARIOS = [f"lasa_{shape}_{case}" for shape in SHAPES for case in CASES]
RANKED = [s for s in SCENARIOS if "_heldout" not in s]


def _metrics() -> list[str]:
    return list(lasa.grid_config()["metrics"])


@pytest.fixture(scope="module")
def lasa_report(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    run_dir = tmp_path_factory.mktemp("lasa_run")
    out = tmp_path_factory.mktemp("lasa_report")
    run_sweep(
        SCENARIOS,
        VARIANTS,
        run_dir,
        jobs=1,
        evaluate=partial(evaluate, names=_metrics()),
        progress=False,
    )
    build_lasa_report(run_dir, out)
    return run_dir, out


def _raw_results(run_dir: Path) -> list[dict[str, str]]:
    """The ranked rows of the run (the held-out cells have their own section)."""
    with (run_dir / "results.csv").open(newline="") as fh:
        return [r for r in csv.DictReader(fh) if "_heldout" not in r["scenario"]]


def _ranked(df: pd.DataFrame) -> pd.DataFrame:
    return df[~df.scenario.str.contains("_heldout")]


def _expected_stats(rows: list[dict[str, str]], metric: str, variant: str, how: str) -> dict:
    vals = [
        float(r["value"])
        for r in rows
        if r["metric"] == metric and r["variant"] == variant and r["value"] != "NaN"
    ]
    if not vals:
        return {"n": 0}
    bad = {"lower": lambda v: v, "higher": lambda v: -v, "one": lambda v: abs(v - 1.0)}[how]
    ordered = sorted(vals)
    mid = len(ordered) // 2
    median = ordered[mid] if len(ordered) % 2 else 0.5 * (ordered[mid - 1] + ordered[mid])
    return {
        "n": len(vals),
        "mean": sum(vals) / len(vals),
        "median": median,
        "worst": max(vals, key=bad),
        "key": sum(bad(v) for v in vals) / len(vals),
    }


def got_share(table: pd.DataFrame, variant: str) -> float:
    """The ranking table's ``failed`` share of ``variant`` (0 without verdict rows)."""
    x = float(table.loc[variant, "failed"])
    return 0.0 if math.isnan(x) else x


def _read_ranking(path: Path) -> pd.DataFrame:
    return pd.read_csv(path, index_col="variant", na_values=["n/a"])


@pytest.mark.parametrize(
    ("metric", "how"),
    [
        ("shape_error.norm", "lower"),
        ("goal_error.position", "lower"),
        ("via_point_error.max", "lower"),
        ("frechet_coarse", "lower"),
        ("amplitude_ratio.overscaling", "one"),
        ("peak_velocity_ratio.ratio", "one"),
        ("jerk.ldlj", "higher"),
    ],
)
def test_ranking_table_matches_statistics_of_results_csv(lasa_report, metric, how) -> None:
    run_dir, out = lasa_report
    rows = _raw_results(run_dir)
    table = _read_ranking(out / "tables" / f"ranking_{metric}.csv")
    assert sorted(table.index) == sorted(VARIANTS)
    expected = {v: _expected_stats(rows, metric, v, how) for v in VARIANTS}
    for v, exp in expected.items():
        got = table.loc[v]
        assert got["cells"] == exp["n"]
        assert got["cells"] + got["n/a"] == len(RANKED)  # every ranked cell counted once
        if exp["n"] == 0:
            assert math.isnan(got["rank"]) and math.isnan(got["mean"])
            continue
        for col in ("mean", "median", "worst"):
            assert got[col] == pytest.approx(exp[col], rel=1e-9, abs=1e-15), (v, col)
        if how == "one":
            assert got["mean |r-1|"] == pytest.approx(exp["key"], rel=1e-9)
    ranked = [v for v in VARIANTS if expected[v]["n"]]
    verdicts = [r for r in rows if r["metric"] == "failure.any" and r["value"] != "NaN"]

    def failed_share(v: str) -> float:
        mine = [float(r["value"]) for r in verdicts if r["variant"] == v]
        return sum(mine) / len(mine) if mine else 0.0

    for v in ranked:
        assert got_share(table, v) == pytest.approx(failed_share(v), rel=1e-9)  # CSV: 10 digits
    order = sorted(ranked, key=lambda v: (failed_share(v), expected[v]["key"]))
    assert list(table.index[: len(order)]) == order  # fewest failures, then least bad first
    assert list(table["rank"].iloc[: len(order)]) == list(range(1, len(order) + 1))


def test_variants_without_via_points_are_unranked_on_via_point_error(lasa_report) -> None:
    _, out = lasa_report
    table = _read_ranking(out / "tables" / "ranking_via_point_error.max.csv")
    for v in ("dmp", "dmp_rot", "dmp_bio_plus"):
        assert math.isnan(table.loc[v, "rank"]) and table.loc[v, "cells"] == 0
    assert set(table.dropna(subset=["rank"]).index) == {"dmp_pp", "vmp"}
    md = (out / "tables" / "ranking_via_point_error.max.md").read_text()
    tex = (out / "tables" / "ranking_via_point_error.max.tex").read_text()
    best = table.index[0]
    assert f"(`{best}`) | **1** |" in md and "| median ↓ [m] |" in md
    assert " & \\textbf{1} & " in tex and "median $\\downarrow$ [m]" in tex
    assert "\\toprule" in tex


def test_headline_ranks_are_the_ranking_tables_ranks(lasa_report) -> None:
    _, out = lasa_report
    ranks = pd.read_csv(out / "tables" / "ranks.csv", index_col="variant", na_values=["n/a"])
    for metric, _, _ in LASA_METRICS:
        table = _read_ranking(out / "tables" / f"ranking_{metric}.csv")
        pd.testing.assert_series_equal(
            ranks[metric].sort_index(), table["rank"].sort_index(), check_names=False
        )
    mean = ranks.drop(columns="mean rank").mean(axis=1)
    np.testing.assert_allclose(ranks["mean rank"], mean)
    assert list(ranks["mean rank"]) == sorted(ranks["mean rank"])


def test_figures_are_non_empty_pngs_and_index_links_resolve(lasa_report) -> None:
    _, out = lasa_report
    index = (out / "index.md").read_text()
    pngs = sorted((out / "figures").glob("*.png"))
    names = {p.name for p in pngs}
    expected = {f"box_{m}.png" for m, _, _ in LASA_METRICS} | {"shapes_ring04.png"}
    expected |= {f"cd_{m}.png" for m, _, _ in LASA_METRICS}  # a CD diagram per headline metric
    expected |= {
        f"heldout_cd_{m}.png"
        for m in ("dtw_coarse", "frechet_coarse", "shape_error.norm", "goal_error.position")
    }
    assert expected == names
    for p in pngs:
        data = p.read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 10_000, p
        assert f"(figures/{p.name})" in index
    links = re.findall(r"\]\(([^)]+)\)", index)
    assert len(links) >= 4 * len(LASA_METRICS)
    for link in links:
        assert (out / link).is_file(), link
    assert "results.csv" in links and "meta.json" in links


def test_index_readings_are_computed_from_the_data(lasa_report) -> None:
    run_dir, out = lasa_report
    index = (out / "index.md").read_text()
    df = _ranked(pd.read_csv(run_dir / "results.csv"))
    table = ranking(df, "shape_error.norm")
    sub = df[df.metric == "shape_error.norm"].dropna(subset=["value"])
    medians = sub.groupby("variant").value.median()
    best, worst = medians.idxmin(), medians.idxmax()
    section = index.split("## shape error", 1)[1].split("\n## ", 1)[0]
    assert f"Best median: {STYLES[best]['label']} (" in section
    assert f"worst: {STYLES[worst]['label']} (" in section
    assert f"(`{table.index[0]}`) | **1** |" in section  # the ranking table, best first
    assert f"{len(SHAPES)} shapes × {len(CASES)} scenarios" in index
    assert "0 failed" in index


def test_small_multiples_pick_shapes_by_median_shape_error(lasa_report) -> None:
    run_dir, out = lasa_report
    df = _ranked(pd.read_csv(run_dir / "results.csv"))
    sub = df[df.metric == "shape_error.norm"].dropna(subset=["value"])
    sub = sub.assign(shape=sub.scenario.str.split("_").str[1])
    easiest = sub.groupby("shape").value.median().sort_values().index.tolist()
    index = (out / "index.md").read_text()
    assert f"Shapes {', '.join(easiest)} (easiest to hardest" in index


def test_results_do_not_depend_on_jobs(tmp_path: Path) -> None:
    names = SCENARIOS[:3]
    ev = partial(evaluate, names=_metrics())
    for jobs in (1, 2):
        run_sweep(names, VARIANTS, tmp_path / f"j{jobs}", jobs=jobs, evaluate=ev, progress=False)
    one = (tmp_path / "j1" / "results.csv").read_text()
    two = (tmp_path / "j2" / "results.csv").read_text()
    assert one == two


@pytest.mark.parametrize("name", ["lasa_Sine_ring04", "lasa_Angle_dynamic_goal"])
def test_coarse_curve_distances_stay_close_to_the_300_point_ones(name: str) -> None:
    """Subsampling a curve moves a discrete curve distance by at most ~ one coarse step."""
    cell = run_cell(registry.get(name), "dmp_pp")
    vals = dict(
        (m, v) for m, v, _ in evaluate(cell, ["dtw", "dtw_coarse", "frechet", "frechet_coarse"])
    )
    y = cell.trajectory.y
    step = np.linalg.norm(np.diff(y, axis=0), axis=1).sum() / (COARSE_GRID - 1)
    assert COARSE_GRID < SIMILARITY_GRID
    for fine, coarse in (("dtw", "dtw_coarse"), ("frechet", "frechet_coarse")):
        assert abs(vals[coarse] - vals[fine]) <= step, (fine, vals[fine], vals[coarse], step)


# --------------------------------------------------------------------------- #
# the CLI
# --------------------------------------------------------------------------- #
def test_reproduce_unknown_suite_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["reproduce", "--suite", "no_such_suite", "--quiet"]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "unknown suite 'no_such_suite'" in err and "paper, pose, lasa" in err


def test_reproduce_defaults_to_the_paper_suite() -> None:
    args = cli.build_parser().parse_args(["reproduce"])
    assert args.suite == "paper" and args.out is None and args.jobs == min(2, os.cpu_count() or 1)
    assert cli.REPRODUCTIONS["paper"].results == "paper"
    general = cli.REPRODUCTIONS["paper"].metrics()  # every metric but the perturbation ones
    assert general is not None and "goal_error" in general
    assert set(general) == {m for m in metrics.available() if not m.startswith("perturbation_")}
    assert cli.REPRODUCTIONS["lasa"].results == "lasa"


def test_reproduce_writes_into_the_checkouts_results_folder_from_any_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The default output is resolved from the repository, not the working directory."""
    monkeypatch.chdir(tmp_path)
    root = Path(__file__).resolve().parents[1]
    assert committed_results_dir("paper") == root / "results" / "paper"
    assert repository_root() == root


def test_reproduce_outside_a_checkout_needs_out(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(reproduce, "committed_results_dir", lambda _suite: None)
    assert cli.main(["reproduce", "--quiet"]) == cli.EXIT_USAGE
    assert "pass --out DIR" in capsys.readouterr().err


def test_lasa_runs_the_position_variants_that_apply() -> None:
    names = registry.suite("lasa")
    chosen = cli.suite_variants(names)
    assert chosen == SUITE_VARIANTS  # the MPC variants need kinematic limits no LASA scenario has
    assert set(chosen) < set(cli.paper_variants())


def test_reproduce_lasa_wires_suite_variants_metrics_and_report(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls = {}
    subset = ["lasa_Angle_ring04", "lasa_Angle_via_point"]

    def small_sweep(names, variant_names, out, jobs, resume, progress=True, **kw):
        calls.update(n_names=len(names), variants=variant_names, jobs=jobs, **kw)
        run_sweep(
            subset,
            variant_names,
            out,
            jobs=1,
            evaluate=partial(evaluate, names=kw["metric_names"]),
            progress=False,
        )

    monkeypatch.setattr(reproduce, "sweep", small_sweep)
    out = tmp_path / "report"
    assert cli.main(["reproduce", "--suite", "lasa", "--out", str(out), "--jobs", "2"]) == 0
    assert calls["n_names"] == len(registry.suite("lasa"))
    assert calls["variants"] == SUITE_VARIANTS and calls["jobs"] == 2
    assert calls["metric_names"] == _metrics()
    assert (out / "index.md").is_file() and (out / "tables" / "ranks.csv").is_file()
    assert not (out / "trajectories").exists()  # the raw run stays out of the report


def test_new_start_section_ranks_only_the_new_start_cells(lasa_report) -> None:
    """the new starts have their own ranks, computed from their cells alone."""
    run_dir, out = lasa_report
    index = (out / "index.md").read_text()
    assert "## New start points" in index
    section = index.split("## New start points", 1)[1].split("\n## ", 1)[0]
    df = _ranked(pd.read_csv(run_dir / "results.csv"))
    new = [
        f"lasa_{shape}_{case}" for shape in SHAPES for case in ("start02", "startgoal_translate")
    ]
    sub = df[df.scenario.isin(new)]
    ranks = pd.read_csv(
        out / "tables" / "new_starts_ranks.csv", index_col="variant", na_values=["n/a"]
    )
    assert "via_point_error.max" not in ranks.columns  # no via-point among the new starts
    for metric in ("shape_error.norm", "goal_error.position", "jerk.ldlj"):
        expected = ranking(sub, metric, VARIANTS)["rank"]
        pd.testing.assert_series_equal(
            ranks[metric].sort_index(), expected.sort_index(), check_names=False, check_dtype=False
        )
    assert list(ranks["mean rank"]) == sorted(ranks["mean rank"])
    medians = pd.read_csv(out / "tables" / "new_starts_medians.csv", index_col="variant")
    shape = df[df.metric == "shape_error.norm"]
    for v in VARIANTS:
        ring = shape[(shape.variant == v) & shape.scenario.str.endswith("start02")]
        assert medians.loc[v, "E_shape: start ring"] == pytest.approx(ring.value.median())
        demo_start = shape[(shape.variant == v) & ~shape.scenario.isin(new)]
        assert medians.loc[v, "E_shape: demo start"] == pytest.approx(demo_start.value.median())
    assert "(new_starts_ranks.csv)" not in section  # links are relative to tables/
    assert "(tables/new_starts_ranks.csv)" in section


# --------------------------------------------------------------------------- #
# significance and the held-out demonstrations
# --------------------------------------------------------------------------- #
def test_headline_gives_bands_friedman_p_values_and_a_cd_diagram_per_metric(lasa_report) -> None:
    _, out = lasa_report
    index = (out / "index.md").read_text()
    headline = index.split("## Headline", 1)[1].split("\n## ", 1)[0]
    assert "Friedman p-values over the shapes:" in headline
    assert "mean position ± sd" in headline
    friedman = pd.read_csv(out / "tables" / "friedman.csv", index_col="metric")
    assert set(friedman.index) == {m for m, _, _ in LASA_METRICS}
    assert (
        friedman.loc["shape_error.norm", "shapes"],
        friedman.loc["shape_error.norm", "test"],
    ) == (
        len(SHAPES),
        "friedman",
    )
    for m, _, _ in LASA_METRICS:
        assert f"(figures/cd_{m}.png)" in headline
    bands = pd.read_csv(out / "tables" / "bands.csv", index_col="variant", keep_default_na=False)
    assert set(bands.index) == set(VARIANTS)
    assert bands.loc["dmp", "via_point_error.max"] == "n/a"  # no via-point support


def test_heldout_cells_are_scored_against_the_held_out_demo_and_reported_apart(
    lasa_report,
) -> None:
    run_dir, out = lasa_report
    df = pd.read_csv(run_dir / "results.csv")
    for shape in SHAPES:
        name = f"lasa_{shape}_heldout2"
        sc = registry.get(name)
        assert sc.extras["reference"] == f"lasa:{shape}/2" and sc.demo == f"lasa:{shape}"
        # ranking tables count only the ranked cells
    table = _read_ranking(out / "tables" / "ranking_shape_error.norm.csv")
    assert table.loc["dmp_pp", "cells"] == len(SHAPES) * (len(CASES) - 1)
    index = (out / "index.md").read_text()
    section = index.split("## Held-out human demonstrations", 1)[1].split("\n## ", 1)[0]
    medians = pd.read_csv(out / "tables" / "heldout_medians.csv", index_col="variant")
    held = df[df.scenario.str.contains("_heldout") & (df.metric == "dtw_coarse")]
    for v in VARIANTS:
        vals = held[held.variant == v].value
        assert medians.loc[v, "cells"] == len(SHAPES)
        assert medians.loc[v, "DTW"] == pytest.approx(vals.median())
        assert (
            medians.loc[v, "DTW 95% low"] <= medians.loc[v, "DTW"] <= medians.loc[v, "DTW 95% high"]
        )
        assert f"(`{v}`)" in section
