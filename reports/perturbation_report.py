"""The report of the ``perturbation`` suite (docs/method-scenarios.md §9, method-metrics.md §7).

A section per demo set (the paper demos, the LASA shapes) and in it one table
per perturbation kind: a row per variant and configuration (``open``: defaults;
``closed``: the closed-loop settings), a column per perturbation metric, each
value the mean over the set's demos and goal settings (fixed and moving);
``results.csv`` holds every cell's numbers.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pandas as pd

from ..engine.results import open_run
from ..engine.store import META_FILE, RESULTS_FILE, write_json
from ..metrics.perturbation import PREFIX
from ..metrics.registry import get
from ..scenarios import perturbation as ps
from ..scenarios import scenario as sc
from .tables import to_markdown
from .volatile import split_meta

#: The perturbation kinds, in report order, with one line each.
KINDS = {
    "hold": "held 0.5 s from mid-motion, released with a 50 ms time constant",
    "push": "pushed across the motion by 10 % of the amplitude at 0.3 and 0.7 T_f",
    "lag": "first-order tracking with a 50 ms time constant",
    "noise": "measurement noise bounded by 1 mm",
}


#: The demo sets, in report order: (``extras["demo_set"]``, heading, README group label).
DEMO_SETS: tuple[tuple[str, str, str], ...] = (
    (ps.PAPER_SET, "Paper demos", f"paper demos ({', '.join(ps.DEMOS)})"),
    (ps.LASA_SET, "LASA shapes", f"LASA shapes ({', '.join(ps.LASA_SHAPES)})"),
)


def _demo_set(extras: dict[str, Any]) -> str:
    """The scenario's demo set (scenarios of before the LASA part: the paper demos)."""
    return str(extras.get("demo_set", ps.PAPER_SET))


def summary(df: pd.DataFrame, kind: str, demo_set: str | None = None) -> pd.DataFrame:
    """Mean of each perturbation metric per ``variant (configuration)`` for ``kind``.

    ``df`` is a results table (``scenario, variant, metric, value``) of the suite;
    ``demo_set`` (one of :data:`DEMO_SETS`) keeps that set's scenarios only.
    """
    extras = {name: dict(sc.get(name).extras) for name in df["scenario"].unique()}

    def chosen(name: str) -> bool:
        e = extras[name]
        return e.get("perturbation") == kind and demo_set in (None, _demo_set(e))

    rows = df[df["scenario"].map(chosen)]
    rows = rows[rows["metric"].str.startswith(PREFIX)].copy()
    rows["row"] = [
        f"{v} ({extras[s]['configuration']})"
        for s, v in zip(rows["scenario"], rows["variant"], strict=True)
    ]
    table = rows.pivot_table(index="row", columns="metric", values="value", aggfunc="mean")
    table.columns = [c.removeprefix(PREFIX) for c in table.columns]
    return table


def _set_demos(df: pd.DataFrame, demo_set: str) -> list[str]:
    """The demos of ``demo_set`` that ``df`` has cells of, in suite order."""
    seen: dict[str, None] = {}
    for name in df["scenario"].unique():
        scenario = sc.get(name)
        if _demo_set(dict(scenario.extras)) == demo_set:
            seen.setdefault(scenario.demo)
    return list(seen)


def build_perturbation_report(run_dir: str | Path, out_dir: str | Path) -> Path:
    """Write the perturbation report of ``run_dir`` into ``out_dir``; return ``index.md``.

    Raises
    ------
    FileNotFoundError
        If ``run_dir`` lacks ``results.csv`` or ``meta.json``.
    """
    run = open_run(run_dir)
    df = run.results()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if Path(run_dir).resolve() != out.resolve():
        shutil.copyfile(Path(run_dir) / RESULTS_FILE, out / RESULTS_FILE)
        stable, _ = split_meta(run.meta)  # when, where and how long it ran: not committed
        write_json(out / META_FILE, stable)
    metrics = sorted(m for m in df["metric"].unique() if m.startswith(PREFIX))
    lines = [
        "# Perturbations: recovering when the robot is not where the primitive thinks",
        "",
        "Demonstrations through a perturbed plant, each with the goal fixed and moved at "
        "0.25 T_f (docs/method-scenarios.md §9): the paper demos `vp` and `comp_scalings` "
        f"(dt = {ps.DT * 1e3:g} ms) and the LASA shapes {', '.join(ps.LASA_SHAPES)} "
        f"(demonstration 0, dt = {ps.LASA_DT * 1e3:g} ms). `open`: every variant with its "
        "defaults; `closed`: `dmp` and `pydmps_dmp` with phase stopping "
        "(a_e = 1e5 1/m^2), `dmp_pp` with its current-state constraints (the other variants "
        "ignore the measurement). Each value is the mean over a set's demos and the two goal "
        "settings; `results.csv` has every cell.",
        "",
        "| metric | unit | better | what |",
        "|---|---|---|---|",
    ]
    for m in metrics:
        spec = get(m)
        lines.append(
            f"| {m.removeprefix(PREFIX)} | {spec.units} | {spec.better} | {spec.description} |"
        )
    for demo_set, heading, _ in DEMO_SETS:
        demos = _set_demos(df, demo_set)
        if not demos:
            continue
        lines += ["", f"## {heading}: {', '.join(f'`{d}`' for d in demos)}"]
        for kind, text in KINDS.items():
            table = summary(df, kind, demo_set)
            if table.empty:
                continue
            table.index.name = "variant (configuration)"
            lines += ["", f"### {kind}: {text}", "", to_markdown(table)]
    index = out / "index.md"
    index.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return index


#: The README's rows: (perturbation kind, metric, label).
README_ROWS: tuple[tuple[str, str, str], ...] = (
    ("hold", "peak_acceleration_ratio", "hold: peak acceleration after release / unperturbed peak"),
    ("hold", "path_deviation", "hold: path deviation from the unperturbed path [m]"),
    ("push", "goal_error", "push: goal error [m]"),
    (
        "push",
        "peak_acceleration_ratio",
        "push: peak acceleration after the last push / unperturbed peak",
    ),
    ("lag", "goal_error", "lag 50 ms: goal error at T_f + 2 s [m]"),
    ("noise", "path_deviation", "noise 1 mm: path deviation [m]"),
)
#: The README's columns: (row of :func:`summary`, label).
README_COLUMNS: tuple[tuple[str, str], ...] = (
    ("dmp (open)", "`dmp` open"),
    ("dmp (closed)", "`dmp` phase stopping"),
    ("dmp_pp (open)", "`dmp_pp` open"),
    ("dmp_pp (closed)", "`dmp_pp` state constraints"),
    ("vmp (open)", "`vmp`"),
)


def readme_table(results: pd.DataFrame) -> str:
    """The README's perturbation table: :data:`README_ROWS` x :data:`README_COLUMNS` means.

    A group of rows per demo set of :data:`DEMO_SETS` that ``results`` has cells of.
    """
    from .cells import format_value
    from .tables import markdown_grid

    body = []
    for demo_set, _, label in DEMO_SETS:
        if not _set_demos(results, demo_set):
            continue
        body.append([f"*{label}*", *("" for _ in README_COLUMNS)])
        tables = {k: summary(results, k, demo_set) for k in {k for k, _, _ in README_ROWS}}
        for kind, metric, row_label in README_ROWS:
            table = tables[kind]
            cells = []
            for row, _ in README_COLUMNS:
                has = row in table.index and metric in table.columns
                value: Any = table.loc[row, metric] if has else float("nan")
                cells.append(format_value(float(value), 3))
            body.append([row_label, *cells])
    return markdown_grid(["perturbation: metric", *(c for _, c in README_COLUMNS)], body)
