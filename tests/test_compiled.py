"""The compiled building blocks (variants/compiled/jit.py) against their equations written in numpy.

Each compiled function is the only implementation the package has; these tests keep
a plain numpy form of the same equation beside it, and check that no step of a
built-in variant compiles (or loads machine code) after ``start``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.compiled.jit import COMPILED, JIT_OPTIONS
from dmpbench.variants.core.canonical import CanonicalSystem
from dmpbench.variants.core.kernels import GaussianBasis
from dmpbench.variants.core.rls import rls_update, rls_update_satisfied
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.optimize import brentq

from dmpbench import variants
from tests._compiled_cells import PAIRS


def _gaussians_reference(b: GaussianBasis, s: np.ndarray) -> tuple[np.ndarray, ...]:
    """docs/method.md §1 in numpy's extended precision: ``psi = exp(-h (s - c)^2)``, normalised."""
    ld = np.longdouble
    c, h, s = b.centers.astype(ld), ld(b.h), s.astype(ld)
    d = s[:, None] - c
    psi = np.exp(-h * d * d)
    S = psi.sum(1, keepdims=True)
    phi = psi / S
    dpsi = -2 * h * d * psi
    ddpsi = -2 * h * (psi + d * dpsi)
    dS, ddS = dpsi.sum(1, keepdims=True), ddpsi.sum(1, keepdims=True)
    dphi = (dpsi - phi * dS) / S
    return phi, dphi, (ddpsi - 2 * dphi * dS - phi * ddS) / S


@settings(max_examples=40, deadline=None)
@given(
    n_kernels=st.integers(2, 300),
    width=st.sampled_from([1.0, 1.5, 2.5]),
    seed=st.integers(0, 2**31 - 1),
)
def test_gaussian_kernels_equal_the_direct_exponentials(n_kernels, width, seed) -> None:
    """The two-exp recurrence of basis.gaussian_values against exp(-h (s - c)^2) per kernel.

    Measured against extended precision, float64's direct form errs by up to 3e-16
    (phi), 3e-14 (phi') and 2e-12 (phi'', cancellation in its formula) relative to the
    row's largest value; the recurrence by up to 1e-14, 4e-14 and 2e-12 (rows of tiny
    values, N = 2, are measured against the size of the formula's terms).
    """
    b = GaussianBasis(n_kernels, width)
    s = np.random.default_rng(seed).uniform(b.s_min, b.s_max, 50)
    got, want = b.derivatives(s), _gaussians_reference(b, s)
    for k, tol in enumerate((1e-13, 1e-12, 1e-11)):
        # the size of the formula's terms (2h psi/S for phi''): the scale of its rounding
        scale = max(float(np.max(np.abs(want[k]))), (2.0 * b.h) ** (k / 2))
        assert np.max(np.abs(got[k] - want[k])) <= tol * scale, k


def _phase_reference(gains, T, v0, dt, n):
    """Eq. (5) with scipy: brentq for the crossing of s_f, expm for the tail."""
    d1, d2, k2 = gains
    A = np.array([[0.0, 1.0], [-k2, -d2]])
    sd_d = 1.0 / T
    s, v, out = 0.0, v0, []

    def drive(s0, v0, tau):
        e = math.exp(-d1 * tau)
        return s0 + sd_d * tau + (v0 - sd_d) * (1 - e) / d1, sd_d + (v0 - sd_d) * e

    def _crossing(tau, s0, v0):
        return drive(s0, v0, tau)[0] - 1.0

    for _ in range(n):
        if s < 1.0:
            s1, v1 = drive(s, v, dt)
            if s1 >= 1.0:
                tau = (1.0 - s) / v if v == sd_d else brentq(_crossing, 0, dt, args=(s, v))
                x = expm(A * (dt - tau)) @ np.array([0.0, drive(s, v, tau)[1]])
                s1, v1 = 1.0 + x[0], x[1]
            s, v = s1, v1
        else:
            x = expm(A * dt) @ np.array([s - 1.0, v])
            s, v = 1.0 + x[0], x[1]
        out.append((s, v))
    return np.array(out)


@pytest.mark.parametrize("gains", [(30.0, 100.0, 2000.0), (30.0, 20.0, 2000.0), (5.0, 40.0, 400.0)])
def test_phase_step_equals_expm_and_brentq(gains) -> None:
    """Closed-form tail (over-, under- and critically damped) and the Newton crossing."""
    cs = CanonicalSystem(*gains)
    cs.reset(0.7)
    cs.sdot = 1.2 / 0.7  # off the desired speed: the crossing of s_f is found by Newton
    ref = _phase_reference(gains, 0.7, 1.2 / 0.7, 0.013, 90)
    got = []
    for _ in range(90):
        cs.step(0.013)
        got.append((cs.s, cs.sdot))
    np.testing.assert_allclose(np.array(got), ref, rtol=0, atol=1e-10)


def test_rls_update_equals_the_equations_in_numpy() -> None:
    """Eqs. (12)/(14): G = P H (H^T P H + R)^-1, W += G (Z - H^T W), P -= G H^T P."""
    rng = np.random.default_rng(4)
    A = rng.normal(size=(12, 12))
    P = A @ A.T + np.eye(12)
    W = rng.normal(size=(12, 3))
    for m in (1, 3, 5):
        H, Z, r = rng.normal(size=(12, m)), rng.normal(size=(m, 3)), rng.uniform(0.1, 1.0, m)
        G = P @ H @ np.linalg.inv(H.T @ P @ H + np.diag(r))
        W_want, P_want = W + G @ (Z - H.T @ W), P - G @ H.T @ P
        W_got, P_got = W.copy(), P.copy()
        rls_update(W_got, P_got, H, Z, r)
        np.testing.assert_allclose(W_got, W_want, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(P_got, P_want, rtol=1e-10, atol=1e-12)
        assert np.array_equal(P_got, P_got.T)
        P_sat = P.copy()
        rls_update_satisfied(P_sat, H, r)
        np.testing.assert_array_equal(P_sat, P_got)


def test_singular_innovation_matrix_raises() -> None:
    P = np.zeros((4, 4))
    with pytest.raises(np.linalg.LinAlgError, match="singular innovation matrix"):
        rls_update(np.zeros((4, 1)), P, np.ones((4, 2)), np.zeros((2, 1)), np.zeros(2))


def test_compiled_with_the_cache_and_no_fastmath() -> None:
    assert JIT_OPTIONS["cache"] is True and JIT_OPTIONS["fastmath"] is False
    assert len(COMPILED) >= 10


def _signatures() -> dict[str, int]:
    return {f"{f.py_func.__module__}.{f.__name__}": len(f.signatures) for f in COMPILED}


@pytest.mark.parametrize("name", ["dmp", "dmp_rot", "dmp_bio_plus", "vmp", "dmp_pp"])
def test_no_step_compiles(name: str) -> None:
    """After ``start`` every compiled function a step needs has been loaded or compiled."""
    demo = demos.load("comp_scalings")
    v = variants.create(name).fit(demo)
    v.start(demo.y0, demo.goal, 2.0)
    before = _signatures()
    for k in range(40):
        if v.supports("online_goal") and k % 3 == 0:
            v.set_goal(demo.goal + 0.001 * k)
        if v.supports("via_points") and k in (5, 20):
            v.set_via_points("obstacle", demo.y[[300, 400, 500]] + 0.001 * k)
        v.step(0.002 if k % 7 else 0.05)  # a step beyond the stable Euler step, too
    after = _signatures()
    grew = {f: (before.get(f, 0), n) for f, n in after.items() if n != before.get(f, 0)}
    assert grew == {}, f"{name}: compiled during steps: {grew}"


def test_compile_command_loads_every_entry_point(capsys) -> None:
    """``dmpbench compile`` (make install) loads the registry module by module."""
    from dmpbench.reports.cli import main

    assert main(["compile"]) == 0
    out = capsys.readouterr().out
    assert "dmp_pp_cycle (8 signatures)" in out and "similarity (2 signatures)" in out
    assert "quaternion_rows (2 signatures)" in out and "compiled variants" in out


@pytest.mark.parametrize(("scenario", "name"), PAIRS)
def test_no_step_of_a_scenario_cell_compiles(monkeypatch, scenario: str, name: str) -> None:
    """Every built-in variant (pose and MPC too) on cells with goal and via-point events.

    The signatures are taken at the first ``step`` (after every ``start``, the inner
    variants' of a pose variant included).  With the machine code loaded from the cache
    (as after ``make install``) a function called from Python gains a signature when it is
    first called, so an entry point not warmed in ``fit``/``start`` shows here.
    """
    from dmpbench.engine.cell import run_cell
    from dmpbench.scenarios.scenario import get

    from dmpbench import variants

    before: dict[str, int] = {}
    cls = variants.get(name)  # each class calls its own copy of Variant.step
    step = cls.step

    def first_step_snapshot(self, dt):
        if not before:
            before.update(_signatures())
        return step(self, dt)

    monkeypatch.setattr(cls, "step", first_step_snapshot)
    cell = run_cell(get(scenario), name)
    assert cell.status == "ok", cell.note
    grew = {f: (before.get(f, 0), n) for f, n in _signatures().items() if n != before.get(f, 0)}
    assert grew == {}, f"{scenario} x {name}: compiled or loaded during steps: {grew}"
