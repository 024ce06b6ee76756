"""Calibration benchmark: a fixed numpy workload that measures the machine, not dmpbench.

The timing gate (``tests/benchmarks/gate.py``) divides every benchmark's median by
this one's, measured in the same run, so that a slower or busier machine moves
both and the ratio stays put.  The workload resembles the variants' hot loops
(docs/method.md §5.9-§5.11): per cycle, evaluate a 30-kernel normalised Gaussian basis,
a (30 x 3) weight product and one rank-3 recursive least-squares update
(``P H``, a 3 x 3 solve, the gain and the covariance downdate), with
well-conditioned data so the numbers stay bounded.  It never
changes: editing it invalidates the committed baseline (refresh it with
``make bench-baseline``).
"""

from __future__ import annotations

import numpy as np

N_KERNELS = 30
N_DOF = 3
CYCLES = 120

_C = np.linspace(0.0, 1.0, N_KERNELS)
_H = 1.0 / (1.5 / (N_KERNELS - 1)) ** 2
_RNG = np.random.default_rng(20240611)
_W0 = _RNG.standard_normal((N_KERNELS, N_DOF))
_P0 = np.eye(N_KERNELS)
_Z = _RNG.standard_normal((CYCLES, 3, N_DOF))
_R = np.diag([1e-2, 1e-2, 1e-2])
_PHASES = np.linspace(0.0, 1.0, CYCLES)


def calibration_workload() -> float:
    """Run the fixed workload once; return a checksum (finite for a sane BLAS)."""
    W, P = _W0.copy(), _P0.copy()
    acc = 0.0
    for k in range(CYCLES):
        d = _PHASES[k] - _C
        psi = np.exp(-_H * d * d)
        phi = psi / psi.sum()
        dphi = phi * (-2.0 * _H * d)
        dphi -= phi * dphi.sum()
        H = np.column_stack([phi, dphi / _H, phi[::-1]])
        PH = P @ H
        S = H.T @ PH + _R
        K = np.linalg.solve(S, PH.T).T
        W += K @ (_Z[k] - H.T @ W)
        P -= K @ PH.T
        acc += float(phi @ W[:, 0])
    return acc


def test_bench_calibration(benchmark) -> None:
    checksum = benchmark(calibration_workload)
    assert np.isfinite(checksum)
    assert checksum == calibration_workload()  # deterministic workload
