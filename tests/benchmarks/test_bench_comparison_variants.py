"""Benchmarks of the comparison variants: fit and one step of DMP-rot, DMP-bio+ and VMP.

3 DoF on the Fig. 2 demo (``comp_scalings``, 1012 samples).  The steps are
regular mid-motion steps (long commanded duration).  VMP's step runs with two
via-point groups active (5 points), so every step re-solves its polynomial
against the next via-point (docs/method.md §6).
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios import demos

from dmpbench import variants

DT = 0.005

#: Costly calls are counted once under callgrind (counts are deterministic), after 3 warm-ups.
ONE_CALL = pytest.mark.instructions(calls=1, warmup=3)


def _fit(name: str):
    demo = demos.load("comp_scalings")
    return demo, variants.create(name).fit(demo)


@ONE_CALL
def test_bench_dmp_rot_fit(benchmark) -> None:
    demo = demos.load("comp_scalings")
    benchmark(lambda: variants.create("dmp_rot").fit(demo))


def test_bench_dmp_rot_step(benchmark) -> None:
    demo, v = _fit("dmp_rot")
    v.start(demo.y0, demo.goal + np.array([-0.5, 0.6, 0.0]), 1e6)
    benchmark(v.step, DT)


@ONE_CALL
def test_bench_dmp_bio_plus_fit(benchmark) -> None:
    demo = demos.load("comp_scalings")
    benchmark(lambda: variants.create("dmp_bio_plus").fit(demo))


def test_bench_dmp_bio_plus_step(benchmark) -> None:
    demo, v = _fit("dmp_bio_plus")
    v.start(demo.y0, demo.goal + np.array([-0.5, 0.6, 0.0]), 1e6)
    benchmark(v.step, DT)


@ONE_CALL
def test_bench_vmp_fit(benchmark) -> None:
    demo = demos.load("comp_scalings")
    benchmark(lambda: variants.create("vmp").fit(demo))


def test_bench_vmp_step(benchmark) -> None:
    demo, v = _fit("vmp")
    v.start(demo.y0, demo.goal, 1e4)  # the phase stays far from the via-points
    v.set_via_points("obstacle", demo.y[[300, 400, 500]])
    v.set_via_points("target", demo.y[[800, 900]])
    v.step(DT)
    benchmark(v.step, DT)
    assert v.via_point_groups == ("obstacle", "target")
