"""One comparison figure per paper scenario group, drawing every variant of the run.

Run with the example plug-in (``linear``, label "Min-jerk line") registered from a
plug-in file next to three built-ins: the comparison figures draw it with its
label and the same style as the paper figures give it, leave out the cells that
did not run, cut what leaves the demo's scale at the panel's edge (naming it), and
the report links them after the verdict tables.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from dmpbench.engine.results import Run
from dmpbench.reports.cli import main
from dmpbench.reports.figures import comparison, paper, write_comparison_figures, write_figures
from dmpbench.reports.figures.comparison import Window, comparison_variants, file_name, window
from dmpbench.reports.verdict import PAPER_GROUPS
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.figure import Figure

from tests._example_plugin import LABEL, NAME, forget_plugin, linear_plugin_file

SCENARIOS = ["close_endpoints", "displaced_target_a", "dynamic_via_points"]
VARIANTS = ["dmp_pp", "dmp", "vmp", NAME]
FIG1, FIG2, VIA = (file_name(g) for g in PAPER_GROUPS[:3])


@pytest.fixture(scope="module")
def plugin_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A run of three figure scenarios with three built-ins and the example plug-in."""
    folder = tmp_path_factory.mktemp("comparison_run")
    plugin = linear_plugin_file(folder)
    out = folder / "run"
    argv = ["run", "--scenario", *SCENARIOS, "--variant", *VARIANTS, "--quiet"]
    try:
        assert main([*argv, "--plugin", str(plugin), "--out", str(out)]) == 0
        yield out
    finally:
        forget_plugin()


def _drawn(monkeypatch: pytest.MonkeyPatch, module: Any) -> dict[str, dict[str, tuple]]:
    """Per saved figure of ``module``: line label -> (colour, line style), legends included."""
    seen: dict[str, dict[str, tuple]] = {}
    real = module.save_figure

    def save(fig: Figure, path: Path) -> Path:
        lines = {
            str(ln.get_label()): (ln.get_color(), ln.get_linestyle())
            for ax in fig.axes
            for ln in ax.get_lines()
        }
        for legend in [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend())]:
            lines.update({t.get_text(): lines.get(t.get_text(), ()) for t in legend.texts})
        seen[path.name] = lines
        return real(fig, path)

    monkeypatch.setattr(module, "save_figure", save)
    return seen


def test_every_variant_of_the_run_is_drawn_where_its_cell_ran(
    plugin_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    drawn = _drawn(monkeypatch, comparison)
    figs = {f.path.name: f for f in write_comparison_figures(plugin_run, tmp_path)}
    assert set(figs) == {FIG1, FIG2, VIA}  # the groups the run holds, and only those
    for name in (FIG1, FIG2):
        assert {"DMP++", "DMP", "VMP", LABEL, "demo"} <= set(drawn[name])
        assert LABEL in figs[name].reading
    # neither DMP nor the line support via-points: their cells did not run, nothing is drawn
    assert {"DMP++", "VMP"} <= set(drawn[VIA]) and not {"DMP", LABEL} & set(drawn[VIA])
    assert "2 variants drawn (DMP++, VMP)" in figs[VIA].reading
    assert all(f.path.is_file() and f.path.stat().st_size > 10_000 for f in figs.values())


def test_a_plugin_keeps_its_style_from_the_paper_figures(
    plugin_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    in_comparison = _drawn(monkeypatch, comparison)
    in_paper = _drawn(monkeypatch, paper)
    write_figures(plugin_run, tmp_path, [f"+{NAME}"])
    write_comparison_figures(plugin_run, tmp_path, [f"+{NAME}"])
    style = in_paper["fig1_dmp_pp_vs_dmp.png"][LABEL]
    assert in_comparison[FIG1][LABEL] == style == in_comparison[FIG2][LABEL]
    styles = [s for label, s in in_comparison[FIG1].items() if label in ("DMP++", "DMP", "VMP")]
    assert style not in styles and len(set(styles)) == len(styles)  # each variant its own


def test_the_paper_figures_keep_their_built_in_lists(plugin_run: Path, tmp_path: Path) -> None:
    names = {f.path.name for f in write_figures(plugin_run, tmp_path)}
    assert not any(n.startswith(comparison.PREFIX) for n in names)


def test_an_overscaling_variant_is_cut_at_the_window_and_named(
    plugin_run: Path, tmp_path: Path
) -> None:
    run = Run(plugin_run)
    fig1 = next(f for f in write_comparison_figures(run, tmp_path) if f.path.name == FIG1)
    # Fig. 1a: the classical DMP overscales ~1000x (docs/method-scenarios.md §1)
    assert "cut at the panel's edge: 1a: DMP" in fig1.reading
    assert "DMP++" not in fig1.reading.split("cut at the panel's edge")[1]
    assert max(abs(run.trajectory("close_endpoints", "dmp").y[:, 0])) > 100  # type: ignore[union-attr]


def test_the_report_links_them_after_the_verdict(plugin_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "report"
    assert main(["report", str(plugin_run), "--out", str(out)]) == 0
    index = (out / "index.md").read_text()
    section = index.index("## Every variant, per scenario group")
    assert index.index("| Fig. 1 (1-DoF) |") < section < index.index("## Figures")
    for name in (FIG1, FIG2, VIA):
        assert f"(figures/{name})" in index and (out / "figures" / name).is_file()
    assert LABEL in index[section : index.index("## Figures")]


def test_comparison_variants_are_every_variant_of_the_run(plugin_run: Path) -> None:
    assert comparison_variants(Run(plugin_run)) == Run(plugin_run).variants
    assert set(comparison_variants(Run(plugin_run))) == set(VARIANTS)


def test_file_names_are_distinct_per_group() -> None:
    names = [file_name(g) for g in PAPER_GROUPS]
    assert len(set(names)) == len(names)
    assert all(n.startswith(comparison.PREFIX) and n.endswith(".png") for n in names)


finite = st.floats(-1e3, 1e3, allow_nan=False)


@given(st.lists(finite, min_size=1, max_size=20), st.floats(0.0, 10.0), st.booleans())
def test_a_window_holds_its_reference(ref: list[float], margin: float, symmetric: bool) -> None:
    w = window(np.array(ref), margin, symmetric)
    assert w.lo <= w.hi
    if margin >= 1.0 or not symmetric:
        assert w.holds(np.array(ref))


def test_a_window_needs_a_finite_reference() -> None:
    with pytest.raises(ValueError, match="finite reference"):
        window(np.array([np.nan]), 1.0)
    assert Window(0.0, 1.0).holds(np.array([0.5, np.nan]))
    assert not Window(0.0, 1.0).holds(np.array([2.0]))
