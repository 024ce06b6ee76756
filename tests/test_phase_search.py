"""The sequential phase search (docs/method.md §5.10, §6, §7): callable and compiled GMP paths."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants.core.kernels import GaussianBasis
from dmpbench.variants.core.phase_search import GMPPath, nearest_row, search_phases
from hypothesis import given, settings
from hypothesis import strategies as st


def _numpy_search(path, points, s_now, n_search, backward=False, transform=None):
    """The search as written in docs/method.md §5.10 / §6, in numpy (np.argmin of the norms)."""
    phases = np.empty(len(points))
    lo, hi = min(max(s_now, 0.0), 1.0), 1.0
    for ell in range(len(points) - 1, -1, -1) if backward else range(len(points)):
        grid = np.linspace(hi, lo, n_search) if backward else np.linspace(lo, hi, n_search)
        diff = path(grid) - points[ell]
        if transform is not None:
            diff = transform(diff)
        s = grid[int(np.argmin(np.linalg.norm(diff, axis=1)))]
        hi, lo = (s, lo) if backward else (hi, s)
        phases[ell] = s
    return phases


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 4),
    backward=st.booleans(),
    s_now=st.floats(-0.2, 1.2),
    truncate=st.sampled_from([None, 1e-3]),
)
def test_compiled_gmp_path_equals_the_numpy_search(seed, n, backward, s_now, truncate) -> None:
    rng = np.random.default_rng(seed)
    basis = GaussianBasis(9, 1.5, truncate=truncate)
    W = rng.normal(size=(9, n))
    shift, offset = rng.normal(size=n), rng.normal(size=n)
    M, T = rng.normal(size=(n, n)), rng.normal(size=(n, n))
    pts = rng.normal(size=(4, n)) * 0.5
    cases = [
        (GMPPath(basis, W), lambda g: basis.values(g) @ W, None),
        (GMPPath(basis, W, metric=T), lambda g: basis.values(g) @ W, lambda d: d @ T),
        (
            GMPPath(basis, W, shift=shift, matrix=M, offset=offset),
            lambda g: (basis.values(g) @ W - shift) @ M + offset,
            None,
        ),
    ]
    for path, fn, transform in cases:
        want = _numpy_search(fn, pts, s_now, 31, backward, transform)
        np.testing.assert_array_equal(search_phases(path, pts, s_now, 31, backward), want)
        got = search_phases(fn, pts, s_now, 31, backward, transform)
        np.testing.assert_array_equal(got, want)


def test_diagonal_map_is_the_elementwise_scaling() -> None:
    """VMP's path ``(f_p - f_p(0)) * k + y0`` as a GMPPath with ``M = diag(k)``."""
    rng = np.random.default_rng(3)
    basis = GaussianBasis(25, 1.5)
    W = rng.normal(size=(25, 3))
    f0, k, y0 = W[0], np.array([0.5, -2.0, 3.0]), rng.normal(size=3)
    pts = rng.normal(size=(3, 3))
    path = GMPPath(basis, W, shift=f0, matrix=np.diag(k), offset=y0)
    want = _numpy_search(lambda g: (basis.values(g) @ W - f0) * k + y0, pts, 0.1, 60)
    np.testing.assert_array_equal(search_phases(path, pts, 0.1, 60), want)


def test_phases_are_ordered_and_within_the_range() -> None:
    basis = GaussianBasis(12, 1.5)
    W = np.linspace(0, 1, 12)[:, None] * np.array([[1.0, 0.5]])
    pts = np.array([[0.2, 0.1], [0.2, 0.1], [0.9, 0.45]])
    for backward in (False, True):
        ph = search_phases(GMPPath(basis, W), pts, 0.3, 60, backward=backward)
        assert np.all(np.diff(ph) >= 0) and ph[0] >= 0.3 and ph[-1] <= 1.0


def test_nearest_row_takes_the_first_minimiser_and_a_nan_as_argmin() -> None:
    d = np.array([[1.0, 0.0], [0.0, 0.5], [0.5, 0.0], [3.0, 0.0]])
    assert nearest_row(d) == 1 == np.argmin(np.linalg.norm(d, axis=1))
    d[0] = [np.nan, 0.0]
    assert nearest_row(d) == 0 == np.argmin(np.linalg.norm(d, axis=1))


def test_a_transform_with_a_gmp_path_is_refused() -> None:
    basis = GaussianBasis(5)
    with pytest.raises(ValueError, match="metric, not a transform"):
        search_phases(GMPPath(basis, np.ones((5, 1))), np.ones((1, 1)), 0.0, 5, transform=abs)
