"""Assemble a report directory from a results directory.

``build_report(run_dir, out_dir)`` writes::

    out_dir/index.md          the verdict (reports.verdict), figures with one line of
                              reading each, links to the tables, cells, provenance
    out_dir/results.csv       copy of the run's tidy results
    out_dir/meta.json         copy of the run's provenance (code, packages, machine)
    out_dir/tables/...        reports.metric_tables.write_tables output (Markdown, LaTeX)
    out_dir/figures/*.png     reports.figures (the paper's Figs. 1-4 and 6, pose figures)

Everything is read from the run directory through
:mod:`dmpbench.engine.store` / :mod:`dmpbench.engine.results` (``results.csv``
under the store's NaN rule, ``meta.json``, trajectories, cell records); no live
objects.

The report owns ``out_dir/tables/`` and ``out_dir/figures/``: before writing,
it deletes the files of the kinds it generates there (:data:`GENERATED`), so
after a rebuild into an existing directory the output set is exactly what this
run produces -- a metric or figure the results no longer have leaves no stale
file behind.  Other files in those directories are left alone.
"""

from __future__ import annotations

import math
import shutil
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd

from ..engine import history, store
from ..engine.integrity import CheckedRun, check_run
from ..engine.results import open_run
from ..engine.store import META_FILE, RESULTS_FILE
from ..metrics.registry import is_timing
from .figures import FigureResult, write_figures
from .verdict import _reason

INDEX = "index.md"
TABLES_DIR = "tables"
FIGURES_DIR = "figures"
#: File patterns the report generates (and so deletes before writing), per subdirectory.
GENERATED: dict[str, tuple[str, ...]] = {
    TABLES_DIR: ("*.csv", "*.md", "*.tex"),  # .csv: written by earlier versions
    FIGURES_DIR: ("*.png",),
}


def read_results(run_dir: str | Path) -> pd.DataFrame:
    """Read ``results.csv`` of a run directory (:func:`dmpbench.engine.store.read_results`).

    Notes are strings (``""`` when empty); ``value`` is float, NaN by the
    store's NaN rule.
    """
    return store.read_results(run_dir)


def is_timing_metric(metric: str) -> bool:
    """True for rows of metrics declared ``timing`` (wall time; excluded from reproducibility
    checks): :func:`dmpbench.metrics.registry.is_timing`."""
    return is_timing(metric)


def _copy(src: Path, dst: Path) -> None:
    if src.resolve() != dst.resolve():
        shutil.copyfile(src, dst)


def clear_generated(out_dir: str | Path) -> list[Path]:
    """Delete the files a previous report wrote into ``out_dir/tables`` and ``out_dir/figures``.

    Only files matching :data:`GENERATED` directly inside those two
    directories are removed; subdirectories and other files stay.

    Returns
    -------
    list of pathlib.Path
        The files deleted.
    """
    removed = []
    for sub, patterns in GENERATED.items():
        d = Path(out_dir) / sub
        if not d.is_dir():
            continue
        for pattern in patterns:
            for f in sorted(d.glob(pattern)):
                if f.is_file() or f.is_symlink():
                    f.unlink()
                    removed.append(f)
    return removed


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _status_table(meta: dict[str, Any]) -> str:
    cells = meta.get("cells", {})
    scenarios = list(meta.get("scenarios", {}))
    variant_names = list(meta.get("variants", {}))
    mark = {"ok": "ok", "not_applicable": "n/a", "failed": "**failed**"}
    lines = [
        "| scenario | " + " | ".join(variant_names) + " |",
        "|---|" + "---|" * len(variant_names),
    ]
    by_reason: dict[tuple[str, str], list[str]] = {}
    for sc in scenarios:
        row = []
        for v in variant_names:
            rec = cells.get(f"{sc}__{v}")
            status = rec["status"] if rec else "missing"
            row.append(mark.get(status, status))
            if rec and status != "ok":
                why = (status, _reason(str(rec.get("note", ""))))
                by_reason.setdefault(why, []).append(f"`{sc}` × `{v}`")
        lines.append(f"| {sc} | " + " | ".join(row) + " |")
    notes = [
        f"- {mark.get(status, status)}, {len(where)} cells: {_md_escape(why)} ({', '.join(where)})"
        for (status, why), where in by_reason.items()
    ]
    return "\n".join(lines + ([""] + notes if notes else []))


def provenance(meta: dict[str, Any]) -> str:
    """Markdown bullet lines: code version, run times, machine and packages of ``meta.json``."""
    code = meta.get("code", {})
    commit = code.get("git_commit") or "n/a"
    dirty = " (with uncommitted changes)" if code.get("git_dirty") else ""
    if code.get("sources"):
        dirty += f", sources `{code['sources']}`"
    mach = meta.get("machine", {})
    pk = meta.get("packages", {})
    pkgs = ", ".join(f"{k} {v}" for k, v in pk.items())
    return (
        f"- code: dmpbench {code.get('package_version', '?')}, git commit `{commit}`{dirty}\n"
        f"- run: {meta.get('started', '?')} → {meta.get('finished', '?')}\n"
        f"- machine: {mach.get('platform', '?')}, {mach.get('cpu_count', '?')} CPUs\n"
        f"- packages: {pkgs}"
    )


def _variant_list(meta: dict[str, Any]) -> str:
    """```name` (label)`` per variant of the run (the peers' labels name library and version)."""
    out = []
    for name, info in meta.get("variants", {}).items():
        label = info.get("label", "") if isinstance(info, dict) else ""
        out.append(f"`{name}` ({_md_escape(label)})" if label and label != name else f"`{name}`")
    return ", ".join(out)


def _figure_section(figs: Iterable[FigureResult], out: Path) -> str:
    parts = []
    for f in figs:
        rel = f.path.relative_to(out).as_posix()
        parts.append(f"### {f.title}\n\n{f.reading}\n\n![{f.title}]({rel})\n")
    return "\n".join(parts) if parts else "_No figure scenarios in this run._\n"


def _tables_section(paths: Iterable[Path], out: Path) -> str:
    """Inline links to the Markdown tables (CSV and LaTeX versions sit alongside)."""
    links = []
    for p in map(Path, paths):
        if p.suffix != ".md":
            continue
        try:
            rel = p.resolve().relative_to(out.resolve()).as_posix()
        except ValueError:
            rel = p.as_posix()
        links.append(f"[{p.stem}]({rel})")
    if not links:
        return "_No tables._"
    return (
        "One table per metric (Markdown; LaTeX, ready to `\\input`, alongside; the values "
        "themselves in [results.csv](results.csv)): " + ", ".join(links) + "."
    )


class IncompleteRunError(ValueError):
    """The run's last sweep did not finish: the directory shows the run before it, in part."""


def validate_run(checked: CheckedRun) -> list[str]:
    """What a run that passed :func:`dmpbench.engine.integrity.check_run` lacks.

    The check refuses every file that contradicts the cells (damage: a cut
    or edited ``results.csv``, an edited record, a missing trajectory); what
    is left is a run whose last sweep did not finish (killed, stopped or
    failed: the files show the directory as it left it) and the cells that
    sweep already rewrote (their rows are left out).

    Returns
    -------
    list of str
        One line per problem (empty: the run is complete).
    """
    problems = []
    runs, _ = history.read_history(checked.meta)
    last = history.unfinished(runs)
    if last is not None:
        problems.append(
            f"{history.describe_unfinished(last)} (this shows the directory as the sweep left it)"
        )
    problems += list(checked.incomplete.values())
    return problems


def _missing_section(problems: list[str]) -> str:
    if not problems:
        return ""
    lines = "\n".join(f"- {_md_escape(p)}" for p in problems)
    return (
        "## Missing\n\n"
        "This run is incomplete (reported with `--allow-missing`); its tables and figures "
        f"lack what is listed here:\n\n{lines}\n\n"
    )


def build_report(run_dir: str | Path, out_dir: str | Path, allow_missing: bool = False) -> Path:
    """Write the report of results directory ``run_dir`` into ``out_dir``.

    Parameters
    ----------
    run_dir : path
        Output of ``dmpbench run`` / :func:`dmpbench.engine.sweep.run_sweep`.
    out_dir : path
        Report directory (created).  Generated files left in its ``tables/``
        and ``figures/`` by an earlier build are deleted first
        (:func:`clear_generated`), so no stale table or figure survives.

    Returns
    -------
    pathlib.Path
        The ``index.md`` written.

    allow_missing : bool
        Report an incomplete run (:func:`validate_run`), listing what is
        missing in a "Missing" section of ``index.md``, instead of failing.

    Raises
    ------
    FileNotFoundError
        If ``run_dir`` lacks ``results.csv`` or ``meta.json``.
    dmpbench.engine.integrity.DamagedRunError
        If a file of ``run_dir`` contradicts its cells
        (:func:`~dmpbench.engine.integrity.check_run`: a cut or edited
        ``results.csv``, an edited cell record or ``meta.json``, a missing or
        altered trajectory), whatever ``allow_missing`` is.
    IncompleteRunError
        If the run's last sweep did not finish and not ``allow_missing``
        (both are ``ValueError``).
    """
    from .metric_tables import write_tables
    from .verdict import legend, variant_labels, verdict_markdown

    run = Path(run_dir)
    out = Path(out_dir)
    entries, _ = history.read_history(store.read_json(run / META_FILE))
    last = history.unfinished(entries)
    if last is not None and not (run / RESULTS_FILE).is_file():
        why = history.describe_unfinished(last)
        raise IncompleteRunError(f"{run} has no results.csv yet: {why}")
    checked = check_run(run)  # DamagedRunError naming the file: never reported
    df, meta = checked.results, checked.meta
    data = open_run(run)
    problems = validate_run(checked)
    if problems and not allow_missing:
        shown = "; ".join(problems[:5]) + (
            f"; and {len(problems) - 5} more" if len(problems) > 5 else ""
        )
        raise IncompleteRunError(
            f"{run} is incomplete: {shown} "
            "(rerun the sweep with --resume, or report what is there with --allow-missing)"
        )
    out.mkdir(parents=True, exist_ok=True)
    clear_generated(out)
    _copy(run / RESULTS_FILE, out / RESULTS_FILE)
    _copy(run / META_FILE, out / META_FILE)
    figs = write_figures(data, out / FIGURES_DIR)
    labels = variant_labels(meta)
    tables = write_tables(df, out / TABLES_DIR, labels)
    n_cells = len(meta.get("cells", {}))
    n_ok = sum(1 for c in meta.get("cells", {}).values() if c["status"] == "ok")
    n_nan = int(df["value"].isna().sum())
    n_rows = len(df)
    index = f"""# dmpbench report

{legend()}

{verdict_markdown(df, labels)}
{_missing_section(problems)}## Figures

{_figure_section(figs, out)}
## Tables

{_tables_section(tables, out)}

## Cells

Scenarios: {", ".join(f"`{s}`" for s in meta.get("scenarios", {}))}.
Variants: {_variant_list(meta)}.
{n_ok} of {n_cells} cells ran; {n_rows} metric rows, {n_nan} of them NaN (not applicable, with
the reason in the `note` column of [results.csv](results.csv)).

{_status_table(meta)}

This directory is generated; do not edit it by hand.  The copies committed in the
repository's `results/<suite>/` are regenerated by `dmpbench reproduce --suite <suite>`
(`make reproduce` for the paper suite); `tests/test_report.py` re-runs the paper
suite and checks that the committed numbers still match (timing metrics excluded).

## Provenance

{provenance(meta)}

Files: [results.csv](results.csv) (tidy `scenario,variant,metric,value,note`),
[meta.json](meta.json) (code version, packages, machine, scenario definitions,
per-cell parameters).
"""
    index_path = out / INDEX
    index_path.write_text(index)
    return index_path


def compare_results(
    a: pd.DataFrame, b: pd.DataFrame, rtol: float = 1e-6, atol: float = 1e-12
) -> list[str]:
    """Differences between two results tables on deterministic metrics.

    Returns
    -------
    list of str
        One line per row present in only one table, or whose values differ by
        more than ``atol + rtol·|b|`` (NaN equals NaN).  Timing metrics are skipped.
    """
    key = ["scenario", "variant", "metric"]
    va = a[~a["metric"].map(is_timing_metric)].set_index(key)["value"]
    vb = b[~b["metric"].map(is_timing_metric)].set_index(key)["value"]
    diffs = [f"only in first: {k}" for k in va.index.difference(vb.index)]
    diffs += [f"only in second: {k}" for k in vb.index.difference(va.index)]
    for k in va.index.intersection(vb.index):
        x, y = float(va[k]), float(vb[k])
        if math.isnan(x) and math.isnan(y):
            continue
        if math.isnan(x) != math.isnan(y) or abs(x - y) > atol + rtol * abs(y):
            diffs.append(f"{k}: {x!r} != {y!r}")
    return diffs
