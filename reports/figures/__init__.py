"""The report's figures from a run directory: the registry of figures, Fig. 6 and the pose figures.

:func:`write_figures` draws every figure of :data:`FIGURES` whose scenarios
the run holds: the paper's Figs. 1-4 (:mod:`dmpbench.reports.figures.paper`),
Fig. 6 (kinematic limits, drawn by :mod:`dmpbench.reports.figures.kinematic_limits`) and
the pose experiments (:mod:`dmpbench.reports.figures.pose`).  Figures read the
run through :class:`dmpbench.engine.results.Run`: trajectories, cell records and
the stored scenario definitions rebuilt as
:class:`~dmpbench.scenarios.scenario.Scenario` objects; the demo is reloaded by
name.  Each figure function returns a :class:`FigureResult` (PNG path, title,
one line of reading computed from the plotted data), a list of them, or None.
Figures 1, 2, 4 and 6 draw their built-in variant lists (``FIG*_VARIANTS``,
:data:`LIMITS_VARIANTS`) unless ``write_figures(..., figure_variants=...)``
(``--figure-variants``) names others: plug-ins and peers are drawn with their
labels and styles of their own (:class:`FigureVariants`).
:func:`write_comparison_figures` adds one figure per paper scenario group of the
verdict drawing every variant of the run (:mod:`dmpbench.reports.figures.comparison`).

Figures are drawn on :class:`matplotlib.figure.Figure` objects (no pyplot, no
backend switch), so importing this module leaves matplotlib's state alone.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ...engine.results import Run
from ...scenarios.scenario import Scenario
from .paper import (
    FIG1_SCENARIOS,
    FIG1_VARIANTS,
    FIG2_SCENARIOS,
    FIG2_VARIANTS,
    FIG4_VARIANTS,
    VP_SCENARIO,
    bound,
    figure_1,
    figure_2,
    figure_3,
    figure_4,
    via_point_groups_at,
)
from .style import DEMO_STYLE, DPI, STYLES, FigureResult, FigureVariants, line_style, save_figure

__all__ = [
    "DEMO_STYLE",
    "DPI",
    "FIG1_SCENARIOS",
    "FIG1_VARIANTS",
    "FIG2_SCENARIOS",
    "FIG2_VARIANTS",
    "FIG4_VARIANTS",
    "FIGURES",
    "LIMITS_SCENARIO",
    "LIMITS_VARIANTS",
    "POSE_VARIANT",
    "STYLES",
    "VP_SCENARIO",
    "FigureResult",
    "FigureVariants",
    "figure_1",
    "figure_2",
    "figure_3",
    "figure_4",
    "figure_6",
    "figure_pose",
    "final_via_point_groups",
    "line_style",
    "save_figure",
    "via_point_groups_at",
    "write_comparison_figures",
    "write_figures",
]


# --------------------------------------------------------------------------- #
# Fig. 6 and the pose experiments (drawn by reports.figures.kinematic_limits / reports.figures.pose)
# --------------------------------------------------------------------------- #
LIMITS_SCENARIO = "kinematic_limits"
LIMITS_VARIANTS = ("mpc_dmp_pp", "mpc_classical")
POSE_VARIANT = "dmp_pp_pose"


def figure_6(
    run: Run, out_dir: Path, variants: FigureVariants | None = None
) -> FigureResult | None:
    """Fig. 6: DMP++ and classical-scaling references through the kinematic-limits MPC."""
    from .kinematic_limits import figure_limits

    if not run.has(LIMITS_SCENARIO):
        return None
    sc = run.scenarios[LIMITS_SCENARIO]
    sel = bound(run, variants)
    found = {v: run.trajectory(LIMITS_SCENARIO, v) for v in sel.pick(LIMITS_VARIANTS)}
    trs = {v: tr for v, tr in found.items() if tr is not None}
    if not trs:
        return None
    extras = sc.extras
    limits = extras["limits"]
    demo = run.demo(LIMITS_SCENARIO)
    duration = sc.commanded_duration(demo)
    path = out_dir / "fig6_kinematic_limits.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    figure_limits(trs, limits, extras.get("via_points", ()), demo, duration, path, sel)
    vmax = limits["velocity"][1]
    parts = [
        f"{sel.style(v, label=v)['label']}: peak |ẏ| {np.abs(tr.dy).max():.3g} m/s "
        f"(soft limit {vmax:g}), peak |ÿ| {np.abs(tr.ddy).max():.3g} m/s²"
        for v, tr in trs.items()
    ]
    return FigureResult(path, "Fig. 6: kinematic limits with the MPC", "; ".join(parts) + ".")


def final_via_point_groups(sc: Scenario) -> dict[str, np.ndarray]:
    """The points of every via-point group in force at the end of the run, by group.

    Events apply in order: a ``via_points`` event replaces its group's points,
    ``clear_via_points`` removes the group.  Groups keep the order in which
    they first appeared (e.g. ``target``, then ``obstacle``).
    """
    return via_point_groups_at(sc)


def figure_pose(
    run: Run, out_dir: Path, variants: FigureVariants | None = None
) -> list[FigureResult]:
    """The packing experiment (Sec. 5): DMP++'s oriented 3-D path and velocity norms.

    Always DMP++'s pose variant; ``variants`` is accepted for a uniform signature.

    Draws the final points of every via-point group (the box's ``target``
    stack and, in ``pose_packing_obstacle``, the two ``obstacle`` points) and
    the obstacle itself when the scenario's extras define one.
    """
    from ...variants.pose.data import PoseDemo
    from .pose import figure_pose as draw

    results = []
    for name, sc in run.scenarios.items():
        tr = run.trajectory(name, POSE_VARIANT)
        if "orientation" not in sc.requires or tr is None:
            continue
        groups = final_via_point_groups(sc)
        path = out_dir / f"pose_{name}.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        demo = run.demo(name)  # a PoseDemo for pose scenarios (scenarios/pose.py)
        draw(tr, demo if isinstance(demo, PoseDemo) else None, sc.extras, groups or None, path=path)
        err = float(np.linalg.norm(tr.y[-1, :3] - sc.final_goal()[:3]))
        reading = f"{sc.description or name}: DMP++ ends {err:.1e} m from the final target"
        if groups:
            drawn = ", ".join(f"{g} ({len(p)})" for g, p in groups.items())
            reading += f"; via-point groups drawn: {drawn}"
        if "obstacle" in sc.extras:
            reading += "; the obstacle is the grey block"
        results.append(FigureResult(path, f"Pose: {name}", reading + "."))
    return results


#: The figures of a report, in order: ``fn(run, out_dir, variants)`` returns one result,
#: a list, or None.
FIGURES: Sequence[
    Callable[[Run, Path, FigureVariants], FigureResult | list[FigureResult] | None]
] = (
    figure_1,
    figure_2,
    figure_3,
    figure_4,
    figure_6,
    figure_pose,
)


Drawn = FigureResult | list[FigureResult] | None


def figure_tasks(
    run_dir: str | Path | Run,
    out_dir: str | Path,
    figure_variants: Sequence[str] | None = None,
) -> list[Callable[[], Drawn]]:
    """The figures of :func:`write_figures`, each a call that draws it (see :func:`flatten`).

    Raises
    ------
    ValueError
        If ``figure_variants`` names a variant the run does not hold (here, before
        anything is drawn).
    """
    run = run_dir if isinstance(run_dir, Run) else Run(run_dir)
    out = Path(out_dir)
    sel = bound(run, FigureVariants.parse(figure_variants))
    return [functools.partial(fn, run, out, sel) for fn in FIGURES]


def comparison_tasks(
    run_dir: str | Path | Run,
    out_dir: str | Path,
    figure_variants: Sequence[str] | None = None,
) -> list[Callable[[], Drawn]]:
    """The figures of :func:`write_comparison_figures`, each a call that draws it.

    Raises
    ------
    ValueError
        If ``figure_variants`` names a variant the run does not hold.
    """
    from ..verdict import PAPER_GROUPS
    from .comparison import figure_group

    run = run_dir if isinstance(run_dir, Run) else Run(run_dir)
    sel = FigureVariants.parse(figure_variants)
    bound(run, sel)  # the names checked here; each figure binds them to the run itself
    return [functools.partial(figure_group, run, g, Path(out_dir), sel) for g in PAPER_GROUPS]


def flatten(drawn: Sequence[Drawn]) -> list[FigureResult]:
    """The written figures of the tasks' results (one, a list or None each), in order."""
    results: list[FigureResult] = []
    for res in drawn:
        if isinstance(res, FigureResult):
            results.append(res)
        elif res:
            results.extend(res)
    return results


def write_figures(
    run_dir: str | Path | Run,
    out_dir: str | Path,
    figure_variants: Sequence[str] | None = None,
) -> list[FigureResult]:
    """Draw every figure whose scenarios are in ``run_dir`` (path or open run) into ``out_dir``.

    Parameters
    ----------
    run_dir : path or Run
        The run directory.
    out_dir : path
        Where the PNG files go.
    figure_variants : sequence of str, optional
        ``--figure-variants``: the variants to draw instead of each figure's built-in
        list (``a b`` or ``a,b``), or ``+a`` to draw ``a`` as well
        (:meth:`FigureVariants.parse`).

    Raises
    ------
    ValueError
        If ``figure_variants`` names a variant the run does not hold.
    """
    return flatten([draw() for draw in figure_tasks(run_dir, out_dir, figure_variants)])


def write_comparison_figures(
    run_dir: str | Path | Run,
    out_dir: str | Path,
    figure_variants: Sequence[str] | None = None,
) -> list[FigureResult]:
    """Draw the comparison figure of every paper scenario group ``run_dir`` holds.

    Each draws every variant of the run whose cell there has a trajectory
    (:func:`dmpbench.reports.figures.comparison.comparison_figures`);
    ``figure_variants`` only keeps the plug-ins' styles the same as in
    :func:`write_figures`.

    Raises
    ------
    ValueError
        If ``figure_variants`` names a variant the run does not hold.
    """
    from .comparison import comparison_figures

    run = run_dir if isinstance(run_dir, Run) else Run(run_dir)
    return comparison_figures(run, Path(out_dir), FigureVariants.parse(figure_variants))
