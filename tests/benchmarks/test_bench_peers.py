"""One step of the peer libraries' own DMPs, measured on the libraries.

Not through our adapters (``dmpbench.variants.peers``): the library's classes are
called directly, so the number is the library's cost of one step and nothing of
ours.  Both are set up as our step benchmarks at 30 kernels
(``test_bench_scaling.py``: ``test_bench_{dmp,dmp_rot,dmp_bio_plus,vmp}_step_30``)
for a like-for-like comparison: 3 DoF, 30 kernels per DoF, trained on the same demo
(``comp_scalings``, 1012 samples over 5.05 s), control period :data:`DT` as in
``test_bench_core.py``, and a long commanded duration (every benchmarked step is a
regular mid-motion one, as in ``test_bench_dmp_step``).

* ``movement_primitives.dmp.DMP.step`` (0.9.1): one RK4 step of its
  transformation system, in its Cython extension when that is built (the default
  step function, ``rk4-cython``), fed its previous output as in a control loop.
* ``pydmps.dmp_discrete.DMPs_discrete.step`` (0.2): one semi-implicit Euler step,
  in numpy with a Python loop over the DoF.

Each benchmark skips with the reason when its library is not installed
(``pip install 'dmpbench[bench]'``).  The library and its version are stored in the
benchmark's ``extra_info["library"]`` (the scaling figure labels its reference
lines with it, ``python -m dmpbench.reports.figures.scaling``).
"""

from __future__ import annotations

from importlib import metadata
from typing import Any

import numpy as np
import pytest
from dmpbench.scenarios import demos

DT = 0.002  # as test_bench_core.py
N_KERNELS = 30
#: Commanded duration [s]: long, so that every benchmarked step is a regular one.
DURATION = 1e6
INSTALL = "pip install 'dmpbench[bench]'"


def _library(module: str, distribution: str) -> tuple[Any, str]:
    """Import ``module`` or skip (with the install hint); return it and ``"library version"``."""
    mod = pytest.importorskip(
        module, reason=f"{distribution} is not installed ({INSTALL}): no peer benchmark"
    )
    return mod, f"{module.partition('.')[0]} {metadata.version(distribution)}"


def test_bench_peer_mp_dmp_step(benchmark) -> None:
    """movement_primitives ``DMP.step``: 3 DoF, ``n_weights_per_dim=30``."""
    mp_dmp, library = _library("movement_primitives.dmp", "movement-primitives")
    demo = demos.load("comp_scalings")
    T = demo.t - demo.t[0]
    dmp = mp_dmp.DMP(
        n_dims=demo.n_dof, execution_time=float(T[-1]), dt=DT, n_weights_per_dim=N_KERNELS
    )
    dmp.imitate(T, np.array(demo.y, dtype=float))
    dmp.execution_time_ = DURATION  # keeps the learned weights (the library rebuilds its phase)
    dmp.configure(t=0.0, start_y=demo.y0.copy(), goal_y=demo.goal.copy())
    dmp.reset()
    state = [demo.y0.copy(), np.zeros(demo.n_dof)]

    def step() -> None:
        state[:] = dmp.step(state[0], state[1])

    benchmark.extra_info["library"] = library
    benchmark(step)
    assert dmp.forcing_term.weights_.shape == (demo.n_dof, N_KERNELS)
    assert np.all(np.isfinite(state[0])) and dmp.t > 0.0


def test_bench_peer_pydmps_step(benchmark) -> None:
    """pydmps ``DMPs_discrete.step``: 3 DoF, ``n_bfs=30``."""
    dmp_discrete, library = _library("pydmps.dmp_discrete", "pydmps")
    demo = demos.load("comp_scalings")
    dmp = dmp_discrete.DMPs_discrete(n_dmps=demo.n_dof, n_bfs=N_KERNELS, dt=DT)
    # imitate_path takes (n_dmps, samples) and resamples it over the canonical run time
    dmp.imitate_path(y_des=np.array(demo.y.T, dtype=float))
    dmp.reset_state()
    tau = 1.0 / DURATION  # pydmps: tau scales the time step ("increase tau to execute faster")

    benchmark.extra_info["library"] = library
    benchmark(dmp.step, tau=tau)
    assert dmp.w.shape == (demo.n_dof, N_KERNELS)
    assert np.all(np.isfinite(dmp.y))
