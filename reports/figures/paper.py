"""The paper's Figs. 1-4 redrawn from a run: 1-DoF cases, displaced targets, DMP++ re-planning, VMP.

Each ``figure_*`` function takes a :class:`dmpbench.engine.results.Run` (typed
scenarios with their events, trajectories, cell records) and returns a
:class:`~dmpbench.reports.figures.style.FigureResult` or None when the run
holds none of the figure's scenarios.  The ``*_VARIANTS`` lists are each
figure's built-in default; a :class:`~dmpbench.reports.figures.style.FigureVariants`
(``--figure-variants``) replaces or extends them, plug-ins and peers drawn with
their labels and styles of their own.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ...engine.results import Run
from ...scenarios.scenario import Scenario
from ...variants.core.gmp import GMP
from ...variants.interface import Demo, Trajectory, finite_differences
from .style import DEMO_STYLE, FigureResult, FigureVariants, save_figure, variant_labels

FIG1_SCENARIOS = ("close_endpoints", "goal_at_start", "mirroring")
FIG1_VARIANTS = ("dmp_pp", "dmp")
FIG2_SCENARIOS = tuple(f"displaced_target_{k}" for k in "abcd")
FIG2_VARIANTS = ("dmp_pp", "dmp", "dmp_rot", "dmp_bio_plus")
VP_SCENARIO = "dynamic_via_points"
FIG4_VARIANTS = ("dmp_pp", "vmp")


def bound(run: Run, variants: FigureVariants | None) -> FigureVariants:
    """``variants`` (default: the built-in lists) checked against ``run``, with its labels."""
    return (variants or FigureVariants()).bind(run.variants, variant_labels(run.meta))


# --------------------------------------------------------------------------- #
# Fig. 1
# --------------------------------------------------------------------------- #
def figure_1(
    run: Run, out_dir: Path, variants: FigureVariants | None = None
) -> FigureResult | None:
    """Fig. 1: three 1-DoF cases, position/velocity/acceleration, demo dash-dot.

    The classical DMP of the first case is drawn with the scenario's
    ``display_scale`` (the paper's "DMP/400").
    """
    cases = [sc for sc in FIG1_SCENARIOS if run.has(sc)]
    if not cases:
        return None
    sel = bound(run, variants)
    drawn = sel.pick(FIG1_VARIANTS)
    fig = Figure(figsize=(13, 3.1 * len(cases)))
    axes = fig.subplots(len(cases), 3, squeeze=False)
    facts: list[str] = []
    for row, name in enumerate(cases):
        sc = run.scenarios[name]
        demo = run.demo(name)
        scale_map = sc.extras.get("display_scale", {})
        for col, (attr, ylabel) in enumerate((("y", "y"), ("dy", "ẏ"), ("ddy", "ÿ"))):
            ax = axes[row, col]
            ax.plot(demo.t, getattr(demo, attr)[:, 0], **DEMO_STYLE)
            for v in drawn:
                tr = run.trajectory(name, v)
                if tr is None:
                    continue
                k = float(scale_map.get(v, 1.0))
                label = sel.label(v)
                if k != 1.0:
                    label = f"{label}/{1 / k:g}" if (1 / k).is_integer() else f"{label}×{k:g}"
                ax.plot(tr.t, k * getattr(tr, attr)[:, 0], **sel.style(v, label=label))
            if col == 0:
                ax.axhline(sc.goal[0], color="tab:red", lw=0.8, ls="--", label="g")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            if row == len(cases) - 1:
                ax.set_xlabel("t [s]")
        axes[row, 0].set_title(f"{sc.figure}: {name}", loc="left", fontsize=10)
        axes[row, 0].legend(fontsize=8, loc="best")
        facts.append(_fig1_fact(run, name, drawn, sel))
    fig.suptitle("Fig. 1: DMP++ versus classical DMP (1 DoF)")
    fig.tight_layout()
    path = save_figure(fig, out_dir / "fig1_dmp_pp_vs_dmp.png")
    return FigureResult(path, "Fig. 1: 1-DoF DMP++ vs classical DMP", "; ".join(facts) + ".")


def _fig1_fact(run: Run, name: str, drawn: tuple[str, ...], sel: FigureVariants) -> str:
    parts = []
    for v in drawn:
        tr = run.trajectory(name, v)
        if tr is None:
            continue
        y = tr.y[:, 0]
        label = sel.label(v)
        parts.append(f"{label} range [{y.min():.4g}, {y.max():.4g}]")
    return f"{name}: " + ", ".join(parts)


# --------------------------------------------------------------------------- #
# Fig. 2
# --------------------------------------------------------------------------- #
def figure_2(
    run: Run, out_dir: Path, variants: FigureVariants | None = None, axis: int = 2
) -> FigureResult | None:
    """Fig. 2: four targets; 3-D paths (top) and z velocity/acceleration (bottom)."""
    cases = [sc for sc in FIG2_SCENARIOS if run.has(sc)]
    if not cases:
        return None
    sel = bound(run, variants)
    ncol = len(cases)
    fig = Figure(figsize=(4.2 * ncol, 10))
    zmax: dict[str, list[str]] = {}
    for col, name in enumerate(cases):
        sc = run.scenarios[name]
        demo = run.demo(name)
        ax3 = fig.add_subplot(3, ncol, col + 1, projection="3d")
        axv = fig.add_subplot(3, ncol, ncol + col + 1)
        axa = fig.add_subplot(3, ncol, 2 * ncol + col + 1)
        y0 = sc.start(demo)
        ax3.plot(*demo.y.T, color="grey", ls=":", lw=1.5, label="demo")
        axv.plot(demo.t, demo.dy[:, axis], **DEMO_STYLE)
        axa.plot(demo.t, demo.ddy[:, axis], **DEMO_STYLE)
        zmax.setdefault("demo", []).append(f"{demo.y[:, axis].max():.3f}")
        for v in sel.pick(FIG2_VARIANTS):
            tr = run.trajectory(name, v)
            if tr is None:
                continue
            st = sel.style(v)
            ax3.plot(*tr.y.T, **st)
            axv.plot(tr.t, tr.dy[:, axis], **st)
            axa.plot(tr.t, tr.ddy[:, axis], **st)
            zmax.setdefault(st["label"], []).append(f"{tr.y[:, axis].max():.3f}")
        ax3.scatter(*y0, color="tab:green", marker="o", s=30, label="y0")
        ax3.scatter(*sc.goal, color="tab:red", marker="x", s=40, label="g")
        ax3.scatter(*demo.goal, color="hotpink", marker="x", s=40, label="g_d")
        ax3.set_title(f"({sc.extras.get('target_id', col)}) {name}", fontsize=9)
        ax3.set_xlabel("x")
        ax3.set_ylabel("y")
        ax3.set_zlabel("z")
        axv.set_ylabel("ż [m/s]")
        axa.set_ylabel("z̈ [m/s²]")
        axa.set_xlabel("t [s]")
        for ax in (axv, axa):
            ax.grid(alpha=0.3)
        if col == 0:
            ax3.legend(fontsize=7, loc="upper left")
            axv.legend(fontsize=7)
    fig.suptitle("Fig. 2: 3-D generalization to four targets (velocity/acceleration of z)")
    fig.tight_layout()
    path = save_figure(fig, out_dir / "fig2_displaced_targets.png")
    reading = (
        "max z per target ("
        + ", ".join(c[-1] for c in cases)
        + "): "
        + "; ".join(f"{k} {'/'.join(v)}" for k, v in zmax.items())
        + "."
    )
    return FigureResult(path, "Fig. 2: four displaced targets (3-D)", reading)


# --------------------------------------------------------------------------- #
# Figs. 3-4 helpers
# --------------------------------------------------------------------------- #
def _position_at(obj: Mapping[str, Any], t: float) -> np.ndarray:
    """Bottom-centre of a moving scene object at time ``t`` (strict event semantics)."""
    pos = obj["positions"][0][1]
    for t_e, p in obj["positions"]:
        if t_e == 0.0 or t > t_e + 1e-12:
            pos = p
    return np.asarray(pos, dtype=float)


def _draw_box(ax: Axes, obj: Mapping[str, Any], t: float, **kw: Any) -> None:
    """The box: floor and two walls (open at the top)."""
    c = _position_at(obj, t)
    w, h = obj["width"], obj["height"]
    xs = [c[0] - w / 2, c[0] - w / 2, c[0] + w / 2, c[0] + w / 2]
    ys = [c[1] + h, c[1], c[1], c[1] + h]
    ax.plot(xs, ys, **kw)


def _draw_obstacle(ax: Axes, obj: Mapping[str, Any], t: float, **kw: Any) -> None:
    c = _position_at(obj, t)
    w, h = obj["width"], obj["height"]
    ax.add_patch(Rectangle((c[0] - w / 2, c[1]), w, h, **kw))


def via_point_groups_at(sc: Scenario, t: float = float("inf")) -> dict[str, np.ndarray]:
    """The via-point groups in force before a step starting at ``t`` (default: at the end).

    Events apply in time order with the runner's firing rule (:meth:`Event.due`):
    a ``via_points`` event replaces its group's points, ``clear_via_points``
    removes the group.  Groups keep the order in which they first appeared.
    """
    groups: dict[str, np.ndarray] = {}
    for e in sc.events:
        if not e.due(t, sc.dt) or e.group is None:
            continue
        if e.kind == "via_points":
            groups[e.group] = np.atleast_2d(np.asarray(e.points, dtype=float))
        elif e.kind == "clear_via_points":
            groups.pop(e.group, None)
    return groups


def _via_points_at(sc: Scenario, t: float) -> np.ndarray:
    """Via-points in force before a step starting at ``t`` (all groups, 2-D)."""
    pts = list(via_point_groups_at(sc, t).values())
    return np.concatenate(pts).reshape(-1, 2) if pts else np.empty((0, 2))


def _scene(ax: Axes, sc: Scenario, t: float, faded: bool = False) -> None:
    ex = sc.extras
    alpha = 0.35 if faded else 1.0
    if "obstacle" in ex:
        _draw_obstacle(ax, ex["obstacle"], t, facecolor="0.6", edgecolor="0.3", alpha=alpha * 0.7)
    if "box" in ex:
        _draw_box(ax, ex["box"], t, color="saddlebrown", lw=2, alpha=alpha)
    vp = _via_points_at(sc, t)
    if len(vp):
        ax.scatter(
            vp[:, 0],
            vp[:, 1],
            marker="o",
            s=28,
            facecolors="none" if faded else "k",
            edgecolors="k",
            alpha=alpha,
            zorder=5,
        )


# --------------------------------------------------------------------------- #
# Fig. 3
# --------------------------------------------------------------------------- #
def figure_3(
    run: Run, out_dir: Path, variants: FigureVariants | None = None
) -> FigureResult | None:
    """Fig. 3: DMP++ predicted paths before/after each event, executed path so far.

    Always DMP++'s (the predicted paths are its own); ``variants`` is accepted
    for a uniform signature and not used.
    """
    if not run.has(VP_SCENARIO):
        return None
    rec = run.record(VP_SCENARIO, "dmp_pp")
    tr = run.trajectory(VP_SCENARIO, "dmp_pp")
    if rec is None or tr is None or not rec.predicted_paths:
        return None
    sc = run.scenarios[VP_SCENARIO]
    snaps = rec.predicted_paths
    times = sorted({s.t for s in snaps})
    fig = Figure(figsize=(5.2 * len(times), 4.4))
    axes = fig.subplots(1, len(times), squeeze=False)
    for ax, t in zip(axes[0], times, strict=True):
        before = next((s for s in snaps if s.t == t and s.when == "before"), None)
        after = next((s for s in snaps if s.t == t and s.when == "after"), None)
        _scene(ax, sc, t - sc.dt, faded=True)  # in force at the previous step
        _scene(ax, sc, t)  # after the event
        done = tr.t <= t + 1e-12
        ax.plot(tr.y[done, 0], tr.y[done, 1], color="tab:blue", lw=2, label="executed")
        if before is not None:
            p = before.path
            ax.plot(p[:, 0], p[:, 1], color="cyan", ls="--", lw=1.5, label="predicted (before)")
        if after is not None:
            p = after.path
            ax.plot(
                p[:, 0], p[:, 1], color="lightskyblue", ls="--", lw=2, label="predicted (after)"
            )
        ax.set_title(f"t = {t:.3f} s", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.set_xlabel("x [m]")
    axes[0, 0].set_ylabel("y [m]")
    axes[0, 0].legend(fontsize=8, loc="upper left")
    fig.suptitle("Fig. 3: DMP++ re-plans at each via-point/target event")
    fig.tight_layout()
    path = save_figure(fig, out_dir / "fig3_dmp_pp_predictions.png")
    g = sc.final_goal()
    vp_err = _via_point_path_errors(sc, tr)
    reading = (
        f"events at t = {', '.join(f'{t:.3f}' for t in times)} s; the executed DMP++ path ends "
        f"{np.linalg.norm(tr.y[-1] - g):.1e} m from the displaced goal and passes the via-points "
        f"in force within {max(vp_err) if vp_err else float('nan'):.1e} m."
    )
    return FigureResult(path, "Fig. 3: DMP++ predicted paths at the events", reading)


def _via_point_path_errors(sc: Scenario, tr: Trajectory) -> list[float]:
    """Distance of the path to each via-point, for points still in force when passed.

    A group's points count from their event time until the group is replaced;
    the distance is the minimum over that time window (docs/method-metrics.md M9).
    """
    events = sc.events
    errs = []
    for i, e in enumerate(events):
        if e.kind != "via_points":
            continue
        t_end = next((f.t for f in events[i + 1 :] if f.group == e.group), float("inf"))
        window = (tr.t >= e.t) & (tr.t <= t_end + 1e-9)
        for p in e.points or ():
            d = np.linalg.norm(tr.y[window] - np.asarray(p), axis=1)
            if len(d) and np.argmin(d) < len(d) - 1:  # reached within the window
                errs.append(float(d.min()))
    return errs


# --------------------------------------------------------------------------- #
# Fig. 4
# --------------------------------------------------------------------------- #
def _demo_norms(demo: Demo, duration: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Demo ||ẏ||, ||ÿ|| from the trained GMP at s = t/t_last, ṡ = 1/T_f.

    See docs/method-scenarios.md §3.
    """
    gmp = GMP.fit(demo, 25, 1.5)
    s = t / t[-1]
    _, dy, ddy = gmp.evaluate(s, 1.0 / duration, 0.0)
    return np.linalg.norm(dy, axis=1), np.linalg.norm(ddy, axis=1)


def figure_4(
    run: Run, out_dir: Path, variants: FigureVariants | None = None
) -> FigureResult | None:
    """Fig. 4: final 2-D paths of DMP++ and VMP; ||ẏ||, ||ÿ|| (forward differences) vs demo."""
    if not run.has(VP_SCENARIO):
        return None
    sc = run.scenarios[VP_SCENARIO]
    sel = bound(run, variants)
    found = {v: run.trajectory(VP_SCENARIO, v) for v in sel.pick(FIG4_VARIANTS)}
    trs = {v: tr for v, tr in found.items() if tr is not None}
    if not trs:
        return None
    demo = run.demo(VP_SCENARIO)
    duration = sc.commanded_duration(demo)
    fig = Figure(figsize=(13, 5))
    axp = fig.add_subplot(1, 2, 1)
    axv = fig.add_subplot(2, 2, 2)
    axa = fig.add_subplot(2, 2, 4)
    _scene(axp, sc, 0.0, faded=True)
    _scene(axp, sc, float("inf"))
    peaks: list[str] = []
    t_demo: np.ndarray | None = None
    for v, tr in trs.items():
        st = sel.style(v)
        axp.plot(tr.y[:, 0], tr.y[:, 1], **st)
        dy = finite_differences(tr.t, tr.y, "forward")
        ddy = finite_differences(tr.t, dy, "forward")
        vn, an = np.linalg.norm(dy, axis=1), np.linalg.norm(ddy, axis=1)
        axv.plot(tr.t, vn, **st)
        axa.plot(tr.t, an, **st)
        peaks.append(f"{st['label']} {vn.max():.3g} m/s, {an.max():.3g} m/s²")
        if t_demo is None or tr.t[-1] > t_demo[-1]:
            t_demo = tr.t
    assert t_demo is not None  # trs is not empty
    dvn, dan = _demo_norms(demo, duration, t_demo)
    axv.plot(t_demo, dvn, **DEMO_STYLE)
    axa.plot(t_demo, dan, **DEMO_STYLE)
    peaks.append(f"demo {dvn.max():.3g} m/s, {dan.max():.3g} m/s²")
    axp.set_aspect("equal", adjustable="datalim")
    axp.set_xlabel("x [m]")
    axp.set_ylabel("y [m]")
    axp.grid(alpha=0.3)
    axp.legend(fontsize=8, loc="upper left")
    axv.set_ylabel("||ẏ|| [m/s]")
    axa.set_ylabel("||ÿ|| [m/s²]")
    axa.set_xlabel("t [s]")
    for ax in (axv, axa):
        ax.grid(alpha=0.3)
    axv.legend(fontsize=8)
    fig.suptitle("Fig. 4: DMP++ versus VMP with dynamic via-points")
    fig.tight_layout()
    path = save_figure(fig, out_dir / "fig4_dmp_pp_vs_vmp.png")
    reading = "peak ||ẏ||, ||ÿ|| (forward differences): " + "; ".join(peaks) + "."
    return FigureResult(path, "Fig. 4: DMP++ vs VMP, paths and speed/acceleration norms", reading)
