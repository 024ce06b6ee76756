"""Variants that game trusting metrics are failed by the verdicts (docs/method-metrics.md §1.8).

The replay-and-warp adversary (``tests/_adversaries.py``) stays close to the demo on
every shape metric and jumps by half the goal change when the goal moves: on every
LASA moving-goal scenario its jump must be a named failure, and it must not rank
first in the moving-goal family.  The noisy-report adversary reports smooth
derivatives of noisy positions: the consistency metric must flag it.
"""

from __future__ import annotations

from functools import cache

import pandas as pd
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.metrics.registry import evaluate
from dmpbench.reports.lasa_families import family_rankings
from dmpbench.scenarios import lasa
from dmpbench.scenarios.scenario import get

from ._adversaries import NoisyReport, ReplayWarp, registered

#: The metrics the LASA sweep ranks (reports.lasa_report.LASA_METRICS), and the verdicts.
RANKED = (
    "goal_error.position",
    "shape_error.norm",
    "rmse_demo.norm",
    "dtw_coarse",
    "frechet_coarse",
    "amplitude_ratio.overscaling",
    "peak_velocity_ratio.ratio",
    "peak_acceleration_ratio.ratio",
    "jerk.ldlj",
)
METRICS = [
    "goal_error",
    "shape_error",
    "rmse_demo",
    "dtw_coarse",
    "frechet_coarse",
    "amplitude_ratio",
    "peak_velocity_ratio",
    "peak_acceleration_ratio",
    "jerk",
    "state_consistency",
    "position_jump",
    "failure",
]
BUILT_IN = ("dmp_pp", "dmp", "dmp_rot", "dmp_bio_plus", "vmp")
ADVERSARY = ReplayWarp.name


@cache
def moving_goal_results() -> pd.DataFrame:
    """Tidy results of the adversary and the built-in variants on all 30 moving goals."""
    rows = []
    with registered(ReplayWarp):
        for shape in lasa.selected_shapes():
            sc = get(f"{lasa.PREFIX}{shape}_dynamic_goal")
            for v in (ADVERSARY, *BUILT_IN):
                cell = run_cell(sc, v)
                assert cell.status == "ok", cell.note
                rows += [(sc.name, v, m, val, note) for m, val, note in evaluate(cell, METRICS)]
    return pd.DataFrame(rows, columns=["scenario", "variant", "metric", "value", "note"])


def _wide(metric: str) -> pd.DataFrame:
    df = moving_goal_results()
    return df[df["metric"] == metric].pivot(index="scenario", columns="variant", values="value")


def test_the_replay_jump_is_a_named_failure_on_every_moving_goal() -> None:
    jumped = _wide("failure.position_jump")
    assert len(jumped) == len(lasa.selected_shapes()) == 30
    assert (jumped[ADVERSARY] == 1.0).all()
    assert (_wide("failure.any")[ADVERSARY] == 1.0).all()
    assert (_wide("position_jump.ratio")[ADVERSARY] > 2.0).all()  # measured: 2.2-4.4


def test_no_built_in_variant_jumps_or_misreports_at_a_moving_goal() -> None:
    for reason in ("failure.position_jump", "failure.inconsistent_state"):
        assert (_wide(reason)[list(BUILT_IN)] == 0.0).all().all(), reason
    assert (_wide("position_jump.ratio")[list(BUILT_IN)] < 0.5).all().all()


def test_the_replay_does_not_rank_first_in_the_moving_goal_family() -> None:
    df = moving_goal_results()
    cases = {n: "dynamic_goal" for n in df["scenario"].unique()}
    table = family_rankings(df, cases, RANKED, [ADVERSARY, *BUILT_IN])["moving goal"]
    assert table.index[0] != ADVERSARY
    assert table.loc[ADVERSARY, "failed"] == 1.0
    assert table.loc["dmp_pp", "failed"] == 0.0
    assert table.loc["dmp_pp", "rank"] < table.loc[ADVERSARY, "rank"]


@pytest.mark.parametrize("shape", ["Angle", "Sine", "Worm"])
def test_smooth_reports_of_noisy_positions_are_flagged(shape: str) -> None:
    with registered(NoisyReport):
        cell = run_cell(get(f"{lasa.PREFIX}{shape}_ring03"), NoisyReport.name)
    rows = {m: v for m, v, _ in evaluate(cell, ["state_consistency", "failure"])}
    assert rows["state_consistency.flagged"] == 1.0
    assert rows["state_consistency.acceleration"] > 0.9  # measured: 0.92-1.0
    assert rows["failure.inconsistent_state"] == 1.0


def test_the_noisy_adversary_is_flagged_on_a_paper_scenario() -> None:
    with registered(NoisyReport):
        cell = run_cell(get("displaced_target_a"), NoisyReport.name)
    rows = {m: v for m, v, _ in evaluate(cell, ["state_consistency"])}
    assert rows["state_consistency.flagged"] == 1.0
