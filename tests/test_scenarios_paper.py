"""The paper grid: scenario data and the suite mechanism.

The data are checked against docs/method-scenarios.md §1-§3 and §5.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from dmpbench.engine.serial import scenario_to_dict
from dmpbench.scenarios import demos, paper
from dmpbench.scenarios import scenario as sc
from dmpbench.variants.interface import FIXED_DURATION

PAPER_GRID = [
    "close_endpoints",
    "goal_at_start",
    "mirroring",
    "displaced_target_a",
    "displaced_target_b",
    "displaced_target_c",
    "displaced_target_d",
    "dynamic_via_points",
]


def test_paper_suite_lists_the_grid_in_figure_order():
    members = sc.suite("paper")
    assert [m for m in members if m in PAPER_GRID] == PAPER_GRID


def test_suite_collects_scenarios_tagged_elsewhere():
    extra = sc.Scenario(
        name="_test_tagged_extra",
        demo="demo_data1",
        goal=(0.3,),
        dt=0.01,
        extras={paper.SUITE_TAG: ("paper",), "order": 5},
    )
    sc.register(extra)
    try:
        members = sc.suite("paper")
        assert "_test_tagged_extra" in members
        assert members.index("_test_tagged_extra") < members.index("close_endpoints")
    finally:
        sc._SCENARIOS.pop("_test_tagged_extra")
    assert "_test_tagged_extra" not in sc.suite("paper")


def test_fig1_goals_follow_the_spec():
    same, data1 = demos.load("same_start_goal"), demos.load("demo_data1")
    a, b, c = (sc.get(n) for n in ("close_endpoints", "goal_at_start", "mirroring"))
    assert a.goal == (float(same.goal[0] - 0.1),)
    assert a.goal[0] == pytest.approx(-0.10026, abs=1e-5)
    assert b.goal == (float(data1.y0[0]),)
    assert c.goal == (float(-data1.goal[0]),)
    assert c.goal[0] == pytest.approx(-0.22020, abs=1e-5)
    for s in (a, b, c):
        assert s.dt == 0.005
        assert s.y0 is None and s.duration is None  # demo start, demo duration (3.005 s)
        assert s.commanded_duration(s.load_demo()) == pytest.approx(3.005)
        assert s.events == () and s.capabilities == frozenset()
        assert s.stopping is None  # each variant's own rule (DMP++ converges, DMP stops at T)
    assert a.extras["display_scale"] == {"dmp": 1 / 400}


@pytest.mark.parametrize(
    ("k", "goal"),
    [
        ("a", (0.100, 1.200, -0.400)),
        ("b", (0.200, 0.400, -0.400)),
        ("c", (-0.600, 1.200, -0.700)),
        ("d", (0.700, 0.300, -0.100)),
    ],
)
def test_fig2_targets(k, goal):
    s = sc.get(f"displaced_target_{k}")
    demo = demos.load("comp_scalings")
    np.testing.assert_allclose(s.goal, demo.goal + np.asarray(paper.FIG2_DELTAS[k]), rtol=0)
    np.testing.assert_allclose(s.goal, goal, atol=2e-4)
    assert s.dt == 0.005 and s.commanded_duration(demo) == pytest.approx(5.055)
    assert s.stopping == FIXED_DURATION
    assert s.params_for("dmp_pp") == {"execution": "reference", "n_kernels": 25}
    assert s.params_for("dmp") == {"n_kernels": 25}  # gmp_lib defaults: K = 400, a_h = 1


def test_dynamic_via_points_timing_and_events():
    s = sc.get("dynamic_via_points")
    assert (s.duration, s.dt, s.y0, s.goal) == (6.0, 0.004, (0.0, 0.0), (0.9, 0.0))
    assert s.capabilities == {"via_points", "online_goal"}
    ev = [(e.t, e.kind, e.group, e.strict) for e in s.events]
    assert ev == [
        (0.0, "via_points", "obstacle", False),
        (0.0, "via_points", "target", False),
        (1.8, "via_points", "obstacle", True),
        (3.0, "goal", None, True),
        (3.0, "via_points", "target", True),
    ]
    pts = [np.asarray(e.points) for e in s.events if e.kind == "via_points"]
    np.testing.assert_allclose(pts[0], [[0.40, 0.40], [0.60, 0.40]], atol=1e-15)
    np.testing.assert_allclose(pts[1], [[0.90, 0.24], [0.90, 0.12]], atol=1e-15)
    np.testing.assert_allclose(pts[2], [[0.55, 0.60], [0.75, 0.60]], atol=1e-15)
    np.testing.assert_allclose(pts[3], [[1.15, 0.34], [1.15, 0.22]], atol=1e-15)
    np.testing.assert_allclose(s.final_goal(), [1.15, 0.10], atol=1e-15)


def test_event_fires_at_first_step_after_the_strict_time():
    s = sc.get("dynamic_via_points")
    obstacle_move = s.events[2]
    steps = np.arange(2000) * s.dt
    first = int(np.argmax([obstacle_move.due(t, s.dt) for t in steps]))
    assert first == 451  # t = 1.804 s: "t > 1.8" with t = k dt


def test_geometry_in_extras():
    ex = sc.get("dynamic_via_points").extras
    assert ex["box"]["width"] == 0.10 and ex["box"]["height"] == 0.25
    assert ex["obstacle"]["width"] == 0.20 and ex["obstacle"]["height"] == 0.35
    np.testing.assert_allclose(ex["box"]["positions"][1][1], (1.15, 0.10))
    np.testing.assert_allclose(ex["obstacle"]["positions"][1][1], (0.65, 0.20))
    assert [p[0] for p in ex["obstacle"]["positions"]] == [0.0, 1.8]


@pytest.mark.parametrize("name", PAPER_GRID)
def test_scenarios_serialise_to_json(name):
    d = json.loads(json.dumps(scenario_to_dict(sc.get(name))))
    assert d["name"] == name and d["extras"]["suites"] == ["paper"]
