"""MPC variants (Fig. 6 stack): fit, and time per control cycle (target: < 2 ms median)."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.scenarios import kinematic_limits as fig6

from dmpbench import variants

#: Costly calls are counted once under callgrind (counts are deterministic), after 3 warm-ups.
ONE_CALL = pytest.mark.instructions(calls=1, warmup=3)


def _running(name: str, steps: int):
    demo = demos.load("demo_data3")
    v = variants.create(name, limits=fig6.LIMITS)
    v.fit(demo)
    v.start(demo.y0, demo.goal + 0.3, demo.duration)
    v.set_via_points("via", [[y] for _, y in fig6.VIA_POINTS], [s for s, _ in fig6.VIA_POINTS])
    for _ in range(steps):
        v.step(0.002)
    return v


def test_bench_mpc_dmp_pp_cycle(benchmark):
    """One full control cycle (DMP++ update + horizon + MPC solve + plant) mid-motion."""
    v = _running("mpc_dmp_pp", 900)
    benchmark.pedantic(v.step, args=(0.002,), rounds=400, iterations=1)
    times = np.asarray(v._solve_times[-400:])
    benchmark.extra_info["osqp_solve_median_ms"] = float(np.median(times) * 1e3)
    benchmark.extra_info["osqp_solve_p99_ms"] = float(np.percentile(times, 99) * 1e3)
    assert v.info["solver_failures"] == 0


def test_bench_mpc_classical_cycle(benchmark):
    """One full control cycle with the classical-scaling reference (saturating run)."""
    v = _running("mpc_classical", 900)
    benchmark.pedantic(v.step, args=(0.002,), rounds=400, iterations=1)
    times = np.asarray(v._solve_times[-400:])
    benchmark.extra_info["osqp_solve_median_ms"] = float(np.median(times) * 1e3)
    benchmark.extra_info["osqp_solve_p99_ms"] = float(np.percentile(times, 99) * 1e3)
    assert v.info["solver_failures"] == 0


def _bench_fit(benchmark, name: str) -> None:
    demo = demos.load("demo_data3")
    benchmark(lambda: variants.create(name, limits=fig6.LIMITS).fit(demo))


@ONE_CALL
def test_bench_mpc_dmp_pp_fit(benchmark):
    _bench_fit(benchmark, "mpc_dmp_pp")


@ONE_CALL
def test_bench_mpc_classical_fit(benchmark):
    _bench_fit(benchmark, "mpc_classical")
