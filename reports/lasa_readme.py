"""The README's LASA tables, generated from a committed LASA report (``results/lasa``).

``tests/test_lasa_readme.py`` checks the README's marked blocks against these functions.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .figures.lasa import variant_label
from .lasa_metrics import LASA_COLUMNS, LASA_METRICS
from .lasa_significance import HELDOUT_METRICS, PAIRS_STEM, findings
from .tables import format_value, markdown_grid

TABLES_DIR = "tables"
#: The held-out table's columns in the README (labels of ``tables/heldout_medians.csv``).
HELDOUT_README = ("DTW", "Fréchet")


def _read(path: Path) -> pd.DataFrame:
    return pd.read_csv(path, index_col="variant", na_values=["n/a"], keep_default_na=False)


def _read_bands(path: Path) -> pd.DataFrame:
    """A bands table as text (a band such as ``"2"`` stays a band, ``"n/a"`` stays ``n/a``)."""
    frame = pd.read_csv(path, index_col="variant", dtype=str, keep_default_na=False)
    for col in ("mean position", "sd"):
        frame[col] = frame[col].astype(float)
    return frame


def readme_table(report_dir: str | Path) -> str:
    """The README's LASA ranking: rank bands over the sweep, then over the new starts.

    Read from ``tables/bands.csv`` and ``tables/new_starts_bands.csv`` of a LASA report:
    per metric the rank band the Friedman and Nemenyi tests allow (variants that cannot be
    told apart share ranks), and the mean position over the metrics with its spread.
    """
    tables = Path(report_dir) / TABLES_DIR
    columns = LASA_COLUMNS
    groups = [("all scenarios but the held-out demos", tables / "bands.csv")]
    if (tables / "new_starts_bands.csv").is_file():
        groups.append(("new starts only", tables / "new_starts_bands.csv"))
    frames = [(label, _read_bands(path)) for label, path in groups]
    metrics = [m for m, _, _ in LASA_METRICS if m in frames[0][1].columns]
    header = ["variant", *(columns[m] for m in metrics), "mean position ± sd"]
    rows: list[list[str]] = []
    for label, frame in frames:
        rows.append([f"*{label}*", *([""] * (len(header) - 1))])
        for v, row in frame.iterrows():
            spread = (
                f"{format_value(float(row['mean position']), 3)} ± "
                f"{format_value(float(row['sd']), 2)}"
            )
            cells = [str(row[m]) if m in frame.columns else "n/a" for m in metrics]
            rows.append([f"{variant_label(str(v))} (`{v}`)", *cells, spread])
    return markdown_grid(header, rows)


def readme_heldout_table(report_dir: str | Path) -> str:
    """The README's held-out table: median DTW and Fréchet [mm] with 95 % intervals, bands.

    Read from ``tables/heldout_medians.csv`` and ``tables/heldout_bands.csv``; empty when
    the report has no held-out cells.
    """
    tables = Path(report_dir) / TABLES_DIR
    path = tables / "heldout_medians.csv"
    if not path.is_file():
        return ""
    medians = _read(path)
    bands = (
        _read(tables / "heldout_bands.csv") if (tables / "heldout_bands.csv").is_file() else None
    )
    header = ["variant", "cells"]
    for lb in HELDOUT_README:
        header += [f"median {lb} [mm] (95 % interval)", f"{lb} band"]
    rows = []
    for v, r in medians.iterrows():
        row = [f"{variant_label(str(v))} (`{v}`)", format_value(float(r["cells"]))]
        for lb, metric in zip(HELDOUT_README, ("dtw_coarse", "frechet_coarse"), strict=True):
            med, lo, hi = (1e3 * float(r[c]) for c in (lb, f"{lb} 95% low", f"{lb} 95% high"))
            row.append(
                "n/a"
                if np.isnan(med)
                else f"{format_value(med, 3)} ({format_value(lo, 3)}–{format_value(hi, 3)})"
            )
            band = "n/a"
            if bands is not None and v in bands.index and metric in bands.columns:
                band = str(bands.at[str(v), metric])
            row.append(band)
        rows.append(row)
    return markdown_grid(header, rows)


#: The README's findings: (row-group title, file-name prefix of the report's tables).
FINDINGS_SCOPES = (
    ("all scenarios but the held-out demos", ""),
    ("new starts only", "new_starts_"),
    ("held-out human demonstrations", "heldout_"),
)


def readme_findings(report_dir: str | Path) -> str:
    """The README's sentences: per scope and metric, the differences the post-hoc test supports.

    Read from ``tables/<prefix>pairs.csv`` and ``tables/<prefix>bands.csv`` of a LASA
    report (:func:`dmpbench.reports.lasa_significance.findings`); scopes without tables
    are left out.
    """
    tables = Path(report_dir) / TABLES_DIR
    lines = []
    for title, prefix in FINDINGS_SCOPES:
        pairs_path, bands_path = tables / f"{prefix}{PAIRS_STEM}.csv", tables / f"{prefix}bands.csv"
        if not (pairs_path.is_file() and bands_path.is_file()):
            continue
        pairs = pd.read_csv(pairs_path, keep_default_na=False)
        analysed = [c for c in _read_bands(bands_path).columns if c not in ("mean position", "sd")]
        columns = dict(HELDOUT_METRICS) if prefix == "heldout_" else LASA_COLUMNS
        lines.append(f"*{title}*:")
        lines += [f"- {line}" for line in findings(pairs, analysed, columns)]
    return "\n".join(lines) + "\n" if lines else ""
