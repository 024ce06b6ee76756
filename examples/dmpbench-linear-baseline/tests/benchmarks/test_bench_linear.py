"""The plug-in's own benchmarks: one fit and one control step of the variant.

``make bench``-style wall-clock runs use pytest-benchmark's ``benchmark`` fixture
(``pytest tests/benchmarks --benchmark-only``); the CI gate counts the instructions of
the same calls under callgrind (``dmpbench bench gate``, settings in pyproject.toml's
``[tool.dmpbench.bench]``), against ``tests/benchmarks/instructions.json``.
"""

import numpy as np
from dmpbench.variants import Demo
from dmpbench_linear import LinearInterpolation

DEMO = Demo(np.linspace(0.0, 1.0, 201), np.c_[np.linspace(0.0, 1.0, 201), np.zeros(201)])


def test_bench_linear_fit(benchmark):
    benchmark(lambda: LinearInterpolation().fit(DEMO))


def test_bench_linear_step(benchmark):
    v = LinearInterpolation().fit(DEMO)
    v.start([0.0, 0.0], [1.0, 0.5], 1e6)  # long duration: every step is a regular one
    state = benchmark(v.step, 0.002)
    assert np.all(np.isfinite(state.y))
