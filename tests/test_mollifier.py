"""Mollifier kernels of DMP-bio+ (docs/method.md §4): finite support, smooth, partition of unity."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants.core.kernels import GaussianBasis, MollifierBasis
from hypothesis import given, settings
from hypothesis import strategies as st

N = 25
BASIS = MollifierBasis(N)
DC = 1.0 / (N - 1)


def test_shapes_match_gaussian_contract() -> None:
    g = GaussianBasis(N, 1.0, normalizer_eps=1e-16)
    for s in (0.3, np.linspace(0, 1, 7), np.zeros((2, 3))):
        assert BASIS.values(s).shape == g.values(s).shape


def test_formula_at_a_point() -> None:
    """r_i = |h (s - c_i)|, h = 1/Δc, psi = exp(-1/(1 - r^2)), phi = psi/(sum psi + 1e-16)."""
    s = 0.31
    c = np.linspace(0, 1, N)
    r = np.abs((s - c) / DC)
    psi = np.where(r < 1, np.exp(-1.0 / np.maximum(1 - r**2, 1e-300)), 0.0)
    np.testing.assert_allclose(BASIS.values(s), psi / (psi.sum() + 1e-16), rtol=1e-14)


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.5, 1.5, allow_nan=False))
def test_exactly_zero_outside_support(s: float) -> None:
    phi = BASIS.values(s)
    dist = np.abs(s - BASIS.centers)
    assert np.all(phi[dist >= DC] == 0.0)
    assert np.count_nonzero(phi) <= 2  # support radius = centre spacing
    if s <= -DC or s >= 1 + DC:
        assert np.all(phi == 0.0)


@settings(max_examples=200, deadline=None)
@given(st.floats(0.0, 1.0, allow_nan=False))
def test_partition_of_unity_on_unit_interval(s: float) -> None:
    phi = BASIS.values(s)
    assert np.all(phi >= 0.0)
    assert phi.sum() == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize("i", [0, 1, 12, 24])
def test_one_kernel_active_at_its_centre(i: int) -> None:
    phi = BASIS.values(BASIS.centers[i])
    expected = np.zeros(N)
    expected[i] = 1.0
    np.testing.assert_allclose(phi, expected, atol=1e-15)


def test_smooth_inside_no_kinks() -> None:
    """Second differences Δ²φ/δ² converge like O(δ²) (C^4); a kink would diverge like 1/δ."""
    s = np.linspace(0.0, 1.0, 20001)
    peaks = []
    for delta in (5e-4, 2.5e-4, 1.25e-4):
        d2 = (BASIS.values(s + delta) - 2 * BASIS.values(s) + BASIS.values(s - delta)) / delta**2
        peaks.append(np.abs(d2).max())
    assert peaks[2] / peaks[0] == pytest.approx(1.0, abs=0.02)  # bounded second derivative
    # Richardson: the change shrinks ~4x when δ halves (second-order convergence)
    assert abs(peaks[1] - peaks[0]) > 3.0 * abs(peaks[2] - peaks[1])


def test_vectorized_equals_scalar() -> None:
    s = np.linspace(-0.1, 1.1, 37)
    np.testing.assert_array_equal(BASIS.values(s), np.vstack([BASIS.values(x) for x in s]))


def test_bad_size_raises() -> None:
    with pytest.raises(ValueError, match="n_kernels"):
        MollifierBasis(1)
