"""The compiled step of the classical family against the equations of docs/method.md §2 and §4.

The oracle below is the transformation system written out in numpy (Euler with
the old values, ``s = t/tau``, sub-steps beyond the stable step), evaluated
with the variant's own basis, gating and scaling objects.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmpbench.variants import Demo
from dmpbench.variants.classical.dmp import ForcingTermDMP
from dmpbench.variants.compiled.forcing_step import forcing_step
from dmpbench.variants.compiled.gating import gate_value
from dmpbench.variants.core.gating import (
    ExponentialGating,
    Gating,
    LinearGating,
    make_gating,
)
from dmpbench.variants.core.kernels import GaussianBasis

from dmpbench import variants

CASES = [
    ("dmp", {}),
    ("dmp", {"gating": "exponential", "n_kernels": 12}),
    ("dmp_rot", {}),
    ("dmp_bio_plus", {}),
    ("dmp_bio_plus", {"kernels": "gaussian", "gating": "exponential"}),
]


def _oracle(v: ForcingTermDMP, y0, goals: dict[int, np.ndarray], T: float, dt: float, steps: int):
    """Positions, velocities and accelerations of the rollout, from the equations in numpy."""
    K, D = v.K, v.D
    bound = v._h_max
    yd0, gd = v.yd0_, v.gd_
    goal = goals[0]

    def forcing(t):
        s = t / T
        u = float(v.gate(s))
        return (v.basis.values(s) @ v.W_) * u, u

    def acc(y, dy, f, u, g, Ks):
        a = K * (g - y) - D * T * dy
        if v.formulation == "bio":
            a += K * (f @ Ks.T) - K * (g - y0) * u
        else:
            a += f @ Ks.T
        return a / (T * T)

    Ks = v.spatial_scaling.matrix(gd - yd0, goal - y0)
    t, y, dy = 0.0, y0.copy(), np.zeros_like(y0)
    f, u = forcing(t)
    out = [(y.copy(), dy.copy(), acc(y, dy, f, u, goal, Ks))]
    for k in range(steps):
        if k + 1 in goals:
            goal = goals[k + 1]
            Ks = v.spatial_scaling.matrix(gd - yd0, goal - y0)
        n = 1 if dt <= bound else math.ceil(dt / bound)
        h = dt / n
        t_end = t + dt
        for _ in range(n):
            a = acc(y, dy, f, u, goal, Ks)
            y, dy = y + h * dy, dy + h * a
            t += h
            f, u = forcing(t)
        t = t_end
        f, u = forcing(t)
        out.append((y.copy(), dy.copy(), acc(y, dy, f, u, goal, Ks)))
    return [np.array(x) for x in zip(*out, strict=True)]


@pytest.mark.parametrize(("name", "kw"), CASES)
@pytest.mark.parametrize("dt", [0.004, 0.3])  # 0.3 s > the stable Euler step: sub-steps
def test_step_follows_the_equations(demo_3d: Demo, name: str, kw: dict, dt: float) -> None:
    v = variants.create(name, **kw).fit(demo_3d)
    y0, g = demo_3d.y0, demo_3d.goal + np.array([-0.3, 0.4, 0.1])
    T, steps = 2.0, 40
    goals = {0: g, 7: demo_3d.goal, 20: g - 0.2}
    states = [v.start(y0, g, T)]
    for k in range(steps):
        if k + 1 in goals:
            v.set_goal(goals[k + 1])
        states.append(v.step(dt))
    y, dy, ddy = _oracle(v, y0, goals, T, dt, steps)
    for got, want in zip(
        ([s.y for s in states], [s.dy for s in states], [s.ddy for s in states]),
        (y, dy, ddy),
        strict=True,
    ):
        np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-11 * np.abs(want).max())
    assert states[-1].t == pytest.approx(steps * dt, rel=1e-15)
    assert states[-1].s == states[-1].t / T


def test_a_step_does_not_compile(demo_3d: Demo) -> None:
    """``start`` makes the first call of the compiled step; steps add no signature."""
    for name, kw in CASES:
        v = variants.create(name, **kw).fit(demo_3d)
        v.start(demo_3d.y0, demo_3d.goal, 1.0)
        compiled = dict(forcing_step.overloads)
        v.set_goal(demo_3d.goal + 0.1)
        v.step(0.002)
        v.step(0.5)
        assert dict(forcing_step.overloads) == compiled


def test_states_own_their_arrays(demo_3d: Demo) -> None:
    v = variants.create("dmp").fit(demo_3d)
    a = v.start(demo_3d.y0, demo_3d.goal, 1.0)
    b = v.step(0.01)
    y_b = b.y.copy()
    a.y[:] = 0.0
    a.ddy[:] = 0.0
    c = v.step(0.01)
    np.testing.assert_array_equal(b.y, y_b)
    assert not np.shares_memory(b.y, c.y)


@pytest.mark.parametrize("s", [-0.5, 0.0, 0.3, 1.0, 1.2, 250.0])
def test_gating_is_one_compiled_formula(s: float) -> None:
    lin, exp = LinearGating(0.02), ExponentialGating(0.02)
    assert lin(s) == max(0.0, 1.0 - 0.98 * s) == gate_value(lin.kind, lin.param, s)
    assert exp(s) == pytest.approx(math.exp(math.log(0.02) * s), rel=1e-15)
    assert exp(s) == gate_value(exp.kind, exp.param, s)
    grid = np.array([[s, 0.5], [1.0, 2.0]])
    np.testing.assert_array_equal(lin(grid), np.maximum(0.0, 1.0 - 0.98 * grid))
    assert np.isnan(lin(np.nan))


def test_gating_without_a_compiled_kind_is_refused() -> None:
    class Custom(Gating):
        name = "custom"

    with pytest.raises(TypeError, match="no compiled kind"):
        make_gating(Custom())
    with pytest.raises(TypeError, match="no compiled kind"):
        variants.create("dmp", gating=Custom())
    with pytest.raises(ValueError, match="unknown gating 'cosine'"):
        variants.create("dmp", gating="cosine")


def test_basis_the_step_cannot_evaluate_is_refused() -> None:
    class Odd(ForcingTermDMP):
        def _make_basis(self):
            return object()

    with pytest.raises(TypeError, match="GaussianBasis or MollifierBasis"):
        Odd()


def test_truncated_gaussian_basis_is_not_clipped(demo_3d: Demo) -> None:
    """A truncated basis keeps ``values()``'s unit vectors outside its range (no clipping)."""

    class Truncated(ForcingTermDMP):
        def _make_basis(self):
            return GaussianBasis(self.n_kernels, self.kernel_width, 1e-16, truncate=1e-3)

    v = Truncated().fit(demo_3d)
    states = [v.start(demo_3d.y0, demo_3d.goal, 1.0)] + [v.step(0.05) for _ in range(30)]
    ddy = _oracle(v, demo_3d.y0, {0: demo_3d.goal}, 1.0, 0.05, 30)[2]
    np.testing.assert_allclose([s.ddy for s in states], ddy, rtol=1e-11, atol=1e-9)
