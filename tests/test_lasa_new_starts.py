"""New start points in the LASA sweep.

The grid of ``scenarios/data/lasa.toml`` has a ring of starts around the demo's start (goal:
the demo's) and start and goal displaced together, one case being a pure translation of both.
A translation must be reproduced exactly by every variant: its trajectory minus the offset is
the run from the demo's own start to the demo's goal.  This is also what catches a spatial
scaling computed from the demo's start instead of the executed one (for a translation it would
scale by ``(g - y_d0) / (g_d - y_d0) != 1``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.scenarios import demos, lasa
from dmpbench.scenarios import scenario as registry

VARIANTS = ["dmp", "dmp_bio_plus", "dmp_pp", "dmp_rot", "vmp"]


def test_start_ring_lies_on_the_configured_circle_and_keeps_the_demo_goal() -> None:
    cfg = lasa.grid_config()["grid"]["start_ring"]
    demo = demos.load("lasa:Sine")
    span = np.linalg.norm(demo.goal - demo.y0)
    scs = [registry.get(f"lasa_Sine_start{k:02d}") for k in range(cfg["count"])]
    starts = np.array([sc.y0 for sc in scs])
    np.testing.assert_allclose(np.linalg.norm(starts - demo.y0, axis=1), cfg["radius"] * span)
    assert len({tuple(np.round(s, 12)) for s in starts}) == cfg["count"]  # all distinct
    for sc in scs:
        np.testing.assert_array_equal(sc.goal, demo.goal)
        assert sc.extras["case"] == "start_ring" and not sc.events


def test_start_and_goal_cases_follow_the_grid_and_one_is_a_pure_translation() -> None:
    cases = lasa.grid_config()["grid"]["start_goal"]
    demo = demos.load("lasa:Angle")
    translations = []
    for case in cases:
        sc = registry.get(f"lasa_Angle_startgoal_{case['name']}")
        d_start = np.asarray(sc.y0) - demo.y0
        d_goal = np.asarray(sc.goal) - demo.goal
        assert np.linalg.norm(d_start) > 0 and np.linalg.norm(d_goal) > 0  # both displaced
        np.testing.assert_allclose(d_start, sc.extras["start_offset"], atol=1e-15)
        np.testing.assert_allclose(d_goal, sc.extras["goal_offset"], atol=1e-15)
        assert sc.extras["case"] == "start_goal"
        if sc.extras["translation"]:
            np.testing.assert_allclose(d_start, d_goal, atol=1e-15)
            translations.append(sc.name)
    assert translations == ["lasa_Angle_startgoal_translate"]


def test_new_start_cases_are_in_every_shape_of_the_suite() -> None:
    names = registry.suite("lasa")
    grid = lasa.grid_config()["grid"]
    per_shape = grid["start_ring"]["count"] + len(grid["start_goal"])
    new = [n for n in names if registry.get(n).extras["case"] in lasa.NEW_START_CASES]
    assert len(new) == len(lasa.shapes()) * per_shape
    for n in new:  # a new start: never the demo's own
        sc = registry.get(n)
        assert not np.allclose(sc.start(sc.load_demo()), sc.load_demo().y0)


@pytest.mark.parametrize("shape", ["Angle", "Sine", "Snake"])
@pytest.mark.parametrize("variant", VARIANTS)
def test_every_variant_reproduces_a_pure_translation_exactly(shape: str, variant: str) -> None:
    sc = registry.get(f"lasa_{shape}_startgoal_translate")
    demo = sc.load_demo()
    at_demo = dataclasses.replace(sc, name="demo_start", y0=None, goal=tuple(demo.goal))
    offset = np.asarray(sc.extras["start_offset"])
    moved, ref = run_cell(sc, variant), run_cell(at_demo, variant)
    assert moved.status == ref.status == "ok", (moved.note, ref.note)
    a, b = moved.trajectory, ref.trajectory
    np.testing.assert_array_equal(a.t, b.t)
    span = float(np.linalg.norm(demo.goal - demo.y0))
    np.testing.assert_allclose(a.y - offset, b.y, rtol=0, atol=1e-12 * span)
    np.testing.assert_allclose(a.dy, b.dy, rtol=0, atol=1e-10 * span)
    assert np.abs(a.y - b.y).max() > 0.5 * np.linalg.norm(offset)  # it did move


@pytest.mark.parametrize("variant", VARIANTS)
def test_new_start_cells_start_at_the_new_start_and_reach_the_goal(variant: str) -> None:
    for name in ("lasa_Angle_start02", "lasa_Angle_startgoal_apart"):
        sc = registry.get(name)
        cell = run_cell(sc, variant)
        assert cell.status == "ok", cell.note
        np.testing.assert_allclose(cell.trajectory.y[0], sc.y0, atol=1e-12)
        span = np.linalg.norm(np.asarray(sc.goal) - np.asarray(sc.y0))
        assert np.linalg.norm(cell.trajectory.y[-1] - sc.goal) < 0.05 * span
