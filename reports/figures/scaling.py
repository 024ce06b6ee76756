"""The benchmark scaling figure: the DMP++ cycle over kernels and DoF, the peers' steps for scale.

Drawn from a pytest-benchmark JSON (``make bench-figure`` writes one, running
``tests/benchmarks/test_bench_scaling.py`` and ``tests/benchmarks/test_bench_peers.py``,
and then this module)::

    python -m dmpbench.reports.figures.scaling [JSON] [--out PNG]

(default ``.benchmarks/latest.json`` and :data:`DEFAULT_OUT`, relative to the current
directory).  Log-log: x is ``n_kernels``, one line per DoF of the median of
``test_bench_dmp_pp_cycle_scaling`` (one DMP++ control cycle, ``set_goal`` then
``step``, two via-point groups) in µs, and a horizontal line per peer library of
the median of its own step at 3 DoF and 30 kernels (:data:`PEER_BENCHMARKS`), when
the JSON has it.  Other benchmarks in the file are ignored.

Drawn on a :class:`matplotlib.figure.Figure` with an Agg canvas of its own (no
pyplot: matplotlib's backend is neither chosen nor switched).  The timings are those of the run
that wrote the JSON: compare them with each other, not with another machine's.

>>> data = {"benchmarks": [
...     {"name": "test_bench_dmp_pp_cycle_scaling[3dof-30k]",
...      "params": {"n_dof": 3, "n_kernels": 30}, "stats": {"median": 4.6e-05}},
...     {"name": "test_bench_peer_pydmps_step", "stats": {"median": 1.5e-05},
...      "extra_info": {"library": "pydmps 0.2"}}]}
>>> scaling_data(data).cycles
{3: [(30, 46.0)]}
>>> [(p.label, p.median_us) for p in scaling_data(data).peers]
[('pydmps 0.2 DMPs_discrete.step', 15.0)]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, NullFormatter, ScalarFormatter

from .style import FigureResult, line_style, save_figure

#: Test name of the DMP++ cycle benchmark parametrised over ``n_dof`` and ``n_kernels``.
CYCLE_BENCHMARK = "test_bench_dmp_pp_cycle_scaling"
#: The peers' step benchmarks: test name -> (variant whose line style is used, what is timed).
PEER_BENCHMARKS: dict[str, tuple[str, str]] = {
    "test_bench_peer_mp_dmp_step": ("mp_dmp", "DMP.step"),
    "test_bench_peer_pydmps_step": ("pydmps_dmp", "DMPs_discrete.step"),
}
#: Library names when a peer's row does not record ``extra_info["library"]``.
PEER_LIBRARIES = {
    "test_bench_peer_mp_dmp_step": "movement_primitives",
    "test_bench_peer_pydmps_step": "pydmps",
}
DEFAULT_JSON = Path(".benchmarks/latest.json")
DEFAULT_OUT = Path("docs/figures/bench_scaling.png")
#: Marker per DoF line (cycled).
MARKERS = ("o", "s", "^", "D", "v")


@dataclass(frozen=True)
class PeerStep:
    """One peer library's step median."""

    name: str  # the benchmark's test name
    label: str
    median_us: float
    style: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ScalingData:
    """What the figure draws from one pytest-benchmark JSON.

    Attributes
    ----------
    cycles : dict
        DoF -> ``[(n_kernels, median [µs]), ...]`` sorted by ``n_kernels``.
    peers : list of PeerStep
        The peers' step medians found (in :data:`PEER_BENCHMARKS` order).
    commit : str
        The run's commit (short id, ``+dirty``), ``""`` when the JSON does not say.
    """

    cycles: dict[int, list[tuple[int, float]]]
    peers: list[PeerStep]
    commit: str = ""


def _median_us(entry: Mapping[str, Any], name: str) -> float:
    try:
        median = float(entry["stats"]["median"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"benchmark '{name}' has no median") from exc
    if not (math.isfinite(median) and median > 0):
        raise ValueError(f"benchmark '{name}' has median {median!r}")
    return median * 1e6


def _cycle_case(entry: Mapping[str, Any], name: str) -> tuple[int, int]:
    """``(n_dof, n_kernels)`` of a cycle row, from its params (or its extra_info)."""
    for where in ("params", "extra_info"):
        info = entry.get(where) or {}
        if "n_dof" in info and "n_kernels" in info:
            return int(info["n_dof"]), int(info["n_kernels"])
    raise ValueError(f"benchmark '{name}' does not record n_dof and n_kernels")


def scaling_data(data: Mapping[str, Any]) -> ScalingData:
    """The DMP++ cycle medians per DoF and the peers' step medians of pytest-benchmark ``data``.

    Raises
    ------
    ValueError
        If ``data`` has no ``benchmarks`` list, or a row of the figure lacks its
        median or parameters.
    """
    benches = data.get("benchmarks")
    if not isinstance(benches, list):
        raise ValueError("not a pytest-benchmark JSON (no 'benchmarks' list)")
    cycles: dict[int, dict[int, float]] = {}
    peers: dict[str, PeerStep] = {}
    for entry in benches:
        name = str(entry.get("name", ""))
        test = name.partition("[")[0]
        if test == CYCLE_BENCHMARK:
            n_dof, n_kernels = _cycle_case(entry, name)
            cycles.setdefault(n_dof, {})[n_kernels] = _median_us(entry, name)
        elif test in PEER_BENCHMARKS:
            variant, what = PEER_BENCHMARKS[test]
            library = (entry.get("extra_info") or {}).get("library") or PEER_LIBRARIES[test]
            label = f"{library} {what}"
            style = line_style(variant, label=label)
            peers[test] = PeerStep(test, label, _median_us(entry, name), style)
    commit_info = data.get("commit_info") or {}
    commit = str(commit_info.get("id") or "")[:7]
    if commit and commit_info.get("dirty"):
        commit += "+dirty"
    return ScalingData(
        {n: sorted(cycles[n].items()) for n in sorted(cycles)},
        [peers[t] for t in PEER_BENCHMARKS if t in peers],
        commit,
    )


def _plain(value: float, _pos: int | None = None) -> str:
    return f"{value:g}"


def _plain_235(value: float, _pos: int | None = None) -> str:
    mantissa = value / 10 ** math.floor(math.log10(value) + 1e-9) if value > 0 else 0.0
    return f"{value:g}" if round(mantissa) in (2, 3, 5) else ""


def draw_scaling(data: ScalingData) -> Figure:
    """The log-log figure of ``data`` (one axes).

    Raises
    ------
    ValueError
        If ``data`` holds no DMP++ cycle rows.
    """
    if not data.cycles:
        raise ValueError(f"no '{CYCLE_BENCHMARK}' benchmarks to draw")
    fig = Figure(figsize=(6.4, 4.4))
    FigureCanvasAgg(fig)  # rendered with Agg whatever matplotlib's default backend
    ax = fig.add_subplot(1, 1, 1)
    kernels = sorted({k for rows in data.cycles.values() for k, _ in rows})
    for i, (n_dof, rows) in enumerate(data.cycles.items()):
        ks, us = zip(*rows, strict=True)
        ax.plot(ks, us, marker=MARKERS[i % len(MARKERS)], lw=1.6,
                label=f"DMP++ cycle, {n_dof} DoF")  # fmt: skip
    for peer in data.peers:
        st = {k: v for k, v in peer.style.items() if k in ("color", "ls", "lw")}
        ax.axhline(peer.median_us, label=f"{peer.label} (3 DoF, 30 kernels)", **st)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(kernels)
    ax.xaxis.set_major_formatter(ScalarFormatter())
    ax.xaxis.set_minor_formatter(NullFormatter())
    # plain numbers on the time axis; the 2-3-5 minor ticks labelled when it spans < 2 decades
    lo, hi = ax.get_ylim()
    ax.yaxis.set_major_formatter(FuncFormatter(_plain))
    few = math.log10(hi / lo) < 2.0
    ax.yaxis.set_minor_formatter(FuncFormatter(_plain_235) if few else NullFormatter())
    ax.set_xlabel("kernels per DoF (n_kernels)")
    ax.set_ylabel("median time per cycle / step [µs]")
    run = f", commit {data.commit}" if data.commit else ""
    ax.set_title(
        "DMP++ control cycle (set_goal + step, 2 via-point groups)\n"
        f"pytest-benchmark medians of one run{run}",
        fontsize=10,
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return fig


def _reading(data: ScalingData) -> str:
    """One line: the growth over the kernels per DoF, and the peers at 30 kernels."""
    parts = []
    for n_dof, rows in data.cycles.items():
        (k0, u0), (k1, u1) = rows[0], rows[-1]
        parts.append(f"{n_dof} DoF {u0:.3g} µs at {k0} -> {u1:.3g} µs at {k1} kernels")
    text = "DMP++ cycle: " + "; ".join(parts)
    if data.peers:
        text += "; peers' step: " + ", ".join(f"{p.label} {p.median_us:.3g} µs" for p in data.peers)
    else:
        text += "; no peer step benchmarks in the run (no reference lines)"
    return text


def figure_scaling(
    source: str | Path | Mapping[str, Any], out: str | Path = DEFAULT_OUT
) -> FigureResult:
    """Draw the scaling figure of a pytest-benchmark JSON file (or its parsed data) to ``out``.

    Raises
    ------
    ValueError
        If the JSON is not a pytest-benchmark file or has no DMP++ cycle rows.
    FileNotFoundError
        If ``source`` is a path that does not exist.
    """
    if isinstance(source, str | Path):
        try:
            raw = json.loads(Path(source).read_text())
        except json.JSONDecodeError as exc:
            raise ValueError(f"{source}: not valid JSON ({exc})") from exc
        if not isinstance(raw, dict):
            raise ValueError(f"{source}: not a pytest-benchmark JSON")
    else:
        raw = dict(source)
    data = scaling_data(raw)
    path = save_figure(draw_scaling(data), Path(out))
    return FigureResult(path, "DMP++ control cycle over kernels and DoF", _reading(data))


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m dmpbench.reports.figures.scaling [JSON] [--out PNG]``: 0 drawn, 2 bad input."""
    parser = argparse.ArgumentParser(
        prog="python -m dmpbench.reports.figures.scaling", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "json",
        nargs="?",
        type=Path,
        default=DEFAULT_JSON,
        help=f"pytest-benchmark JSON (default {DEFAULT_JSON})",
    )
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"PNG to write (default {DEFAULT_OUT})"
    )
    args = parser.parse_args(argv)
    try:
        result = figure_scaling(args.json, args.out)
    except (ValueError, OSError) as exc:
        print(f"reports.figures.scaling: error: {exc}", file=sys.stderr)
        return 2
    print(f"{result.path}: {result.reading}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
