"""Timing regression gate for CI: compare a pytest-benchmark run with the committed baseline.

A development tool of this repository (``make bench-gate``, ``make bench-baseline``),
not part of the installed package: run it as ``python tests/benchmarks/gate.py``.
It needs only the standard library.

Raw timings do not survive a change of machine, or a busy one, so the gate
compares *ratios*: each benchmark's median divided by the median of the
calibration benchmark (``tests/benchmarks/test_bench_calibration.py``, a fixed
numpy workload) measured **in the same run**.  A machine twice as slow doubles
both and leaves the ratio unchanged; a change that makes one benchmark twice
as slow doubles its ratio.

For each benchmark ``b``::

    r_b     = median_b / c_b                           (same run)
    change  = r_b(current) / r_b(baseline)

``c_b`` is the *local* calibration recorded next to ``b`` by
``tests/benchmarks/conftest.py`` (the median of a few calibration workloads
timed just before and after ``b``, in ``extra_info["calibration"]``) when both
runs have it, so that load that comes and goes during a run affects ``b`` and
``c_b`` alike; otherwise it is the median of the run's calibration benchmark.

The gate fails (exit code 1) when ``change > threshold`` for any benchmark
(default :data:`DEFAULT_THRESHOLD` = 1.5, i.e. 50 % slower relative to the
machine, which is above the run-to-run noise of quick CI runs on a shared
2-core machine and well below the 2-3x slow-downs it is meant to catch).
Benchmarks missing from the baseline are reported as ``new`` (they pass:
refresh the baseline to gate them).  Benchmarks of the baseline missing from
the run are reported as ``missing`` and fail the gate, so that deleting or
renaming a benchmark cannot silently drop it from CI; ``--allow-missing``
accepts a partial run.

Given several runs of the same code (``gate([run1, run2], ...)``, or several
files on the command line), a benchmark regresses only if it does so in
**every** run: each benchmark's row is taken from the run where its change is
smallest.  ``make bench-gate`` uses this to tell a real slow-down from a noise
burst: when the first quick run fails, it measures once more and gates on both.

Usage::

    python -m pytest tests/benchmarks --benchmark-only --benchmark-min-rounds=5 \\
        --benchmark-max-time=0.05 --benchmark-json=.benchmarks/ci.json
    python tests/benchmarks/gate.py .benchmarks/ci.json
    python tests/benchmarks/gate.py .benchmarks/ci.json .benchmarks/ci-2.json   # confirm

Refresh the baseline with ``make bench-baseline`` after an intended change, on
a quiet machine: it measures three full runs and keeps, per benchmark, the one
with the median ratio (:func:`merge_runs`), so that one lucky-fast or slow
measurement does not become the reference.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

#: Largest allowed growth of a benchmark's calibrated ratio.
DEFAULT_THRESHOLD = 1.5
#: Test name of the calibration benchmark.
DEFAULT_CALIBRATION = "test_bench_calibration"
#: The committed baseline (next to this file).
DEFAULT_BASELINE = Path(__file__).resolve().with_name("baseline.json")

EXIT_OK, EXIT_REGRESSION, EXIT_USAGE = 0, 1, 2


def benchmark_key(fullname: str) -> str:
    """``file.py::test[param]`` from a pytest-benchmark ``fullname`` (directory dropped).

    The directory part depends on where pytest was started; benchmark files
    are unique by name within ``tests/benchmarks``.
    """
    path, sep, rest = fullname.partition("::")
    return f"{path.replace(chr(92), '/').rsplit('/', 1)[-1]}{sep}{rest}"


@dataclass(frozen=True)
class Measurement:
    """One benchmark of one run: its median [s] and its local calibration [s], if recorded."""

    median: float
    calibration: float | None = None


def load_medians(path: str | Path) -> dict[str, float]:
    """Median time [s] of every benchmark in a pytest-benchmark JSON file (see :func:`load_run`)."""
    return {k: m.median for k, m in load_run(path).items()}


def load_run(path: str | Path) -> dict[str, Measurement]:
    """Median and local calibration of every benchmark in a pytest-benchmark JSON file.

    Raises
    ------
    ValueError
        If the file is not a pytest-benchmark JSON or has no benchmarks.
    FileNotFoundError
        If it does not exist.
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p}: not valid JSON ({exc})") from exc
    benches = data.get("benchmarks") if isinstance(data, dict) else None
    if not isinstance(benches, list):
        raise ValueError(f"{p}: not a pytest-benchmark JSON file (no 'benchmarks' list)")
    out: dict[str, Measurement] = {}
    for b in benches:
        try:
            name = benchmark_key(b.get("fullname") or b["name"])
            median = float(b["stats"]["median"])
            cal = (b.get("extra_info") or {}).get("calibration")
            cal = None if cal is None else float(cal)
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ValueError(f"{p}: malformed benchmark entry {b!r:.80}") from exc
        for what, x in (("median", median), ("calibration", cal)):
            if x is not None and not (math.isfinite(x) and x > 0):
                raise ValueError(f"{p}: benchmark '{name}' has {what} {x!r}")
        out[name] = Measurement(median, cal)
    if not out:
        raise ValueError(f"{p}: contains no benchmarks")
    return out


def find_calibration(medians: Mapping[str, object], calibration: str, where: str) -> str:
    """The key of the calibration benchmark (by full key or test name)."""
    hits = [k for k in medians if k == calibration or k.partition("::")[2] == calibration]
    if len(hits) != 1:
        found = "none" if not hits else ", ".join(hits)
        raise ValueError(
            f"{where}: need exactly one calibration benchmark '{calibration}', found {found}"
        )
    return hits[0]


@dataclass(frozen=True)
class GateRow:
    """One benchmark in the comparison.

    Attributes
    ----------
    name : str
        Benchmark key (``file.py::test``).
    old_ratio, new_ratio : float or None
        Calibrated ratios in the baseline and the current run (None: absent).
    status : {"ok", "faster", "REGRESSION", "new", "missing"}
    calibration : {"local", "run"}
        Which calibration the ratios use (see the module docstring).
    """

    name: str
    old_ratio: float | None
    new_ratio: float | None
    status: str
    calibration: str = "run"

    @property
    def change(self) -> float | None:
        """``new_ratio / old_ratio`` (None unless both exist)."""
        if self.old_ratio is None or self.new_ratio is None:
            return None
        return self.new_ratio / self.old_ratio


@dataclass
class GateResult:
    """The outcome of :func:`compare`."""

    rows: list[GateRow]
    threshold: float
    calibration: str
    calibration_medians: tuple[float, float]  # (baseline, current) [s]
    notes: list[str] = field(default_factory=list)
    allow_missing: bool = False

    @property
    def regressions(self) -> list[GateRow]:
        """Rows whose ratio grew beyond the threshold."""
        return [r for r in self.rows if r.status == "REGRESSION"]

    @property
    def missing(self) -> list[GateRow]:
        """Benchmarks of the baseline that this run did not measure."""
        return [r for r in self.rows if r.status == "missing"]

    @property
    def passed(self) -> bool:
        """True when no benchmark regressed and none is missing (unless allowed)."""
        return not self.regressions and (self.allow_missing or not self.missing)

    def format(self) -> str:
        """The table (old ratio, new ratio, change, status per benchmark) and the verdict."""
        old_c, new_c = self.calibration_medians
        lines = [
            f"calibration '{self.calibration}': baseline {old_c * 1e3:.3f} ms, "
            f"this run {new_c * 1e3:.3f} ms (machine factor {new_c / old_c:.2f})",
            f"ratio = median / calibration (local: timed next to the benchmark; run: the "
            f"calibration benchmark); fail if change > {self.threshold:g}x",
            "",
        ]
        width = max([len(r.name) for r in self.rows] + [9])
        lines.append(f"{'benchmark':<{width}}  {'old ratio':>10}  {'new ratio':>10}  "
                     f"{'change':>7}  {'cal.':<5}  status")  # fmt: skip

        def fmt(x: float | None) -> str:
            return "-" if x is None else f"{x:.4g}"

        for r in self.rows:
            change = "-" if r.change is None else f"{r.change:.2f}x"
            lines.append(
                f"{r.name:<{width}}  {fmt(r.old_ratio):>10}  {fmt(r.new_ratio):>10}  "
                f"{change:>7}  {r.calibration:<5}  {r.status}"
            )
        lines += self.notes
        n_bad = len(self.regressions)
        n_missing = 0 if self.allow_missing else len(self.missing)
        if n_bad or n_missing:
            why = []
            if n_bad:
                why.append(f"{n_bad} benchmark(s) slower than {self.threshold:g}x the baseline")
            if n_missing:
                why.append(f"{n_missing} benchmark(s) of the baseline missing from this run")
            lines.append(f"bench-gate: FAILED, {'; '.join(why)}")
        else:
            lines.append(
                f"bench-gate: passed ({len(self.rows)} benchmarks, threshold {self.threshold:g}x)"
            )
        return "\n".join(lines)


def _measurements(run: Mapping[str, float | Measurement]) -> dict[str, Measurement]:
    return {k: v if isinstance(v, Measurement) else Measurement(float(v)) for k, v in run.items()}


def compare(
    baseline: Mapping[str, float | Measurement],
    current: Mapping[str, float | Measurement],
    calibration: str = DEFAULT_CALIBRATION,
    threshold: float = DEFAULT_THRESHOLD,
) -> GateResult:
    """Compare calibrated ratios of ``current`` with ``baseline``.

    Parameters
    ----------
    baseline, current : mapping
        Benchmark key -> :class:`Measurement` (:func:`load_run`) or median [s].
    calibration : str
        Calibration benchmark (key or test name), present in both.
    threshold : float
        Fail when a ratio grows by more than this factor (> 1).

    Returns
    -------
    GateResult
    """
    if not (math.isfinite(threshold) and threshold > 1.0):
        raise ValueError(f"threshold must be a finite number > 1, got {threshold!r}")
    base, cur = _measurements(baseline), _measurements(current)
    kb = find_calibration(base, calibration, "baseline")
    kc = find_calibration(cur, calibration, "current run")
    cb, cc = base[kb].median, cur[kc].median
    rows: list[GateRow] = []
    for name in sorted(set(base) | set(cur)):
        if name in (kb, kc):
            continue
        mb, mc = base.get(name), cur.get(name)
        local = (
            mb is not None
            and mc is not None
            and mb.calibration is not None
            and mc.calibration is not None
        )
        old = None if mb is None else mb.median / (mb.calibration if local else cb)  # type: ignore[operator]
        new = None if mc is None else mc.median / (mc.calibration if local else cc)  # type: ignore[operator]
        if old is None:
            status = "new"
        elif new is None:
            status = "missing"
        elif new / old > threshold:
            status = "REGRESSION"
        elif new / old < 1.0 / threshold:
            status = "faster"
        else:
            status = "ok"
        rows.append(GateRow(name, old, new, status, "local" if local else "run"))
    notes = []
    if any(r.status == "new" for r in rows):
        notes.append("new: not in the baseline (refresh it with `make bench-baseline`)")
    if any(r.status == "missing" for r in rows):
        notes.append(
            "missing: in the baseline but not in this run (fails; renamed or removed on "
            "purpose: refresh the baseline; a partial run: --allow-missing)"
        )
    return GateResult(rows, threshold, kc, (cb, cc), notes)


def combine(results: Sequence[GateResult]) -> GateResult:
    """One result from several runs of the same code: a regression must show in every run.

    Each benchmark's row is the one with the smallest change among the runs
    that measured it (rows without a change, ``new``/``missing``, come from
    the first run that has the benchmark).  The calibration medians reported
    are those of the first run.

    Raises
    ------
    ValueError
        If ``results`` is empty or the results used different thresholds.
    """
    if not results:
        raise ValueError("combine needs at least one gate result")
    if len({r.threshold for r in results}) != 1:
        raise ValueError("cannot combine gate results with different thresholds")
    best: dict[str, GateRow] = {}
    for result in results:
        for row in result.rows:
            held = best.get(row.name)
            if held is None or (
                row.change is not None and (held.change is None or row.change < held.change)
            ):
                best[row.name] = row
    first = results[0]
    notes = list(dict.fromkeys(n for r in results for n in r.notes))
    if len(results) > 1:
        notes.append(
            f"{len(results)} runs: each benchmark shows its smallest change "
            "(a regression must appear in every run)"
        )
    rows = [best[k] for k in sorted(best)]
    return GateResult(
        rows,
        first.threshold,
        first.calibration,
        first.calibration_medians,
        notes,
        allow_missing=first.allow_missing,
    )


def gate(
    current: str | Path | Sequence[str | Path],
    baseline: str | Path = DEFAULT_BASELINE,
    calibration: str = DEFAULT_CALIBRATION,
    threshold: float = DEFAULT_THRESHOLD,
    allow_missing: bool = False,
) -> GateResult:
    """:func:`compare` pytest-benchmark JSON files with the baseline.

    Parameters
    ----------
    current : path or sequence of paths
        One run, or several runs of the same code (:func:`combine`).
    baseline : path
        The baseline run.
    calibration, threshold
        As in :func:`compare`.
    allow_missing : bool
        Pass although benchmarks of the baseline are missing from the run(s).
    """
    runs = [current] if isinstance(current, str | Path) else list(current)
    if not runs:
        raise ValueError("gate needs at least one current run")
    base = load_run(baseline)
    result = combine([compare(base, load_run(r), calibration, threshold) for r in runs])
    result.allow_missing = allow_missing
    return result


def merge_runs(paths: Sequence[str | Path], calibration: str = DEFAULT_CALIBRATION) -> dict:
    """A baseline from several runs: per benchmark, the entry with the median calibrated ratio.

    One run can catch a benchmark in a lucky-fast or a noisy-slow moment; a
    baseline that is too fast makes every later run look slower.  The median
    over an odd number of runs is robust to one such outlier.  The ratio used
    to rank a benchmark's entries is its median over the local calibration
    recorded next to it, or over its run's calibration benchmark when the entry
    has none; the calibration benchmark itself is ranked by its median.

    Parameters
    ----------
    paths : sequence of path
        pytest-benchmark JSON files of the same code on the same machine.
    calibration : str
        Calibration benchmark (key or test name), present in every run.

    Returns
    -------
    dict
        pytest-benchmark JSON data (the first run's metadata, the chosen
        entries), with a ``dmpbench_merged`` record of how it was made.

    Raises
    ------
    ValueError
        If ``paths`` is empty or a run is malformed or lacks the calibration benchmark.
    """
    if not paths:
        raise ValueError("merge needs at least one run")
    datas = [json.loads(Path(p).read_text()) for p in paths]
    runs = [load_run(p) for p in paths]
    cal_keys = [find_calibration(r, calibration, str(p)) for r, p in zip(runs, paths, strict=True)]
    candidates: dict[str, list[tuple[float, dict]]] = {}
    for data, run, kc in zip(datas, runs, cal_keys, strict=True):
        for entry in data["benchmarks"]:
            key = benchmark_key(entry.get("fullname") or entry["name"])
            m = run[key]
            rank = m.median if key == kc else m.median / (m.calibration or run[kc].median)
            candidates.setdefault(key, []).append((rank, entry))
    chosen = []
    for key in sorted(candidates):
        ranked = sorted(candidates[key], key=lambda c: c[0])
        chosen.append(ranked[(len(ranked) - 1) // 2][1])
    merged = {k: v for k, v in datas[0].items() if k != "benchmarks"}
    merged["benchmarks"] = chosen
    merged["dmpbench_merged"] = {
        "runs": len(paths),
        "rule": "per benchmark, the run with the median calibrated ratio",
    }
    return merged


# --------------------------------------------------------------------------- #
# command line
# --------------------------------------------------------------------------- #
def add_arguments(p: argparse.ArgumentParser) -> None:
    """Arguments of ``python tests/benchmarks/gate.py``."""
    p.add_argument(
        "current",
        type=Path,
        nargs="+",
        help="pytest-benchmark JSON of this run (several: runs of the same code; a regression "
        "must appear in every one)",
    )
    p.add_argument(
        "--baseline",
        type=Path,
        default=DEFAULT_BASELINE,
        help="committed baseline JSON (default: baseline.json next to this script)",
    )
    p.add_argument(
        "--threshold",
        type=float,
        default=DEFAULT_THRESHOLD,
        help=f"fail when a calibrated ratio grows by more than this (default {DEFAULT_THRESHOLD})",
    )
    p.add_argument(
        "--calibration",
        default=DEFAULT_CALIBRATION,
        help=f"calibration benchmark name (default {DEFAULT_CALIBRATION})",
    )
    p.add_argument(
        "--allow-missing",
        action="store_true",
        help="pass although benchmarks of the baseline are missing from the run (a partial run)",
    )
    p.add_argument(
        "--merge-into",
        type=Path,
        metavar="OUT",
        help="do not gate: write a baseline made of the given runs to OUT (per benchmark, the "
        "run with the median calibrated ratio; `make bench-baseline` uses three runs)",
    )


def run(args: argparse.Namespace) -> int:
    """Print the comparison table; return 0 (pass) or 1 (regression); or write a merged baseline."""
    if args.merge_into is not None:
        merged = merge_runs(args.current, args.calibration)
        args.merge_into.write_text(json.dumps(merged, indent=4) + "\n")
        print(f"bench-gate: wrote {args.merge_into} from {len(args.current)} run(s), "
              f"{len(merged['benchmarks'])} benchmarks")  # fmt: skip
        return EXIT_OK
    result = gate(args.current, args.baseline, args.calibration, args.threshold, args.allow_missing)
    print(result.format())
    return EXIT_OK if result.passed else EXIT_REGRESSION


def main(argv: Sequence[str] | None = None) -> int:
    """``python tests/benchmarks/gate.py``: exit 0 pass, 1 regression, 2 bad input."""
    parser = argparse.ArgumentParser(
        prog="python tests/benchmarks/gate.py", description=__doc__.splitlines()[0]
    )
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"bench-gate: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
