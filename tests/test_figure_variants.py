"""The paper figures draw any variants: ``--figure-variants`` and plug-in styles.

The example plug-in (``examples/dmpbench-linear-baseline``, variant ``linear``) is
registered from a plug-in file, run next to the built-ins, and must appear in the
figures' legends with its label and a style of its own.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from dmpbench.reports.cli import main
from dmpbench.reports.figures import STYLES, FigureVariants, paper, write_figures
from dmpbench.reports.figures.style import EXTRA_COLOURS, EXTRA_LINESTYLES, extra_style
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.figure import Figure

from tests._example_plugin import LABEL, NAME, forget_plugin, linear_plugin_file

SCENARIOS = ["close_endpoints", "displaced_target_a", "dynamic_via_points"]


@pytest.fixture(scope="module")
def plugin_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A run of three figure scenarios with three built-ins and the example plug-in."""
    folder = tmp_path_factory.mktemp("plugin_run")
    plugin = linear_plugin_file(folder)
    out = folder / "run"
    argv = ["run", "--scenario", *SCENARIOS, "--variant", "dmp_pp", "dmp", "vmp", NAME]
    try:
        assert main([*argv, "--plugin", str(plugin), "--out", str(out), "--quiet"]) == 0
        yield out
    finally:
        forget_plugin()


def _legends(monkeypatch: pytest.MonkeyPatch) -> dict[str, set[str]]:
    """Capture the legend texts of every figure saved by reports.figures.paper."""
    seen: dict[str, set[str]] = {}
    real = paper.save_figure

    def save(fig: Figure, path: Path) -> Path:
        texts = {t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts}
        seen[path.name] = texts
        return real(fig, path)

    monkeypatch.setattr(paper, "save_figure", save)
    return seen


def test_the_default_figures_draw_the_built_ins_only(
    plugin_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    legends = _legends(monkeypatch)
    write_figures(plugin_run, tmp_path)
    assert {"DMP++", "DMP/400"} <= legends["fig1_dmp_pp_vs_dmp.png"]
    assert not any(LABEL in texts for texts in legends.values())


def test_an_added_plugin_appears_in_the_legends_and_readings(
    plugin_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    legends = _legends(monkeypatch)
    figs = {f.path.name: f for f in write_figures(plugin_run, tmp_path, [f"+{NAME}"])}
    assert {"DMP++", LABEL} <= legends["fig1_dmp_pp_vs_dmp.png"]
    assert LABEL in legends["fig2_displaced_targets.png"]
    assert LABEL in figs["fig1_dmp_pp_vs_dmp.png"].reading
    assert LABEL in figs["fig2_displaced_targets.png"].reading
    # no via-point support: the plug-in's Fig. 4 cell does not apply, so it is not drawn
    assert LABEL not in legends["fig4_dmp_pp_vs_vmp.png"]


def test_named_variants_replace_the_defaults(
    plugin_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    legends = _legends(monkeypatch)
    write_figures(plugin_run, tmp_path, [f"vmp,{NAME}"])
    assert legends["fig1_dmp_pp_vs_dmp.png"] == {"demo", "VMP", LABEL, "g"}
    assert "DMP++" not in legends["fig2_displaced_targets.png"]


def test_report_and_its_index_take_figure_variants(plugin_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "report"
    assert main(["report", str(plugin_run), "--out", str(out), "--figure-variants", "+linear"]) == 0
    index = (out / "index.md").read_text()
    fig1 = index[index.index("### Fig. 1") :].split("###")[1]
    assert LABEL in fig1


def test_a_variant_the_run_lacks_is_an_error_naming_the_closest(
    plugin_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["report", str(plugin_run), "--out", str(tmp_path / "r"), "--figure-variants", "lineer"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "'lineer' is not a variant of this run" in err and "did you mean linear" in err


def test_replacing_and_adding_at_once_is_refused() -> None:
    with pytest.raises(ValueError, match="not both"):
        FigureVariants.parse(["dmp", "+linear"])


@given(st.integers(0, len(EXTRA_COLOURS) * len(EXTRA_LINESTYLES) - 1))
def test_plugin_styles_are_distinct_from_each_other_and_the_built_ins(k: int) -> None:
    builtin = {(s["color"], s.get("ls", "-")) for s in STYLES.values()}
    mine = extra_style(k)
    assert (mine["color"], mine["ls"]) not in builtin
    assert mine["color"] not in {s["color"] for s in STYLES.values()} | {"tab:green"}
    others = {
        (extra_style(j)["color"], extra_style(j)["ls"])
        for j in range(len(EXTRA_COLOURS) * len(EXTRA_LINESTYLES))
        if j != k
    }
    assert (mine["color"], mine["ls"]) not in others


def test_plugins_keep_their_style_across_figures() -> None:
    sel = FigureVariants.parse(None).bind(["dmp", "a", "b"], {"a": "Plug A"})
    assert sel.style("a") == {**extra_style(0), "label": "Plug A"}
    assert sel.style("b")["color"] == extra_style(1)["color"] and sel.label("b") == "b"
    assert sel.label("dmp") == "DMP"  # built-ins keep their figure labels


def test_reproduce_runs_a_plugin_file_and_draws_it_when_asked(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``reproduce --plugin FILE --figure-variants +linear`` (on two paper scenarios here)."""
    from functools import partial

    from dmpbench.engine.sweep import run_sweep
    from dmpbench.metrics.registry import evaluate
    from dmpbench.reports.cli import reproduce

    chosen: dict[str, list[str]] = {}

    def small_sweep(names, variant_names, out, jobs, resume, progress=True, **kw):
        chosen["variants"] = list(variant_names)
        run_sweep(
            ["close_endpoints", "displaced_target_a"],
            variant_names,
            out,
            jobs=1,
            evaluate=partial(evaluate, names=["goal_error", "shape_error"]),
            progress=False,
            overwrite=True,
        )
        return 0

    monkeypatch.setattr(reproduce, "sweep", small_sweep)
    out = tmp_path / "report"
    plugin = linear_plugin_file(tmp_path)
    argv = ["reproduce", "--out", str(out), "--plugin", str(plugin), "--quiet"]
    try:
        assert main([*argv, "--figure-variants", "+linear"]) == 0
    finally:
        forget_plugin()
    assert NAME in chosen["variants"]  # a plug-in registered from a file runs with the suite
    index = (out / "index.md").read_text()
    fig1 = index[index.index("### Fig. 1") :].split("###")[1]
    assert LABEL in fig1
    compared = index[index.index("## Every variant") : index.index("## Figures")]
    assert "(figures/compare_fig_1_1_dof.png)" in compared and LABEL in compared


def test_run_writes_its_report_with_the_figure_variants(tmp_path: Path) -> None:
    """``run --report OUT --figure-variants +linear``: the report of the run just made."""
    plugin = linear_plugin_file(tmp_path)
    argv = ["run", "--scenario", "close_endpoints", "--variant", "dmp_pp", "dmp", NAME]
    report = tmp_path / "report"
    try:
        code = main(
            [*argv, "--plugin", str(plugin), "--out", str(tmp_path / "run"), "--quiet"]
            + ["--report", str(report), "--figure-variants", f"+{NAME}"]
        )
    finally:
        forget_plugin()
    assert code == 0
    index = (report / "index.md").read_text()
    assert LABEL in index[index.index("### Fig. 1") :].split("###")[1]
    assert (report / "figures" / "compare_fig_1_1_dof.png").is_file()


def test_figure_variants_without_a_report_to_draw_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = ["run", "--scenario", "close_endpoints", "--out", str(tmp_path / "r")]
    assert main([*run, "--figure-variants", "+dmp"]) == 2
    assert "add --report OUT" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()  # refused before the sweep
    argv = ["reproduce", "--suite", "perturbation", "--out", str(tmp_path / "p")]
    assert main([*argv, "--figure-variants", "+dmp"]) == 2
    assert "the perturbation report draws no figures" in capsys.readouterr().err
