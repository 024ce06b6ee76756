"""Write README's performance table from the instruction baseline and a wall-clock run.

Usage: ``python .ci/readme_performance.py [BENCH.json]`` — the instruction column comes from
``tests/benchmarks/instructions.json`` (``make bench-baseline``), the wall-clock column from a
pytest-benchmark JSON (``make bench`` writes ``.benchmarks/latest.json``; without one the
column keeps what README has).  ``tests/test_readme.py`` checks the instruction column against
the baseline.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BASELINE = ROOT / "tests" / "benchmarks" / "instructions.json"
START, END = "<!-- performance-table:start -->", "<!-- performance-table:end -->"

#: (row label, benchmark) in table order: 3 DoF, 30 kernels unless the label says otherwise.
ROWS = (
    (
        "DMP++ control cycle (`set_goal` + `step`, 2 via-point groups)",
        "test_bench_core.py::test_bench_dmp_pp_cycle",
    ),
    (
        "DMP++ cycle with DMP-rot's rotation `K_s`",
        "test_bench_core.py::test_bench_dmp_pp_cycle_rot",
    ),
    (
        "DMP++ event cycle (a via-point group moved, then `step`)",
        "test_bench_core.py::test_bench_dmp_pp_event_cycle",
    ),
    ("classical DMP step", "test_bench_scaling.py::test_bench_dmp_step_30"),
    ("DMP-rot step", "test_bench_scaling.py::test_bench_dmp_rot_step_30"),
    ("DMP-bio+ step", "test_bench_scaling.py::test_bench_dmp_bio_plus_step_30"),
    ("VMP step", "test_bench_scaling.py::test_bench_vmp_step_30"),
    (
        "classical DMP on a 7-D pose, step (25 kernels)",
        "test_bench_pose.py::test_bench_dmp_pose_step",
    ),
    ("DMP++ on a 7-D pose, step (25 kernels)", "test_bench_pose.py::test_bench_dmp_pp_pose_step"),
    (
        "kinematic-limits MPC cycle, DMP++ reference (1 DoF, OSQP)",
        "test_bench_limits.py::test_bench_mpc_dmp_pp_cycle",
    ),
    (
        "movement_primitives 0.9.1 `DMP.step` (Cython RK4)",
        "test_bench_peers.py::test_bench_peer_mp_dmp_step",
    ),
    ("pydmps 0.2 `DMPs_discrete.step`", "test_bench_peers.py::test_bench_peer_pydmps_step"),
)
HEADER = (
    "| per call, 3 DoF, 30 kernels | instructions | wall clock [µs] |",
    "| :--- | ---: | ---: |",
)


def _wall(path: Path | None) -> dict[str, float]:
    if path is None:
        return {}
    data = json.loads(path.read_text())
    out = {}
    for b in data["benchmarks"]:
        name = b["fullname"].replace("\\", "/").rsplit("/", 1)[-1]
        out[name] = b["stats"]["median"] * 1e6
    return out


def _old_wall(text: str) -> dict[str, str]:
    block = text[text.index(START) : text.index(END)]
    out = {}
    for label, _ in ROWS:
        m = re.search(re.escape(f"| {label} |") + r" [^|]+ \| ([^|]+) \|", block)
        if m:
            out[label] = m.group(1).strip()
    return out


def table(baseline: dict, wall: dict[str, float], old: dict[str, str]) -> str:
    lines = list(HEADER)
    for label, key in ROWS:
        n = baseline["benchmarks"][key]["instructions"]
        w = f"{wall[key]:.1f}" if key in wall else old.get(label, "")
        lines.append(f"| {label} | {n:,.0f} | {w} |")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    baseline = json.loads(BASELINE.read_text())
    text = README.read_text()
    wall = _wall(Path(argv[0]) if argv else None)
    new = table(baseline, wall, _old_wall(text) if "| :---" in text else {})
    i, j = text.index(START) + len(START), text.index(END)
    README.write_text(text[:i] + "\n" + new + "\n" + text[j:])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
