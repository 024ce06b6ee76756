"""Shared pieces of the report figures: line styles per variant, the written-figure record, saving.

Figures are drawn on :class:`matplotlib.figure.Figure` objects (no pyplot, no
backend switch) and saved with :func:`_save`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

#: Line styles per variant (paper colours where it has them).
STYLES: dict[str, dict[str, Any]] = {
    "dmp_pp": {"color": "tab:blue", "lw": 1.8, "label": "DMP++"},
    "dmp": {"color": "#d4a017", "lw": 1.4, "ls": ":", "label": "DMP"},
    "dmp_rot": {"color": "tab:purple", "lw": 1.4, "ls": "--", "label": "DMP-rot"},
    "dmp_bio_plus": {"color": "tab:red", "lw": 1.2, "ls": "-.", "label": "DMP-bio+"},
    "vmp": {"color": "tab:orange", "lw": 1.6, "label": "VMP"},
    # the peer libraries' variants (the ``peers`` extra; docs/peers.md)
    "mp_dmp": {"color": "tab:gray", "lw": 1.2, "ls": "--", "label": "movement_primitives DMP"},
    "mp_cartesian_dmp": {
        "color": "tab:gray",
        "lw": 1.2,
        "ls": "--",
        "label": "movement_primitives CartesianDMP",
    },
    "mp_promp": {"color": "tab:brown", "lw": 1.2, "ls": ":", "label": "movement_primitives ProMP"},
    "pydmps_dmp": {"color": "tab:olive", "lw": 1.2, "ls": "-.", "label": "pydmps DMP"},
}
DEMO_STYLE: dict[str, Any] = {"color": "tab:green", "ls": "-.", "lw": 1.4, "label": "demo"}
DPI = 110


@dataclass(frozen=True)
class FigureResult:
    """A written figure."""

    path: Path
    title: str
    reading: str


def _style(variant: str, **over: Any) -> dict[str, Any]:
    st = dict(STYLES.get(variant, {"lw": 1.2, "label": variant}))
    st.update(over)
    return st


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    return path
