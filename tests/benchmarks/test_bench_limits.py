"""MPC solve time per control cycle of the Fig. 6 stack (target: < 2 ms median)."""

from __future__ import annotations

import numpy as np

import variants
from scenarios import demos
from scenarios import limits as fig6


def _running(name: str, steps: int):
    demo = demos.load("demo_data3")
    v = variants.create(name, limits=fig6.LIMITS)
    v.fit(demo)
    v.start(demo.y0, demo.goal + 0.3, demo.duration)
    v.set_via_points("via", [[y] for _, y in fig6.VIA_POINTS], [s for s, _ in fig6.VIA_POINTS])
    for _ in range(steps):
        v.step(0.002)
    return v


def test_bench_mpc_cycle_dmp_pp(benchmark):
    """One full control cycle (DMP++ update + horizon + MPC solve + plant) mid-motion."""
    v = _running("mpc_dmp_pp", 900)
    benchmark.pedantic(v.step, args=(0.002,), rounds=400, iterations=1)
    times = np.asarray(v._solve_times[-400:])
    benchmark.extra_info["osqp_solve_median_ms"] = float(np.median(times) * 1e3)
    benchmark.extra_info["osqp_solve_p99_ms"] = float(np.percentile(times, 99) * 1e3)
    assert v.info["solver_failures"] == 0


def test_bench_mpc_cycle_classical(benchmark):
    """One full control cycle with the classical-scaling reference (saturating run)."""
    v = _running("mpc_classical", 900)
    benchmark.pedantic(v.step, args=(0.002,), rounds=400, iterations=1)
    times = np.asarray(v._solve_times[-400:])
    benchmark.extra_info["osqp_solve_median_ms"] = float(np.median(times) * 1e3)
    benchmark.extra_info["osqp_solve_p99_ms"] = float(np.percentile(times, 99) * 1e3)
    assert v.info["solver_failures"] == 0
