"""The committed paper suite's verdicts: built-in variants fail only where the paper shows it.

Fig. 1 is the paper's demonstration of the classical scaling's defects (overscaling,
freezing, mirroring); everywhere else no built-in variant may jump in position,
misreport its state or miss the goal (docs/method-metrics.md §1.8).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

RESULTS = Path(__file__).resolve().parents[1] / "results" / "paper" / "results.csv"
#: The Fig. 1 scenarios (docs/method-scenarios.md §1).
FIG1 = {"close_endpoints", "goal_at_start", "mirroring"}
PEERS = {"mp_dmp", "mp_promp", "pydmps_dmp", "mp_cartesian_dmp"}
PEERS |= {f"{p}@defaults" for p in ("mp_dmp", "mp_promp", "mp_cartesian_dmp")}


def _rows(metric: str) -> pd.DataFrame:
    df = pd.read_csv(RESULTS)
    sub = df[(df["metric"] == metric) & ~df["variant"].isin(PEERS)]
    return sub.dropna(subset=["value"])


def test_built_in_variants_fail_only_in_fig1() -> None:
    failed = _rows("failure.any")
    assert len(failed) >= 45  # built-in cells that ran (49)
    bad = failed[(failed["value"] != 0.0) & ~failed["scenario"].isin(FIG1)]
    assert bad.empty, bad[["scenario", "variant"]].to_string()


def test_no_built_in_variant_jumps_or_misreports_anywhere() -> None:
    for reason in ("failure.position_jump", "failure.inconsistent_state"):
        rows = _rows(reason)
        assert len(rows) >= 45 and (rows["value"] == 0.0).all(), reason


def test_fig1_failures_are_the_classical_scalings() -> None:
    failed = _rows("failure.any")
    names = set(failed.loc[failed["value"] != 0.0, "variant"])
    assert names <= {"dmp", "dmp_rot", "dmp_bio_plus"}
    ok = failed[failed["variant"].isin({"dmp_pp", "vmp"})]
    assert (ok["value"] == 0.0).all()
