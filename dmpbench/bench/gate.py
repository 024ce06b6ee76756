"""Compare a counted run with a baseline: the table, the verdict and the blame.

For every benchmark ``b`` with instructions per call ``n_b``::

    change = n_b(now) / n_b(baseline) - 1

A change of :attr:`~dmpbench.bench.config.BenchConfig.fail` or more (default +5 %, per
benchmark configurable) fails the gate; every change of
:attr:`~dmpbench.bench.config.BenchConfig.report` or more (default 1 %, up or down) is
listed.  A benchmark of the baseline missing from the run fails too (deleting or
renaming a benchmark must not drop it silently); a new one is listed and passes.
For each failure the functions whose own instructions per call grew most are printed,
from callgrind's per-function counts of both runs.

Instruction counts measure work, not time: a change that only waits (a sleep, I/O, lock
contention) or that only changes how fast the same instructions run (cache misses,
vectorization width) is invisible here; the wall-clock benchmarks report those.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .config import BenchConfig

#: Functions listed per failing benchmark.
BLAME_LIMIT = 8


@dataclass(frozen=True)
class Row:
    """One benchmark's comparison.

    Attributes
    ----------
    key : str
        ``file.py::test``.
    baseline, now : float or None
        Instructions per call (None when absent from that side).
    status : str
        ``ok``, ``changed`` (|change| >= report), ``FAIL``, ``new`` or ``MISSING``.
    threshold : float
        The failing change of this benchmark.
    """

    key: str
    baseline: float | None
    now: float | None
    status: str
    threshold: float

    @property
    def change(self) -> float | None:
        if self.baseline is None or self.now is None or self.baseline <= 0:
            return None
        return self.now / self.baseline - 1.0

    @property
    def failed(self) -> bool:
        return self.status in ("FAIL", "MISSING")


def compare(
    baseline: dict[str, Any], now: dict[str, Any], cfg: BenchConfig, allow_missing: bool = False
) -> list[Row]:
    """One :class:`Row` per benchmark of either side, in name order."""
    base_b, now_b = baseline["benchmarks"], now["benchmarks"]
    rows = []
    for key in sorted(set(base_b) | set(now_b)):
        threshold = cfg.fail_threshold(key)
        a = base_b[key]["instructions"] if key in base_b else None
        b = now_b[key]["instructions"] if key in now_b else None
        if a is None:
            status = "new"
        elif b is None:
            status = "missing" if allow_missing else "MISSING"
        else:
            change = b / a - 1.0 if a > 0 else 0.0
            if change >= threshold:
                status = "FAIL"
            elif abs(change) >= cfg.report:
                status = "changed"
            else:
                status = "ok"
        rows.append(Row(key, a, b, status, threshold))
    return rows


def _fmt(n: float | None) -> str:
    return "-" if n is None else f"{n:,.0f}"


def table(rows: list[Row], cfg: BenchConfig, everything: bool = True) -> str:
    """The comparison as a Markdown table (every row, or only those not ``ok``)."""
    lines = [
        "| benchmark | baseline [instr/call] | now [instr/call] | change | |",
        "| :--- | ---: | ---: | ---: | :--- |",
    ]
    for r in rows:
        if not everything and r.status == "ok":
            continue
        ch = "" if r.change is None else f"{r.change:+.2%}"
        lines.append(f"| {r.key} | {_fmt(r.baseline)} | {_fmt(r.now)} | {ch} | {r.status} |")
    return "\n".join(lines)


def blame(key: str, baseline: dict[str, Any], now: dict[str, Any]) -> list[tuple[str, float]]:
    """The functions whose own instructions per call grew most in ``key`` (name, growth).

    A function below the recorded share on one side counts as 0 there, so a growth is a
    lower bound for functions that were not recorded in the baseline.
    """
    a = baseline["benchmarks"].get(key, {}).get("functions", {})
    b = now["benchmarks"].get(key, {}).get("functions", {})
    growth = {fn: b.get(fn, 0.0) - a.get(fn, 0.0) for fn in set(a) | set(b)}
    grown = sorted(((fn, g) for fn, g in growth.items() if g > 0), key=lambda kv: -kv[1])
    return grown[:BLAME_LIMIT]


def verdict(
    rows: list[Row], baseline: dict[str, Any], now: dict[str, Any], cfg: BenchConfig
) -> str:
    """The report printed by ``dmpbench bench gate``: table, failures with blame, summary."""
    out = [table(rows, cfg), ""]
    failed = [r for r in rows if r.failed]
    for r in failed:
        if r.status == "MISSING":
            out.append(f"MISSING {r.key}: in the baseline, not in this run (renamed or deleted?)")
            continue
        out.append(
            f"FAIL {r.key}: {_fmt(r.baseline)} -> {_fmt(r.now)} instructions per call "
            f"({r.change:+.2%}, fails at {r.threshold:+.0%}); functions that grew most:"
        )
        for fn, g in blame(r.key, baseline, now):
            out.append(f"    {g:+14,.0f}  {fn}")
    changed = [r for r in rows if r.status == "changed"]
    new = [r for r in rows if r.status == "new"]
    out.append(
        f"instruction gate: {len(rows)} benchmarks, {len(failed)} failed, "
        f"{len(changed)} changed by {cfg.report:.0%} or more, {len(new)} new; "
        f"largest change {_largest(rows)}"
    )
    return "\n".join(out)


def _largest(rows: list[Row]) -> str:
    changes = [(abs(r.change), r) for r in rows if r.change is not None]
    if not changes:
        return "n/a"
    _, r = max(changes, key=lambda t: t[0])
    return f"{r.change:+.3%} ({r.key})"
