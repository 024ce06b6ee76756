"""Shared building blocks: canonical system (eq. 5), Gaussian kernels, RLS (eqs. 12-15)."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants.core.canonical import CanonicalSystem, LinearPhase
from dmpbench.variants.core.gmp import acceleration_prior
from dmpbench.variants.core.kernels import GaussianBasis
from dmpbench.variants.core.rls import (
    batch_solution,
    replace_values,
    rls_update,
    rls_update_satisfied,
)
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp


# ----------------------------------------------------------------- canonical
def test_canonical_phase_is_linear_until_one() -> None:
    cs = CanonicalSystem()
    cs.reset(6.0)
    for k in range(1, 1500):
        cs.step(0.004)
        assert cs.s == pytest.approx(k * 0.004 / 6.0, rel=1e-12, abs=1e-15)
        assert cs.sddot == 0.0


def test_canonical_tail_matches_numerical_integration() -> None:
    """Closed form vs. a tight RK45 integration of eq. (5) across s = 1."""
    T, dt = 3.0, 0.005
    cs = CanonicalSystem()
    cs.reset(T)
    ts, ss = [0.0], [0.0]
    for k in range(1, 800):
        cs.step(dt)
        ts.append(k * dt)
        ss.append(cs.s)

    def law(_t: float, x: np.ndarray) -> list[float]:
        s, v = x
        acc = 30.0 * (1 / T - v) if s < 1 else -100.0 * v - 2000.0 * (s - 1)
        return [v, acc]

    sol = solve_ivp(
        law, (0, ts[-1]), [0.0, 1 / T], t_eval=ts, rtol=1e-11, atol=1e-13, max_step=1e-3
    )
    np.testing.assert_allclose(ss, sol.y[0], atol=2e-6)
    # docs/method.md §5.2: overshoot about 0.0076 sdot, s_max ≈ 1.0025 for T ≈ 3 s.
    assert max(ss) == pytest.approx(1.0025, abs=2e-4)
    assert abs(ss[-1] - 1.0) < 1e-6


def test_canonical_overshoot_for_six_seconds() -> None:
    cs = CanonicalSystem()
    cs.reset(6.0)
    smax = 0.0
    for _ in range(3000):
        cs.step(0.004)
        smax = max(smax, cs.s)
    assert smax == pytest.approx(1.0013, abs=1e-4)


def test_canonical_reverse_runs_to_zero() -> None:
    cs = CanonicalSystem()
    cs.reset(2.0, s0=1.0, reverse=True)
    for _ in range(600):
        cs.step(0.005)
    assert abs(cs.s) < 1e-4 and abs(cs.sdot) < 1e-3


def test_canonical_rejects_bad_gains() -> None:
    with pytest.raises(ValueError, match="d1 must be > 0"):
        CanonicalSystem(d1=0.0)


def test_linear_phase() -> None:
    ph = LinearPhase()
    ph.reset(5.0)
    for _ in range(10):
        ph.step(0.5)
    assert ph.s == pytest.approx(1.0) and ph.sdot == pytest.approx(0.2) and ph.sddot == 0.0


# -------------------------------------------------------------------- kernels
@settings(max_examples=50, deadline=None)
@given(st.floats(-0.5, 1.5), st.integers(5, 40), st.floats(0.8, 2.0))
def test_gaussian_partition_of_unity_and_derivatives(s: float, n: int, width: float) -> None:
    b = GaussianBasis(n, width)
    phi, d1, d2 = b.derivatives(s)
    assert phi.sum() == pytest.approx(1.0, abs=1e-12)
    assert abs(d1.sum()) < 1e-8 * max(1.0, np.abs(d1).max())
    assert abs(d2.sum()) < 1e-8 * max(1.0, np.abs(d2).max())
    h = 1e-5
    fd1 = (b.values(s + h) - b.values(s - h)) / (2 * h)
    np.testing.assert_allclose(d1, fd1, atol=1e-5 * max(1.0, np.abs(d1).max()))
    fd2 = (b.derivatives(s + h)[1] - b.derivatives(s - h)[1]) / (2 * h)
    np.testing.assert_allclose(d2, fd2, atol=1e-4 * max(1.0, np.abs(d2).max()))
    scale = max(1.0, np.abs(d2).max())
    np.testing.assert_allclose(b.stacked(s), np.vstack([phi, d1, d2]), atol=1e-7 * scale)


def test_gaussian_width_matches_spec() -> None:
    assert GaussianBasis(25, 1.5).h == pytest.approx(256.0)
    b = GaussianBasis(25, 1.5)
    assert b.s_min == pytest.approx(-1.66, abs=0.01) and b.s_max == pytest.approx(2.66, abs=0.01)


def test_gaussian_outside_valid_range_is_unit_vector() -> None:
    b = GaussianBasis(10, 1.5, truncate=1e-8)
    phi, d1, d2 = b.derivatives(np.array([-3.0, 4.0]))
    np.testing.assert_array_equal(phi[0], np.eye(10)[0])
    np.testing.assert_array_equal(phi[1], np.eye(10)[-1])
    assert not d1.any() and not d2.any()


def test_truncated_kernels_are_zero_below_threshold() -> None:
    b = GaussianBasis(30, 1.5, truncate=1e-8)
    phi = b.values(0.5)
    assert (phi == 0).sum() > 10 and phi.sum() == pytest.approx(1.0)


def test_prior_is_symmetric_positive_definite() -> None:
    P0 = acceleration_prior(GaussianBasis(25, 1.5), "acceleration", 101, 0.1)
    np.testing.assert_allclose(P0, P0.T)
    assert np.linalg.eigvalsh(P0).min() > 0
    with pytest.raises(ValueError, match="unknown DMP\\+\\+ metric 'jerk'"):
        acceleration_prior(GaussianBasis(25, 1.5), "jerk", 101, 0.1)


# ------------------------------------------------------------------------ RLS
def _random_problem(rng: np.random.Generator, N: int = 12, n: int = 2):
    A = rng.normal(size=(N, N))
    P0 = np.linalg.inv(A @ A.T + np.eye(N))
    W0 = rng.normal(size=(N, n))
    return W0, P0


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 4), st.integers(1, 4))
def test_rls_batches_equal_one_batch(seed: int, m1: int, m2: int) -> None:
    """Theorem 2: sequential batches give the one-shot solution."""
    rng = np.random.default_rng(seed)
    W0, P0 = _random_problem(rng)
    H = rng.normal(size=(12, m1 + m2))
    Z = rng.normal(size=(m1 + m2, 2))
    r = rng.uniform(1e-3, 1.0, size=m1 + m2)
    W, P = W0.copy(), P0.copy()
    rls_update(W, P, H[:, :m1], Z[:m1], r[:m1])
    rls_update(W, P, H[:, m1:], Z[m1:], r[m1:])
    np.testing.assert_allclose(W, batch_solution(W0, P0, H, Z, r), rtol=1e-9, atol=1e-9)
    # P^-1 = P0^-1 + H R^-1 H^T (eq. (37))
    np.testing.assert_allclose(
        np.linalg.inv(P), np.linalg.inv(P0) + H @ np.diag(1 / r) @ H.T, rtol=1e-7, atol=1e-7
    )


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_rls_removal_undoes_addition(seed: int) -> None:
    """Theorem 5: adding then removing with -eps restores W and P."""
    rng = np.random.default_rng(seed)
    W0, P0 = _random_problem(rng)
    H, Z, r = rng.normal(size=(12, 3)), rng.normal(size=(3, 2)), rng.uniform(0.01, 1.0, 3)
    W, P = W0.copy(), P0.copy()
    rls_update(W, P, H, Z, r)
    rls_update(W, P, H, Z, -r)
    np.testing.assert_allclose(W, W0, atol=1e-9)
    np.testing.assert_allclose(P, P0, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_replace_values_equals_downdate_then_update(seed: int) -> None:
    rng = np.random.default_rng(seed)
    W0, P0 = _random_problem(rng)
    h, z, dz, r = rng.normal(size=12), rng.normal(size=2), rng.normal(size=2), 0.05
    W1, P1 = W0.copy(), P0.copy()
    rls_update(W1, P1, h[:, None], z[None], np.array([r]))
    W2, P2 = W1.copy(), P1.copy()
    rls_update(W1, P1, h[:, None], z[None], np.array([-r]))
    rls_update(W1, P1, h[:, None], (z + dz)[None], np.array([r]))
    replace_values(W2, P2, h, dz, r)
    np.testing.assert_allclose(W2, W1, atol=1e-9)
    np.testing.assert_allclose(P2, P1, atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_satisfied_constraints_change_only_p(seed: int) -> None:
    """Eq. (14a) with zero residual: W stays, P shrinks exactly as in the full update."""
    rng = np.random.default_rng(seed)
    W0, P0 = _random_problem(rng)
    H, r = rng.normal(size=(12, 3)), rng.uniform(1e-3, 1.0, 3)
    W1, P1 = W0.copy(), P0.copy()
    rls_update(W1, P1, H, H.T @ W0, r)
    P2 = P0.copy()
    rls_update_satisfied(P2, H, r)
    np.testing.assert_allclose(W1, W0, atol=1e-12)
    np.testing.assert_allclose(P2, P1, atol=1e-12)
