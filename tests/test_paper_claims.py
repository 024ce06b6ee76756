"""The paper's claims (Sec. 4, Figs. 1-4) as numeric assertions over the ``paper`` suite.

Reference values are those of docs/method-scenarios.md §1-§3, for the metrics
of docs/method-metrics.md M4-M10.  The suite is run once per session
(``paper_run`` fixture).
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.engine.store import read_trajectory
from dmpbench.reports.report import read_results


@pytest.fixture(scope="module")
def results(paper_run):
    run_dir, _ = paper_run
    df = read_results(run_dir)
    return {(r.scenario, r.variant, r.metric): r.value for r in df.itertuples()}


@pytest.fixture(scope="module")
def traj(paper_run):
    run_dir, _ = paper_run

    def load(scenario: str, variant: str):
        path = run_dir / "trajectories" / scenario / f"{variant}.csv"
        assert path.is_file(), f"no trajectory for {scenario} x {variant}"
        return read_trajectory(path)

    return load


def value(results, scenario, variant, metric):
    key = (scenario, variant, metric)
    assert key in results, f"missing result row {key}"
    return results[key]


# ------------------------------------------------------------------ Fig. 1
def test_fig1a_classical_overscales_dmp_pp_does_not(results, traj):
    o_dmp = value(results, "close_endpoints", "dmp", "amplitude_ratio.overscaling")
    o_pp = value(results, "close_endpoints", "dmp_pp", "amplitude_ratio.overscaling")
    assert 800 < o_dmp < 1400  # K_s ~ 1080 (spec: O ~ 1080)
    assert o_pp <= 1.2
    assert traj("close_endpoints", "dmp").y.max() == pytest.approx(309.7, rel=0.02)
    assert traj("close_endpoints", "dmp_pp").y.max() == pytest.approx(0.2285, rel=0.03)


def test_fig1b_classical_does_not_move_dmp_pp_does(results):
    assert value(results, "goal_at_start", "dmp", "motion_extent") < 1e-12
    assert value(results, "goal_at_start", "dmp_pp", "motion_extent") == pytest.approx(
        0.286, rel=0.03
    )


def test_fig1c_classical_mirrors_dmp_pp_does_not(results, traj):
    assert value(results, "mirroring", "dmp", "mirroring.sign") == -1
    assert value(results, "mirroring", "dmp", "mirroring.corr") < -0.9
    # the signed-area indicator (M5) is -1 for DMP++ too (it ends below y0 by design);
    # the shape residual correlation tells mirroring apart:
    assert value(results, "mirroring", "dmp_pp", "mirroring.corr") > 0.9
    assert traj("mirroring", "dmp").y.min() == pytest.approx(-0.418, rel=0.02)
    assert traj("mirroring", "dmp_pp").y.max() == pytest.approx(0.162, rel=0.03)


@pytest.mark.parametrize("scenario", ["close_endpoints", "goal_at_start", "mirroring"])
def test_fig1_dmp_pp_reaches_the_goal_and_keeps_the_shape(results, scenario):
    assert value(results, scenario, "dmp_pp", "goal_error.position") < 1e-3
    assert value(results, scenario, "dmp_pp", "goal_error.reached") == 1
    assert value(results, scenario, "dmp_pp", "mirroring.corr") > 0.9


# ------------------------------------------------------------------ Fig. 2
def _z_excursion(y: np.ndarray) -> float:
    """Height of the z hump above the higher of its two endpoints."""
    z = y[:, 2]
    return float(z.max() - max(z[0], z[-1]))


@pytest.fixture(scope="module")
def demo_excursion():
    from dmpbench.scenarios import demos

    return _z_excursion(demos.load("comp_scalings").y)


@pytest.mark.parametrize("k", ["a", "b"])
def test_fig2ab_dmp_pp_and_classical_keep_z(traj, demo_excursion, results, k):
    name = f"displaced_target_{k}"
    assert _z_excursion(traj(name, "dmp_pp").y) / demo_excursion == pytest.approx(1, abs=0.01)
    assert value(results, name, "dmp", "amplitude_ratio.z") == pytest.approx(1, abs=0.01)
    assert traj(name, "dmp_pp").y[:, 2].max() == pytest.approx(0.2028, abs=2e-3)


@pytest.mark.parametrize("variant", ["dmp_rot", "dmp_bio_plus"])
def test_fig2ab_rotation_methods_scale_the_z_excursion(traj, demo_excursion, results, variant):
    up = _z_excursion(traj("displaced_target_a", variant).y) / demo_excursion
    down = _z_excursion(traj("displaced_target_b", variant).y) / demo_excursion
    assert up > 1.1 and down < 0.9  # uniform scaling by 1.353 (a) / 0.640 (b), then rotation
    assert value(results, "displaced_target_a", variant, "amplitude_ratio.overscaling") == (
        pytest.approx(1.35, rel=0.05)
    )


def test_fig2cd_classical_scales_z_anisotropically_and_mirrors_x(results):
    assert value(results, "displaced_target_c", "dmp", "amplitude_ratio.z") == pytest.approx(
        0.25, rel=0.02
    )
    assert value(results, "displaced_target_d", "dmp", "amplitude_ratio.z") == pytest.approx(
        1.75, rel=0.02
    )
    assert value(results, "displaced_target_c", "dmp", "amplitude_ratio.y") == pytest.approx(
        2.0, rel=0.02
    )
    assert value(results, "displaced_target_c", "dmp", "mirroring.sign.x") == -1


def test_fig2cd_dmp_pp_adapts_z_smoothly(traj):
    assert traj("displaced_target_c", "dmp_pp").y[:, 2].max() == pytest.approx(0.051, abs=0.01)
    assert traj("displaced_target_d", "dmp_pp").y[:, 2].max() == pytest.approx(0.359, abs=0.01)


@pytest.mark.parametrize("k", "abcd")
def test_fig2_dmp_pp_ends_at_the_goal(results, k):
    assert value(results, f"displaced_target_{k}", "dmp_pp", "goal_error.position") < 1e-6


# ------------------------------------------------------------------ Figs. 3-4
def test_dynamic_via_points_dmp_pp_reaches_goal_and_via_points(results):
    s = "dynamic_via_points"
    assert value(results, s, "dmp_pp", "goal_error.position") <= 1e-3
    assert value(results, s, "dmp_pp", "via_point_error.max") <= 2e-3
    assert value(results, s, "dmp_pp", "via_point_error.n_counted") >= 4


def test_dynamic_via_points_vmp_accelerates_harder_than_dmp_pp(results):
    s = "dynamic_via_points"
    a_vmp = value(results, s, "vmp", "peak_acceleration_ratio.peak")
    a_pp = value(results, s, "dmp_pp", "peak_acceleration_ratio.peak")
    assert a_vmp > 1.5 * a_pp
    assert value(results, s, "vmp", "goal_error.position") <= 1e-3


def test_dynamic_via_points_dmp_pp_stays_close_to_demo_accelerations(results):
    # DMP++'s peak acceleration stays within a small factor of the demo's (Fig. 4)
    assert value(results, "dynamic_via_points", "dmp_pp", "peak_acceleration_ratio.ratio") < 2.5
