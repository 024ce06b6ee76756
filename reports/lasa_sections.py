"""Sections of the LASA report's index: the significance headline and the held-out demos.

Text and tables only; the numbers come from :mod:`dmpbench.reports.lasa_significance`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from ..scenarios.lasa import HELDOUT_CASE
from .figures.lasa import variant_label
from .lasa_significance import (
    bands_markdown,
    findings_markdown,
    friedman_line,
    interval_markdown,
    method_text,
)
from .lasa_statistics import ALPHA
from .lasa_tables import labelled_markdown, rank_columns

TABLES_DIR = "tables"


def relative_path(path: Path, root: Path) -> str:
    """``path`` relative to ``root``, as a POSIX string (both resolved first)."""
    return path.resolve().relative_to(root.resolve()).as_posix()


def headline_table(
    summary: pd.DataFrame, columns: dict[str, str], label: Callable[[str], str] = variant_label
) -> str:
    """Ranks per metric and the mean rank, labelled, the best of each column in bold."""
    return labelled_markdown(summary, rank_columns(summary, columns), digits=3, label=label)


def headline_section(
    sig: Any, summary: pd.DataFrame, columns: dict[str, str], out: Path
) -> list[str]:
    """The headline: rank bands per metric (significance), then the plain mean-badness ranks."""
    parts = ["## Headline: rank bands per metric (1 = best)\n"]
    if sig is not None:
        parts += [
            method_text() + " " + friedman_line(sig, columns) + "\n",
            bands_markdown(sig, columns),
            f"\nThe differences the post-hoc test supports (p < {ALPHA}; every other pair cannot "
            f"be told apart; [pairs.csv]({TABLES_DIR}/pairs.csv)):\n",
            findings_markdown(sig, columns),
            f"\nAlso as [CSV]({TABLES_DIR}/bands.csv), [Markdown]({TABLES_DIR}/bands.md); "
            f"the tests per metric in [friedman.csv]({TABLES_DIR}/friedman.csv), each metric's "
            f"mean ranks, bands and median intervals in `{TABLES_DIR}/stats_<metric>.csv`.\n",
        ]
        for m, fig in sig.figures.items():
            parts.append(f"![{fig.title}]({relative_path(fig.path, out)})\n")
            parts.append(f"`{m}`: {fig.reading}\n")
    parts += [
        "Order by mean badness alone (no test; the mean rank over unlike metrics is shown "
        "for reference only, the bands above are the verdict):\n",
        headline_table(summary, columns),
        f"\nAlso as [CSV]({TABLES_DIR}/ranks.csv), [Markdown]({TABLES_DIR}/ranks.md), "
        f"[LaTeX]({TABLES_DIR}/ranks.tex).\n",
    ]
    return parts


def heldout_section(
    heldout: tuple[pd.DataFrame, Any], cases_of: dict[str, str], n_shapes: int, out: Path
) -> list[str]:
    """Which primitive generalizes as a person did: scores against the held-out demos."""
    medians, sig = heldout
    per_shape = sum(1 for c in cases_of.values() if c == HELDOUT_CASE) // max(n_shapes, 1)
    parts = [
        "## Held-out human demonstrations: which primitive generalizes as a person did\n",
        f"Per shape, {per_shape} cells start at another human demonstration's first sample "
        "with its goal (last sample) and duration; the variants still learn the suite's one "
        "demonstration, and every metric compares the execution with the held-out "
        "demonstration (DTW and Fréchet on the same 50-point normalized-time resampling for "
        "every variant, shape error, endpoint error = final goal error). These cells are "
        "not part of the rankings above. Median over the cells with its 95 % bootstrap "
        "interval (shapes resampled):\n",
        interval_markdown(medians, ["DTW", "Fréchet", "E_shape", "endpoint"]),
        f"\nTable: [CSV]({TABLES_DIR}/heldout_medians.csv).\n",
    ]
    if sig is not None:
        columns = {"dtw_coarse": "DTW", "frechet_coarse": "Fréchet"}
        columns |= {"shape_error.norm": "E_shape", "goal_error.position": "endpoint"}
        parts += [
            "Rank bands (Friedman over the shapes, Nemenyi post-hoc, as above). "
            + friedman_line(sig, columns)
            + "\n",
            bands_markdown(sig, columns),
            f"\nSupported differences ([heldout_pairs.csv]({TABLES_DIR}/heldout_pairs.csv)):\n",
            findings_markdown(sig, columns),
        ]
        for fig in sig.figures.values():
            parts.append(f"\n![{fig.title}]({relative_path(fig.path, out)})\n")
    return parts
