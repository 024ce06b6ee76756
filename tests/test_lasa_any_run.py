"""The ranked LASA report from any run with LASA cells, and choosing LASA cells by shape or glob.

``dmpbench run --suite lasa --shapes Angle,Sine`` (one built-in variant, the
example plug-in, and a pose variant that applies nowhere) then ``dmpbench
report`` on that run writes the ranked LASA report of those two shapes.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest
from dmpbench.reports.cli import main
from dmpbench.scenarios import lasa

from tests._example_plugin import LABEL, NAME, forget_plugin, linear_plugin_file

SHAPES = ("Angle", "Sine")


@pytest.fixture(scope="module")
def lasa_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, Path]]:
    folder = tmp_path_factory.mktemp("lasa_any")
    plugin = linear_plugin_file(folder)
    run, report = folder / "run", folder / "report"
    try:
        argv = ["run", "--suite", "lasa", "--shapes", ",".join(SHAPES), "--out", str(run)]
        argv += ["--variant", "dmp", NAME, "dmp_pose", "--plugin", str(plugin), "--quiet"]
        assert main(argv) == 0
        assert main(["report", str(run), "--out", str(report)]) == 0
        yield run, report
    finally:
        forget_plugin()


def test_run_with_shapes_holds_the_suite_cells_of_those_shapes(lasa_run) -> None:
    run, _ = lasa_run
    scenarios = set(pd.read_csv(run / "results.csv")["scenario"])
    expected = {sc.name for shape in SHAPES for sc in lasa.shape_scenarios(shape)}
    assert scenarios == expected and len(expected) == 2 * 44


def test_report_on_the_run_is_the_ranked_lasa_report(lasa_run) -> None:
    _, report = lasa_run
    index = (report / "index.md").read_text()
    assert index.startswith("# LASA handwriting sweep: variants ranked per metric")
    assert "2 shapes × 44 scenarios" in index and "2 variants" in index
    assert f"{LABEL} (`{NAME}`)" in index  # the plug-in is ranked under its label
    ranks = pd.read_csv(report / "tables" / "ranks.csv", index_col="variant")
    assert set(ranks.index) == {"dmp", NAME}
    assert (report / "figures" / "shapes_ring04.png").is_file()


def test_a_variant_no_lasa_cell_applies_to_is_named_once_not_ranked(lasa_run) -> None:
    _, report = lasa_run
    index = (report / "index.md").read_text()
    assert "Not ranked, no LASA cell applies to them: `dmp_pose`: " in index
    assert index.count("Not ranked") == 1 and "(`dmp_pose`)" not in index  # in no table


def test_a_run_with_lasa_and_other_cells_gets_both_reports(tmp_path: Path) -> None:
    run, out = tmp_path / "run", tmp_path / "report"
    argv = ["run", "--scenario", "goal_at_start", "lasa_Angle_ring0[0-1]", "--out", str(run)]
    assert main([*argv, "--variant", "dmp", "--quiet"]) == 0
    assert main(["report", str(run), "--out", str(out)]) == 0
    assert (out / "index.md").read_text().startswith("# dmpbench report")
    lasa_index = (out / "lasa" / "index.md").read_text()
    assert "1 shapes × 2 scenarios" in lasa_index
    assert "The run's 1 other scenarios are not LASA cells." in lasa_index


@pytest.mark.parametrize(
    ("argv", "message", "closest"),
    [
        (["--scenario", "lasa_Angle_ring4"], "unknown scenario 'lasa_Angle_ring4'", "ring04"),
        (["--scenario", "lasa_Angel_*"], "no scenario 'lasa_Angel_*'", "lasa_Angle_"),
        (["--shapes", "Angel"], "unknown LASA shape 'Angel'", "closest: Angle"),
        (["--variant", "dmp_ppp", "--scenario", "goal_at_start"], "unknown variant", "dmp_pp"),
    ],
)
def test_unknown_names_list_the_closest_never_every_name(
    argv: list[str], message: str, closest: str, tmp_path: Path, capsys
) -> None:
    assert main(["run", *argv, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert message in err and closest in err
    assert len(err) < 400  # not the ~30 KB list of every scenario


def test_a_glob_selects_the_matching_scenarios_and_shapes_filter_them() -> None:
    import argparse

    from dmpbench.reports.cli import common

    args = argparse.Namespace(suite=None, scenario=["lasa_Sine_ring1*"], shapes=["Sine"])
    assert common.select_scenarios(args) == [f"lasa_Sine_ring{k}" for k in range(10, 16)]
    alone = common.select_scenarios(argparse.Namespace(suite=None, scenario=None, shapes=["Sine"]))
    assert alone == [sc.name for sc in lasa.shape_scenarios("Sine")]
    mixed = ["goal_at_start", "lasa_Angle_line00", "lasa_Sine_line00"]
    assert common.keep_shapes(mixed, ["Sine"]) == ["goal_at_start", "lasa_Sine_line00"]
    with pytest.raises(common.CLIError, match="none of the chosen scenarios"):
        common.keep_shapes(["goal_at_start"], ["Sine"])
