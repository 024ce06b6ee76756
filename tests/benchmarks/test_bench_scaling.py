"""How the cost of one control cycle grows with the kernels and the DoF.

``test_bench_dmp_pp_cycle_scaling`` is the DMP++ control cycle of
``test_bench_core.py`` (``set_goal`` then ``step``, the target moved every cycle,
two via-point groups with 5 points: demo samples [300, 400, 500] and [800, 900])
over ``n_kernels`` in :data:`KERNELS` and the DoF in :data:`DOFS`; its
``[3dof-30k]`` case is ``test_bench_dmp_pp_cycle``'s setup.  The 1- and 7-DoF demos
are made from the 3-DoF ``comp_scalings`` demo (:func:`scaling_demo`).

``test_bench_{dmp,dmp_rot,dmp_bio_plus,vmp}_step_30`` are our variants' regular
steps (the setups of ``test_bench_core.py`` and ``test_bench_comparison_variants.py``) at 3 DoF
and 30 kernels, the configuration of the peer libraries' step benchmarks
(``test_bench_peers.py``), with the same control period :data:`DT`.

``make bench-figure`` runs this file and the peers' into a JSON and draws the
scaling figure from it (``python -m dmpbench.reports.figures.scaling``).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants import Demo

from dmpbench import variants
from tests.benchmarks._moving import moved

DT = 0.002  # as test_bench_core.py
KERNELS = (10, 30, 100, 300)
DOFS = (1, 3, 7)
OBSTACLE, TARGET = [300, 400, 500], [800, 900]

#: The 7-DoF demo: the 3 columns, then scaled and shifted copies of them (column, scale, shift).
_COPIES = (
    (0, 1.0, 0.0),
    (1, 1.0, 0.0),
    (2, 1.0, 0.0),
    (0, 0.5, 0.1),
    (1, -0.7, 0.2),
    (2, 0.8, -0.3),
    (0, -0.4, 0.05),
)


@cache
def scaling_demo(n_dof: int) -> Demo:
    """The ``comp_scalings`` demo with ``n_dof`` columns (1: the first, 3: itself, 7: copies).

    The copies of :data:`_COPIES` are affine maps of a column, ``a y + b``, with the
    velocities and accelerations scaled by ``a`` (the derivatives of the copy).
    """
    base = demos.load("comp_scalings")
    if n_dof == base.n_dof:
        return base
    cols, scale, shift = (np.array(c) for c in zip(*_COPIES[:n_dof], strict=True))
    return Demo(
        base.t,
        base.y[:, cols] * scale + shift,
        base.dy[:, cols] * scale,
        base.ddy[:, cols] * scale,
        derivative=base.derivative,
    )


#: Under callgrind, the 300-kernel cycle (1.7 M instructions) is counted 5 times, not 50.
_COUNTED = {300: pytest.mark.instructions(calls=5)}


@pytest.mark.parametrize(
    "n_kernels",
    [pytest.param(k, marks=_COUNTED.get(k, ()), id=f"{k}k") for k in KERNELS],
)
@pytest.mark.parametrize("n_dof", DOFS, ids=lambda n: f"{n}dof")
def test_bench_dmp_pp_cycle_scaling(benchmark, n_dof: int, n_kernels: int) -> None:
    demo = scaling_demo(n_dof)
    v = variants.create("dmp_pp", n_kernels=n_kernels).fit(demo)
    v.start(demo.y0, demo.goal, 10.0)
    v.set_via_points("obstacle", demo.y[OBSTACLE])
    v.set_via_points("target", demo.y[TARGET])
    v.step(DT)
    goals = moved(demo.goal, 0.05)

    def cycle() -> None:
        v.set_goal(next(goals))
        v.step(DT)

    cycle()  # warm-up outside the timing: the first goal change loads the compiled code
    benchmark.extra_info.update(n_dof=n_dof, n_kernels=n_kernels)
    benchmark(cycle)
    assert v.via_point_groups == ("obstacle", "target")
    assert np.all(np.isfinite(v.state.y))


def _running_30(
    name: str, goal_offset: tuple[float, ...] = (0.0, 0.0, 0.0), duration: float = 1e6
) -> tuple[Demo, variants.Variant]:
    """``name``, 30 kernels, fitted on ``comp_scalings``, started (long ``duration``), one step."""
    demo = demos.load("comp_scalings")
    v = variants.create(name, n_kernels=30).fit(demo)
    v.start(demo.y0, demo.goal + np.asarray(goal_offset), duration)
    v.step(DT)  # warm-up outside the timing (the compiled code's first call)
    return demo, v


def test_bench_dmp_step_30(benchmark) -> None:
    _, v = _running_30("dmp")
    benchmark(v.step, DT)


def test_bench_dmp_rot_step_30(benchmark) -> None:
    _, v = _running_30("dmp_rot", (-0.5, 0.6, 0.0))
    benchmark(v.step, DT)


def test_bench_dmp_bio_plus_step_30(benchmark) -> None:
    _, v = _running_30("dmp_bio_plus", (-0.5, 0.6, 0.0))
    benchmark(v.step, DT)


def test_bench_vmp_step_30(benchmark) -> None:
    demo, v = _running_30("vmp", duration=1e4)  # the phase stays far from the via-points
    v.set_via_points("obstacle", demo.y[OBSTACLE])
    v.set_via_points("target", demo.y[TARGET])
    v.step(DT)  # the first step with the via-points
    benchmark(v.step, DT)
    assert v.via_point_groups == ("obstacle", "target")
