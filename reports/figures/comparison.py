"""One comparison figure per scenario group of the verdict, drawing every variant of the run.

The paper's Figs. 1-4 and 6 draw their built-in variant lists; next to them,
:func:`comparison_figures` draws, for each paper group of the verdict
(:data:`dmpbench.reports.verdict.PAPER_GROUPS`: Fig. 1's 1-DoF cases, Fig. 2's
displaced targets, the moving via-points, the kinematic limits, the new
starts), every variant of :func:`comparison_variants` whose cell in the
group's scenario has a trajectory -- built-ins, peers and plug-ins alike, each
under its label in ``meta.json`` and its style
(:class:`~dmpbench.reports.figures.style.FigureVariants`, so a plug-in looks the
same here as in the paper figures).

One column per scenario of the group, three rows: the path (``y(t)`` in 1-D,
the x-y plane in 2-D, the 3-D path otherwise), then the velocity and the
acceleration (signed in 1-D, their norms otherwise), both differentiated from
the executed positions.  The demo is drawn time-scaled to the scenario's
commanded duration, with the start, the final goal and, in 2-D, the final
via-points.  Every panel keeps to a window around the demo
(:func:`window`): a variant leaving it (the classical DMP's 1080-fold
overscaling of Fig. 1a) would otherwise flatten every other curve, so the
axes stop at the window and the panel names the variants drawn off its scale.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ...engine.results import Run
from ...scenarios.scenario import Scenario
from ...variants.interface import Demo, Trajectory, finite_differences
from ...variants.registry import is_ranked
from ..verdict import PAPER_GROUPS, Group
from .kinematic_limits import STYLE as LIMITS_STYLE
from .paper import bound, via_point_groups_at
from .style import DEMO_STYLE, FigureResult, FigureVariants, save_figure

#: File names of the comparison figures start with this (``compare_fig_1_1_dof.png``).
PREFIX = "compare_"
#: A position panel spans the demo's range (with start and goal) widened by this many
#: times that range on each side.
POSITION_MARGIN = 1.0
#: A velocity or acceleration panel spans this many times the demo's peak magnitude.
DERIVATIVE_MARGIN = 5.0
#: What each row of a comparison figure shows, by the number of DoF drawn (1 or more).
ROW_LABELS = {1: ("y", "ẏ", "ÿ"), 2: ("path", "‖ẏ‖", "‖ÿ‖")}


def comparison_variants(run: Run) -> list[str]:
    """The variants a comparison figure draws: every ranked variant of ``run``, in run order.

    Built-ins, peers and plug-ins; a library-default configuration such as
    ``mp_dmp@defaults`` is not ranked (:func:`dmpbench.variants.registry.is_ranked`) and
    is not drawn.
    """
    return [v for v in run.variants if is_ranked(v)]


def file_name(group: Group) -> str:
    """``compare_<slug of the group's title>.png``.

    Examples
    --------
    >>> file_name(PAPER_GROUPS[0])
    'compare_fig_1_1_dof.png'
    """
    slug = re.sub(r"[^a-z0-9]+", "_", group.title.lower()).strip("_")
    return f"{PREFIX}{slug}.png"


@dataclass(frozen=True)
class Window:
    """The plotted range of one panel axis (``lo < hi``)."""

    lo: float
    hi: float

    def holds(self, values: np.ndarray) -> bool:
        """True when every finite value lies inside the window."""
        v = values[np.isfinite(values)]
        return bool(np.all((v >= self.lo) & (v <= self.hi)))


def window(reference: np.ndarray, margin: float, symmetric: bool = False) -> Window:
    """The window of a panel axis from the ``reference`` values (demo, start, goal).

    ``symmetric``: ``[-margin * peak, margin * peak]`` around 0, for a velocity or
    acceleration; otherwise the reference range widened by ``margin`` times its
    span on each side.  A reference without span gets a span of 1e-3 (or of its
    magnitude, if larger).

    Examples
    --------
    >>> window(np.array([0.0, 1.0]), 1.0)
    Window(lo=-1.0, hi=2.0)
    >>> window(np.array([-0.5, 2.0]), 5.0, symmetric=True)
    Window(lo=-10.0, hi=10.0)
    """
    ref = np.asarray(reference, dtype=float)
    ref = ref[np.isfinite(ref)]
    if ref.size == 0:
        raise ValueError("a panel window needs at least one finite reference value")
    if symmetric:
        peak = float(np.max(np.abs(ref))) or 1e-3
        return Window(-margin * peak, margin * peak)
    lo, hi = float(ref.min()), float(ref.max())
    span = hi - lo if hi > lo else max(1e-3, abs(hi))
    return Window(lo - margin * span, hi + margin * span)


@dataclass(frozen=True)
class Curves:
    """What one panel column draws of one trajectory (or of the demo)."""

    t: np.ndarray
    y: np.ndarray  # (m, n) positions
    dy: np.ndarray  # (m,) signed in 1-D, norm otherwise
    ddy: np.ndarray


def _curves(t: np.ndarray, y: np.ndarray, dy: np.ndarray, ddy: np.ndarray) -> Curves:
    if y.shape[1] == 1:
        return Curves(t, y, dy[:, 0], ddy[:, 0])
    return Curves(t, y, np.linalg.norm(dy, axis=1), np.linalg.norm(ddy, axis=1))


def executed_curves(tr: Trajectory) -> Curves:
    """Positions of ``tr`` and their central-difference velocity and acceleration."""
    dy = finite_differences(tr.t, tr.y, "central")
    return _curves(tr.t, tr.y, dy, finite_differences(tr.t, dy, "central"))


def demo_curves(demo: Demo, duration: float) -> Curves:
    """The demo time-scaled to ``duration`` (its velocity and acceleration scaled to match)."""
    k = demo.duration / duration
    t = (demo.t - demo.t[0]) / k
    return _curves(t, demo.y, demo.dy * k, demo.ddy * k**2)


def line_style(sel: FigureVariants, variant: str) -> dict[str, Any]:
    """The variant's line style under its run label (the MPC variants: Fig. 6's styles)."""
    label = sel.labels.get(variant) or sel.label(variant)
    if variant in LIMITS_STYLE:
        return {**LIMITS_STYLE[variant], "label": label}
    return sel.style(variant, label=label)


def _masked(y: np.ndarray, windows: Sequence[Window]) -> np.ndarray:
    """``y`` with the samples outside any axis window as NaN (3-D axes do not clip)."""
    inside = np.ones(len(y), dtype=bool)
    for j, w in enumerate(windows):
        inside &= (y[:, j] >= w.lo) & (y[:, j] <= w.hi)
    return np.where(inside[:, None], y, np.nan)


class _Column:
    """The three panels of one scenario: draws curves and remembers who left the window."""

    def __init__(self, fig: Figure, sc: Scenario, demo: Demo, col: int, ncol: int) -> None:
        self.sc = sc
        self.demo = demo_curves(demo, sc.commanded_duration(demo))
        self.n = demo.y.shape[1]
        self.start = np.asarray(sc.start(demo), dtype=float)
        self.goal = np.asarray(sc.final_goal(), dtype=float)[: self.n]
        kw = {"projection": "3d"} if self.n >= 3 else {}
        self.path: Axes = fig.add_subplot(3, ncol, col + 1, **kw)
        self.vel: Axes = fig.add_subplot(3, ncol, ncol + col + 1)
        self.acc: Axes = fig.add_subplot(3, ncol, 2 * ncol + col + 1)
        ref = np.vstack([self.demo.y, self.start, self.goal])
        self.pos_windows = [window(ref[:, j], POSITION_MARGIN) for j in range(min(self.n, 3))]
        self.vel_window = window(self.demo.dy, DERIVATIVE_MARGIN, symmetric=True)
        self.acc_window = window(self.demo.ddy, DERIVATIVE_MARGIN, symmetric=True)
        self.off: dict[str, list[str]] = {}  # panel -> labels drawn off its scale

    def _mark(self, panel: str, label: str, inside: bool) -> None:
        if not inside:
            self.off.setdefault(panel, []).append(label)

    def draw(self, c: Curves, style: Mapping[str, Any], is_demo: bool = False) -> None:
        """Draw one variant's (or the demo's) curves in the three panels."""
        label = str(style.get("label", ""))
        if self.n == 1:
            self.path.plot(c.t, c.y[:, 0], **style)
            if not is_demo:
                self._mark("y", label, self.pos_windows[0].holds(c.y[:, 0]))
        elif self.n == 2:
            self.path.plot(c.y[:, 0], c.y[:, 1], **style)
            if not is_demo:
                inside = all(w.holds(c.y[:, j]) for j, w in enumerate(self.pos_windows))
                self._mark("path", label, inside)
        else:
            y = c.y[:, :3] if is_demo else _masked(c.y[:, :3], self.pos_windows)
            self.path.plot(*y.T, **style)
            if not is_demo:
                self._mark("path", label, bool(np.isfinite(y).all()))
        self.vel.plot(c.t, c.dy, **style)
        self.acc.plot(c.t, c.ddy, **style)
        if not is_demo:
            rows = ROW_LABELS[min(self.n, 2)]
            self._mark(rows[1], label, self.vel_window.holds(c.dy))
            self._mark(rows[2], label, self.acc_window.holds(c.ddy))

    def finish(self, title: str) -> None:
        """Markers, windows, labels and the off-scale notes of the three panels."""
        rows = ROW_LABELS[min(self.n, 2)]
        if self.n == 1:
            self.path.axhline(self.goal[0], color="tab:red", lw=0.8, ls="--", label="g")
        else:
            pts = np.vstack([self.start, self.goal])[:, : min(self.n, 3)]
            _points(self.path, pts[:1], color="tab:green", marker="o", s=30, label="y0")
            _points(self.path, pts[1:], color="tab:red", marker="x", s=40, label="g")
            if self.n == 2:
                groups = list(via_point_groups_at(self.sc).values())
                if groups:
                    vp = np.concatenate(groups).reshape(-1, 2)
                    _points(self.path, vp, color="k", marker="o", s=24, label="via-points")
        panels = ((self.path, rows[0]), (self.vel, rows[1]), (self.acc, rows[2]))
        for ax, name in panels:
            off = self.off.get(name)
            if off:
                self._clip(ax, name)
                ax.text(
                    0.02, 0.98, "off scale: " + ", ".join(off), transform=ax.transAxes,
                    fontsize=7, va="top", ha="left", color="0.25",
                    bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
                )  # fmt: skip
            ax.grid(alpha=0.3)
        self.path.set_title(title, fontsize=9)
        if self.n == 1:
            self.path.set_ylabel("y")
        else:
            self.path.set_xlabel("x")
            self.path.set_ylabel("y")
            if self.n >= 3:
                self.path.set_zlabel("z")  # type: ignore[attr-defined]
        self.vel.set_ylabel(rows[1])
        self.acc.set_ylabel(rows[2])
        self.acc.set_xlabel("t [s]")
        if self.n == 1:
            self.path.set_xlabel("t [s]")

    def _clip(self, ax: Axes, name: str) -> None:
        if name == "y":
            ax.set_ylim(self.pos_windows[0].lo, self.pos_windows[0].hi)
        elif name == "path":
            ax.set_xlim(self.pos_windows[0].lo, self.pos_windows[0].hi)
            ax.set_ylim(self.pos_windows[1].lo, self.pos_windows[1].hi)
            if self.n >= 3:
                ax.set_zlim(self.pos_windows[2].lo, self.pos_windows[2].hi)  # type: ignore[attr-defined]
        else:  # a velocity or acceleration: signed in 1-D, a norm (from 0) otherwise
            w = self.vel_window if name in ("ẏ", "‖ẏ‖") else self.acc_window
            ax.set_ylim(w.lo if self.n == 1 else 0.0, w.hi)


def _points(ax: Axes, pts: np.ndarray, **kw: Any) -> None:
    """Scatter the rows of ``pts`` (2 or 3 columns) into ``ax`` (2-D or 3-D axes)."""
    if pts.shape[1] >= 3:
        ax.scatter(pts[:, 0], pts[:, 1], zs=pts[:, 2], **kw)
    else:
        ax.scatter(pts[:, 0], pts[:, 1], **kw)


def _legend(fig: Figure) -> None:
    """One legend for the figure: every label once, in order of appearance."""
    seen: dict[str, Any] = {}
    for ax in fig.axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, handle)
    fig.legend(
        list(seen.values()), list(seen), loc="lower center", ncol=min(len(seen), 6), fontsize=8,
        bbox_to_anchor=(0.5, -0.01),
    )  # fmt: skip


def figure_group(
    run: Run, group: Group, out_dir: Path, variants: FigureVariants | None = None
) -> FigureResult | None:
    """The comparison figure of ``group`` (None when the run has none of its scenarios
    or no variant ran there)."""
    sel = bound(run, variants)
    cases = [s for s in group.tags if run.has(s)]
    drawn = {
        s: {v: tr for v in comparison_variants(run) if (tr := run.trajectory(s, v)) is not None}
        for s in cases
    }
    cases = [s for s in cases if drawn[s]]
    if not cases:
        return None
    ncol = len(cases)
    fig = Figure(figsize=(4.4 * ncol + 0.6, 10.5))
    off: dict[str, list[str]] = {}  # scenario tag -> labels cut at a panel's edge
    for col, name in enumerate(cases):
        sc = run.scenarios[name]
        column = _Column(fig, sc, run.demo(name), col, ncol)
        column.draw(column.demo, DEMO_STYLE, is_demo=True)
        for v, tr in drawn[name].items():
            column.draw(executed_curves(tr), line_style(sel, v))
        column.finish(f"{group.tags[name]}: {name}")
        cut = list(dict.fromkeys(x for labels in column.off.values() for x in labels))
        if cut:
            off[group.tags[name]] = cut
    fig.suptitle(f"{group.title}: every variant of the run", fontsize=11)
    fig.tight_layout(rect=(0.0, 0.05, 1.0, 1.0))
    _legend(fig)
    path = save_figure(fig, out_dir / file_name(group))
    labels = list(dict.fromkeys(line_style(sel, v)["label"] for d in drawn.values() for v in d))
    reading = f"{len(labels)} variants drawn ({', '.join(labels)})"
    if off:
        where = "; ".join(f"{tag}: {', '.join(labels)}" for tag, labels in off.items())
        reading += f"; beyond the demo's scale, cut at the panel's edge: {where}"
    return FigureResult(path, f"{group.title}: every variant", reading + ".")


def comparison_figures(
    run: Run, out_dir: Path, variants: FigureVariants | None = None
) -> list[FigureResult]:
    """The comparison figure of every paper group of the verdict the run holds, in order."""
    out = []
    for group in PAPER_GROUPS:
        res = figure_group(run, group, out_dir, variants)
        if res is not None:
            out.append(res)
    return out
