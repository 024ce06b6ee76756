"""Fig. 6: position, velocity and acceleration with soft/hard limits and via-points (Sec. 4.4).

:func:`figure_limits` takes trajectory CSVs written by the runner
(``trajectories/kinematic_limits/<variant>.csv``) or :class:`Trajectory`
objects, the limits mapping of ``scenario.extras["limits"]`` and the via-points
``((s, y), ...)``; the demo is drawn time-normalised to ``T_f``.  Drawn on a
:class:`matplotlib.figure.Figure` (no pyplot).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ...engine.store import read_trajectory
from ...variants.interface import Demo, Trajectory
from ...variants.kinematic_limits.variants import ORDERS, KinematicLimits
from .style import FigureVariants

STYLE: dict[str, dict[str, Any]] = {
    "mpc_dmp_pp": {"color": "tab:blue", "ls": "-", "label": "DMP++"},
    "mpc_classical": {"color": "#c8a400", "ls": ":", "lw": 2.0, "label": "DMP (classical scaling)"},
}


def figure_limits(
    runs: Mapping[str, Trajectory | str | Path],
    limits: Mapping[str, Any],
    via_points: Sequence[tuple[float, float]] = (),
    demo: Demo | None = None,
    duration: float | None = None,
    path: str | Path | None = None,
    variants: FigureVariants | None = None,
) -> Figure:
    """Draw the three Fig. 6 panels; save to ``path`` when given.

    Parameters
    ----------
    runs : mapping
        Variant name -> trajectory (or its CSV path).
    limits : mapping
        ``{"position": (lo, hi), "velocity": ..., "acceleration": ..., "slack": (...)}``.
    via_points : sequence of (s, y)
        Via-point phases and positions (drawn at ``t = s T_f``).
    demo : Demo, optional
        Drawn time-normalised to ``duration``.
    duration : float, optional
        ``T_f`` (default: the demo duration, else 5 s).
    path : path, optional
        Where to save the PNG.
    variants : FigureVariants, optional
        Labels and styles of the variants :data:`STYLE` does not know (plug-ins).

    Returns
    -------
    matplotlib.figure.Figure
        The three panels (position, velocity, acceleration), drawn without pyplot.
    """
    trajs = {k: read_trajectory(v) if isinstance(v, str | Path) else v for k, v in runs.items()}
    lim = KinematicLimits.from_spec(limits, 1)
    T = duration or (demo.duration if demo is not None else 5.0)
    fig = Figure(figsize=(7, 7.5))
    axes = fig.subplots(3, 1, sharex=True)
    units = ("[m]", "[m/s]", "[m/s²]")
    for o, ax in enumerate(axes):
        if demo is not None:
            scale = (demo.duration / T) ** o
            x = (demo.y, demo.dy, demo.ddy)[o][:, 0] * scale
            ax.plot(demo.phase * T, x, "-.", color="tab:green", label="demo")
        for name, tr in trajs.items():
            x = (tr.y, tr.dy, tr.ddy)[o][:, 0]
            st = STYLE.get(name)
            if st is None:
                st = (variants or FigureVariants()).style(name)
            ax.plot(tr.t, x, **st)
        for bound in (lim.lower, lim.upper):
            if np.isfinite(bound[o, 0]):
                ax.axhline(bound[o, 0], color="magenta", ls="--", lw=0.8)
        for bound in (lim.hard_lower, lim.hard_upper):
            if np.isfinite(bound[o, 0]):
                ax.axhline(bound[o, 0], color="grey", ls="--", lw=0.8)
        if o == 0:
            for s, y in via_points:
                ax.plot(s * T, y, "r*", ms=10)
        ax.set_ylabel(f"{ORDERS[o]} {units[o]}")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
