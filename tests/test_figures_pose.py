"""Pose figure: every via-point group and the obstacle of the packing scenario are drawn."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from dmpbench.engine.results import Run, open_run
from dmpbench.engine.sweep import run_sweep
from dmpbench.reports.figures import final_via_point_groups, write_figures
from dmpbench.reports.figures.pose import figure_pose, obstacle_faces
from dmpbench.scenarios.scenario import Event, Scenario
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

SCENARIO = "pose_packing_obstacle"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """The obstacle packing scenario with DMP++ (pose), trajectories only (~2 s)."""
    out = tmp_path_factory.mktemp("pose") / "run"
    run_sweep([SCENARIO], ["dmp_pp_pose"], out, progress=False)
    return open_run(out)


def _via_point_scatters(ax: Axes) -> dict[str, int]:
    """Label -> number of points of the labelled via-point scatter collections."""
    return {
        c.get_label(): len(c.get_offsets())
        for c in ax.collections
        if c.get_label().startswith("via-points")
    }


def test_final_groups_are_the_target_stack_and_the_obstacle_points(run: Run) -> None:
    sc = run.scenarios[SCENARIO]
    groups = final_via_point_groups(sc)
    assert list(groups) == ["target", "obstacle"]
    assert isinstance(sc, Scenario)  # the stored definition, rebuilt by the store
    last_target = [e for e in sc.events if e.kind == "via_points" and e.group == "target"]
    np.testing.assert_array_equal(groups["target"], np.asarray(last_target[-1].points))
    assert len(last_target) > 1  # the box moved: the final stack, not the first one
    np.testing.assert_array_equal(
        groups["obstacle"], np.asarray(sc.extras["obstacle"]["via_points"])
    )
    assert groups["target"].shape == (5, 7) and groups["obstacle"].shape == (2, 7)


def test_cleared_groups_are_not_drawn() -> None:
    sc = Scenario(
        "cleared",
        "vp",
        (0.0,) * 7,
        0.01,
        events=(
            Event(0.0, "via_points", group="a", points=((0.0,) * 7,)),
            Event(0.5, "via_points", group="b", points=((1.0,) * 7, (2.0,) * 7)),
            Event(1.0, "clear_via_points", group="a"),
        ),
    )
    groups = final_via_point_groups(sc)
    assert list(groups) == ["b"] and groups["b"].shape == (2, 7)


def test_figure_draws_every_group_and_the_obstacle_block(run: Run, tmp_path: Path) -> None:
    sc = run.scenarios[SCENARIO]
    png = tmp_path / "pose.png"
    fig = figure_pose(
        run.trajectory(SCENARIO, "dmp_pp_pose"),
        run.demo(SCENARIO),
        sc.extras,
        final_via_point_groups(sc),
        path=png,
    )
    assert isinstance(fig, Figure)  # drawn without pyplot
    ax = fig.axes[0]
    assert _via_point_scatters(ax) == {"via-points (target)": 5, "via-points (obstacle)": 2}
    blocks = [c for c in ax.collections if isinstance(c, Poly3DCollection)]
    assert [b.get_label() for b in blocks] == ["obstacle"]
    labels = ax.get_legend_handles_labels()[1]
    assert {"via-points (target)", "via-points (obstacle)", "obstacle"} <= set(labels)
    assert png.read_bytes().startswith(PNG_MAGIC) and png.stat().st_size > 10_000


def test_obstacle_block_spans_its_footprint_from_the_work_surface() -> None:
    faces = obstacle_faces({"center": (0.5, 0.02), "size": (0.08, 0.06, 0.25)})
    corners = np.concatenate(faces)
    assert len(faces) == 6 and all(f.shape == (4, 3) for f in faces)
    np.testing.assert_allclose(corners.min(axis=0), [0.46, -0.01, 0.0])
    np.testing.assert_allclose(corners.max(axis=0), [0.54, 0.05, 0.25])
    with pytest.raises(ValueError, match="obstacle needs 'center'"):
        obstacle_faces({"center": (0.5, 0.02)})


def test_a_single_array_is_one_unnamed_group_and_bad_shapes_are_rejected(run: Run) -> None:
    tr = run.trajectory(SCENARIO, "dmp_pp_pose")
    vp = final_via_point_groups(run.scenarios[SCENARIO])["obstacle"]
    fig = figure_pose(tr, via_points=vp)
    assert _via_point_scatters(fig.axes[0]) == {"via-points": 2}
    assert not any(isinstance(c, Poly3DCollection) for c in fig.axes[0].collections)
    with pytest.raises(ValueError, match=r"group 'target' must be poses \(L, 7\)"):
        figure_pose(tr, via_points={"target": vp[:, :3]})


def test_report_figure_is_written_and_names_both_groups(run: Run, tmp_path: Path) -> None:
    results = write_figures(run.dir, tmp_path / "figures")
    (res,) = [r for r in results if r.path.name == f"pose_{SCENARIO}.png"]
    data = res.path.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 10_000
    assert "target (5), obstacle (2)" in res.reading and "obstacle is the grey block" in res.reading
