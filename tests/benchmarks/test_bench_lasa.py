"""The cost of one LASA sweep cell, the unit of ``dmpbench reproduce --suite lasa``.

The sweep is 30 shapes x 27 scenarios x 5 variants = 4050 cells on 2 worker
processes, so its wall time is about ``4050 / 2 x`` (run + metrics) per cell
plus the driver writing the files.  ``compute_cell`` runs DMP++ (the costliest
variant per step) on a ring goal of the Sine shape and evaluates the suite's
metric list (``metrics`` in ``scenarios/data/lasa.toml``); the second benchmark
times that metric list alone and the third the 300-point curve distances it
replaces, so the choice of metrics stays visible as a number.

Sweep workers (joblib/loky) run with one BLAS thread; run these with
``OPENBLAS_NUM_THREADS=1`` to time what a worker does (measured on the 2-core
development machine: cell 22.6 ms median, metric list 6.3 ms, the 300-point
``dtw`` + ``frechet`` 113 ms).  With the default BLAS threads and other load on
the machine the in-process cell was several times slower (164 ms).
"""

from __future__ import annotations

from functools import partial

import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.engine.sweep import CellSpec, compute_cell
from dmpbench.metrics.registry import evaluate
from dmpbench.scenarios import lasa
from dmpbench.scenarios import scenario as sc

SCENARIO = "lasa_Sine_ring04"

#: Costly calls are counted once under callgrind (counts are deterministic), after 3 warm-ups.
ONE_CALL = pytest.mark.instructions(calls=1, warmup=3)


def _metrics() -> list[str]:
    return list(lasa.grid_config()["metrics"])


def test_bench_lasa_cell_dmp_pp(benchmark) -> None:
    spec = CellSpec(sc.get(SCENARIO), "dmp_pp")
    ev = partial(evaluate, names=_metrics())
    out = benchmark.pedantic(compute_cell, args=(spec, ev), rounds=5, warmup_rounds=1)
    assert out.record["status"] == "ok" and len(out.rows) > len(_metrics())


@ONE_CALL
def test_bench_lasa_metric_list(benchmark) -> None:
    cell = run_cell(sc.get(SCENARIO), "dmp_pp")
    rows = benchmark(evaluate, cell, _metrics())
    assert {r[0].split(".")[0] for r in rows} == set(_metrics())


def test_bench_lasa_fine_curve_distances(benchmark) -> None:
    cell = run_cell(sc.get(SCENARIO), "dmp_pp")
    rows = benchmark.pedantic(evaluate, args=(cell, ["dtw", "frechet"]), rounds=3)
    assert [r[0] for r in rows] == ["dtw", "frechet"]
