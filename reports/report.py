"""Assemble a report directory from a results directory.

``build_report(run_dir, out_dir)`` writes::

    out_dir/index.md          the verdict (reports.verdict), figures with one line of
                              reading each, links to the tables, cells, provenance
    out_dir/results.csv       the run's tidy results without the timing metrics' rows
    out_dir/meta.json         the run's provenance (code, packages, scenarios, cells)
                              without what describes the run itself
    out_dir/timings/...       what changes on every run (reports.volatile): timing rows,
                              run times, machine, git commit, history; not committed
    out_dir/tables/...        reports.metric_tables.write_tables output (Markdown, LaTeX)
    out_dir/figures/*.png     reports.figures (the paper's Figs. 1-4 and 6, pose figures,
                              one figure of every variant per paper scenario group)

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
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from ..engine import history, store
from ..engine.integrity import CheckedRun, check_run
from ..engine.results import open_run
from ..engine.store import META_FILE, RESULTS_FILE
from ..metrics.registry import is_timing
from .figures import FigureResult, comparison_tasks, figure_tasks, flatten
from .figures.parallel import draw_all
from .verdict import generic_reason
from .volatile import TABLES_DIR as VOLATILE_TABLES
from .volatile import VOLATILE_DIR, describe_volatile, split_results, write_report_files

INDEX = "index.md"
TABLES_DIR = "tables"
FIGURES_DIR = "figures"
#: File patterns the report generates (and so deletes before writing), per subdirectory.
GENERATED: dict[str, tuple[str, ...]] = {
    TABLES_DIR: ("*.csv", "*.md", "*.tex"),  # .csv: written by earlier versions
    FIGURES_DIR: ("*.png",),
    VOLATILE_DIR: ("*.csv", "*.json"),
    f"{VOLATILE_DIR}/{VOLATILE_TABLES}": ("*.csv", "*.md", "*.tex"),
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


def clear_generated(out_dir: str | Path) -> list[Path]:
    """Delete the files a previous report wrote into ``out_dir/tables``, ``figures``, ``timings``.

    Only files matching :data:`GENERATED` directly inside those
    directories are removed; other subdirectories and files stay.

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
                why = (status, generic_reason(str(rec.get("note", ""))))
                by_reason.setdefault(why, []).append(f"`{sc}` × `{v}`")
        lines.append(f"| {sc} | " + " | ".join(row) + " |")
    notes = [
        f"- {mark.get(status, status)}, {len(where)} cells: {_md_escape(why)} ({', '.join(where)})"
        for (status, why), where in by_reason.items()
    ]
    return "\n".join(lines + ([""] + notes if notes else []))


#: What each state of a missing value means, for the report's count of them.
_STATE_WORDS = {
    store.NOT_APPLICABLE: "does not apply",
    store.NOT_REACHED: "the motion never got there",
    store.FAILED: "the cell failed",
    store.TIMED_OUT: "the cell ran out of time",
    store.UNDEFINED: "NaN without a reason",
}


def _missing_counts(df: pd.DataFrame) -> str:
    """``"N of them missing: a n/a (do not apply), b not reached (...)"`` of a results frame."""
    states = df["state"] if "state" in df.columns else df["value"].isna().map({True: "n/a"})
    counts = states[df["value"].isna()].value_counts()
    if counts.empty:
        return "none of them missing"
    parts = [
        f"{int(counts[s])} `{s}` ({_STATE_WORDS[s]})"
        for s in store.MISSING_STATES
        if s in counts.index
    ]
    return (
        f"{int(counts.sum())} of them missing: "
        + ", ".join(parts)
        + ", each with its reason in the `note` column of [results.csv](results.csv)"
    )


def provenance(meta: dict[str, Any]) -> str:
    """Markdown bullet lines: code version and packages of ``meta.json``.

    Only what identifies the computation (the code state id, the packages):
    the run's times, machine and git commit change on every run and are in
    the report's ``timings/run.json`` (:mod:`dmpbench.reports.volatile`).
    """
    code = meta.get("code", {})
    sources = f", code state `{code['sources']}`" if code.get("sources") else ""
    pk = meta.get("packages", {})
    pkgs = ", ".join(f"{k} {v}" for k, v in pk.items())
    return f"- code: dmpbench {code.get('package_version', '?')}{sources}\n- packages: {pkgs}"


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


def _comparison_section(figs: Sequence[FigureResult], out: Path) -> str:
    """Links to the comparison figures (every variant per scenario group), one reading each."""
    if not figs:
        return ""
    links = "\n".join(
        f"- [{f.title}]({f.path.relative_to(out).as_posix()}): {f.reading}" for f in figs
    )
    return (
        "## Every variant, per scenario group\n\n"
        "One figure per group above, drawing every variant whose cell there ran, under its "
        "label: the path, then the velocity and acceleration from the executed positions "
        "(norms beyond 1-D), the demo dash-dot at the commanded duration.  Each panel spans "
        "the demo's scale; a variant that leaves it is cut at the edge and named in the panel "
        f"(docs/run-directory.md §5).\n\n{links}\n\n"
    )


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


def build_report(
    run_dir: str | Path,
    out_dir: str | Path,
    allow_missing: bool = False,
    figure_variants: Sequence[str] | None = None,
) -> Path:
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
    figure_variants : sequence of str, optional
        ``--figure-variants``: the variants the figures draw instead of their
        built-in lists, or ``+name`` to add one
        (:func:`dmpbench.reports.figures.write_figures`).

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
    if out.resolve() == run.resolve():
        raise ValueError(
            f"{out} is the run directory itself; write the report into another one "
            "(e.g. --out RUN/report)"
        )
    out.mkdir(parents=True, exist_ok=True)
    clear_generated(out)
    df, timing = split_results(df)
    write_report_files(run, out, meta, timing)
    labels = variant_labels(meta)
    paper = figure_tasks(data, out / FIGURES_DIR, figure_variants)
    compare = comparison_tasks(data, out / FIGURES_DIR, figure_variants)
    # the figures in worker processes (nearly all of the time), the tables here meanwhile
    drawn, tables = draw_all(
        [*paper, *compare], meanwhile=lambda: write_tables(df, out / TABLES_DIR, labels)
    )
    figs, compared = flatten(drawn[: len(paper)]), flatten(drawn[len(paper) :])
    n_cells = len(meta.get("cells", {}))
    n_ok = sum(1 for c in meta.get("cells", {}).values() if c["status"] == "ok")
    n_rows = len(df)
    index = f"""# dmpbench report

{legend()}

{verdict_markdown(df, labels)}
{_missing_section(problems)}{_comparison_section(compared, out)}## Figures

{_figure_section(figs, out)}
## Tables

{_tables_section(tables, out)}

## Cells

Scenarios: {", ".join(f"`{s}`" for s in meta.get("scenarios", {}))}.
Variants: {_variant_list(meta)}.
{n_ok} of {n_cells} cells ran; {n_rows} metric rows, {_missing_counts(df)}.

{_status_table(meta)}

This directory is generated; do not edit it by hand.  The copies committed in the
repository's `results/<suite>/` are regenerated by `dmpbench reproduce --suite <suite>`
(`make reproduce` for the paper suite); `tests/test_report.py` re-runs the paper
suite and checks that the committed numbers still match (timing metrics excluded).
{describe_volatile()}

## Provenance

{provenance(meta)}

Files: [results.csv](results.csv) (tidy `scenario,variant,metric,value,note,state`),
[meta.json](meta.json) (code version, packages, scenario definitions,
per-cell parameters).
"""
    index_path = out / INDEX
    index_path.write_text(index)
    return index_path


def _number(value: object) -> float:
    """A value of a results frame: a number, or a value field as written (a state is NaN)."""
    return store.parse_value(value) if isinstance(value, str) else float(value)  # type: ignore[arg-type]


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
    va = a[~a["metric"].map(is_timing_metric)].set_index(key)["value"].map(_number)
    vb = b[~b["metric"].map(is_timing_metric)].set_index(key)["value"].map(_number)
    diffs = [f"only in first: {k}" for k in va.index.difference(vb.index)]
    diffs += [f"only in second: {k}" for k in vb.index.difference(va.index)]
    for k in va.index.intersection(vb.index):
        x, y = float(va[k]), float(vb[k])
        if math.isnan(x) and math.isnan(y):
            continue
        if math.isnan(x) != math.isnan(y) or abs(x - y) > atol + rtol * abs(y):
            diffs.append(f"{k}: {x!r} != {y!r}")
    return diffs
