"""Demonstrations shipped with dmpbench, loadable by name.

The paper's demonstrations live in ``scenarios/data/paper_demos`` (CSV
conversions of the authors' ``.mat`` files; MIT licence, Copyright (c) 2022
Antonis Sidiropoulos -- see ``scenarios/data/paper_demos/README.md`` and
``LICENSE``).  Extra sources (e.g. LASA) register a loader with
:func:`register_source`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from importlib import resources

import numpy as np

from ..variants import Demo

#: name -> (file, demo duration for phase-only files, derivative handling)
_PAPER_FILES: dict[str, str] = {
    "comp_scalings": "comp_scalings_demo.csv",
    "demo_data1": "demo_data1.csv",
    "same_start_goal": "demo_same_start_goal.csv",
    "demo_data3": "demo_data3.csv",
    "vp": "vp_demo.csv",
}

#: The vp demo stores phases; the paper's script runs it with T_f = 6 s.
VP_DURATION = 6.0

_SOURCES: dict[str, Callable[[str], Demo]] = {}


def register_source(prefix: str, loader: Callable[[str], Demo]) -> None:
    """Make ``load(f"{prefix}:{name}")`` call ``loader(name)``."""
    _SOURCES[prefix] = loader


def _read_csv(filename: str) -> tuple[list[str], np.ndarray]:
    path = resources.files(__package__) / "data" / "paper_demos" / filename
    with path.open("r") as fh:
        header = fh.readline().strip().split(",")
        data = np.loadtxt(fh, delimiter=",", ndmin=2)
    return header, data


@cache
def _load_paper(name: str, derivative: str) -> Demo:
    try:
        filename = _PAPER_FILES[name]
    except KeyError:
        raise ValueError(f"unknown demo '{name}'; available: {', '.join(available())}") from None
    header, data = _read_csv(filename)
    t = data[:, 0]
    if header[0] == "s":
        t = t * VP_DURATION
    # demo_data3 stores every sample twice: keep the first of each time stamp.
    keep = np.concatenate([[True], np.diff(t) > 0])
    data, t = data[keep], t[keep]
    ycols = [i for i, h in enumerate(header) if h.startswith("y")]
    dcols = [i for i, h in enumerate(header) if h.startswith("dy")]
    ddcols = [i for i, h in enumerate(header) if h.startswith("ddy")]
    y = data[:, ycols]
    dy = data[:, dcols] if dcols else None
    ddy = data[:, ddcols] if ddcols else None
    return Demo(t, y, dy, ddy, derivative=derivative)


def load(name: str, derivative: str = "forward") -> Demo:
    """Load a shipped demonstration by name.

    Parameters
    ----------
    name : str
        One of :func:`available` (``"comp_scalings"``, ``"demo_data1"``,
        ``"same_start_goal"``, ``"demo_data3"``, ``"vp"``), or
        ``"source:name"`` for a registered source (e.g. ``"lasa:Angle"``).
    derivative : {"forward", "central"}
        Finite differences for derivatives the file does not store
        (``"forward"`` with a trailing zero is the paper scripts' convention).

    Returns
    -------
    variants.Demo
    """
    if ":" in name:
        prefix, rest = name.split(":", 1)
        if prefix not in _SOURCES:
            raise ValueError(f"unknown demo source '{prefix}'; registered: {sorted(_SOURCES)}")
        return _SOURCES[prefix](rest)
    return _load_paper(name, derivative)


def available() -> list[str]:
    """Names of the shipped paper demonstrations."""
    return sorted(_PAPER_FILES)
