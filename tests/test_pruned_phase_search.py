"""The pruned phase search picks the phase of the full search, bit for bit, and prunes.

``nearest_phase`` (variants/compiled/via_search.py, docs/method.md §5.10.1) evaluates exactly
only the phases whose approximate distance is within twice a proven error bound of the
smallest; the full search (``gmp_nearest`` on a ``GMPPath``, every phase exact) is the
reference.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants.compiled.basis import gaussian_values
from dmpbench.variants.compiled.dmp_pp_cycle import CFG, CFG_SIZE
from dmpbench.variants.compiled.phase_distances import first_nearest
from dmpbench.variants.compiled.phase_search import linspace_into
from dmpbench.variants.compiled.via_search import (
    approximate_distances,
    approximate_sums,
    distance_error_bound,
    distance_scale,
    kernel_error,
    nearest_phase,
)
from dmpbench.variants.core.kernels import GaussianBasis
from dmpbench.variants.core.phase_search import GMPPath
from hypothesis import given, settings
from hypothesis import strategies as st


def _cfg(basis: GaussianBasis, identity: bool) -> np.ndarray:
    _, h, eps, trunc = basis.params
    cfg = np.zeros(CFG_SIZE)
    cfg[CFG.h], cfg[CFG.neps], cfg[CFG.trunc] = h, eps, trunc
    cfg[CFG.smin], cfg[CFG.smax] = basis.s_min, basis.s_max
    cfg[CFG.identity] = float(identity)
    return cfg


def _search(basis, W, KsT, identity, point, start, stop, M):
    """``(k, c, regressor)`` of nearest_phase on ``M`` phases from ``start`` to ``stop``,
    and the full search's ``k`` and ``phi`` on the same phases."""
    N, n = W.shape
    T, Y, regressor, grid = np.empty((N, M)), np.empty((2 * n + 1, M)), np.empty(N), np.empty(M)
    cfg = _cfg(basis, identity)
    clip = basis.truncate is None
    k, c = nearest_phase(
        start, stop, W, basis.params[0], cfg, KsT, clip, point, grid, T, Y, regressor
    )
    want_grid = np.empty(M)
    linspace_into(start, stop, want_grid)
    np.testing.assert_array_equal(grid, want_grid)
    path = GMPPath(basis, W, metric=None if identity else KsT)
    want = path.nearest(grid, point)
    return (k, c, regressor), (want, basis.values(grid[want : want + 1])[0])


@settings(max_examples=300, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n_kernels=st.sampled_from([2, 3, 7, 15, 30, 50, 80]),
    n_dof=st.sampled_from([1, 2, 3, 4]),
    M=st.sampled_from([3, 10, 60, 80]),
    scale=st.sampled_from([1e-6, 1.0, 1e3]),
    identity=st.booleans(),
    normalizer_eps=st.sampled_from([0.0, 1e-16]),
)
def test_the_pruned_search_picks_the_full_search_phase_and_kernels(
    seed: int,
    n_kernels: int,
    n_dof: int,
    M: int,
    scale: float,
    identity: bool,
    normalizer_eps: float,
) -> None:
    rng = np.random.default_rng(seed)
    basis = GaussianBasis(n_kernels, normalizer_eps=normalizer_eps)
    W = rng.normal(0.0, scale, (n_kernels, n_dof)).cumsum(axis=0)  # a smooth path
    KsT = np.eye(n_dof) if identity else rng.normal(0.0, 1.0, (n_dof, n_dof))
    near = W[rng.integers(n_kernels)] + rng.normal(0.0, 0.1 * scale, n_dof)
    point = near if seed % 3 else rng.normal(0.0, scale, n_dof)
    a, b = np.sort(rng.uniform(0.0, 1.0, 2))
    if seed % 7 == 0:
        a = b  # an interval of length 0: every phase the same
    start, stop = (b, a) if seed % 2 else (a, b)
    (k, _, regressor), (want, phi) = _search(basis, W, KsT, identity, point, start, stop, M)
    assert k == want
    np.testing.assert_array_equal(regressor, phi)


def test_a_constant_path_makes_every_phase_a_candidate() -> None:
    """Distances equal up to rounding: every phase is evaluated exactly, as in the full search."""
    basis = GaussianBasis(30)
    W = np.ones((30, 3))
    point = np.array([0.5, 0.1, 2.0])
    (k, c, _), (want, _) = _search(basis, W, np.eye(3), True, point, 1.0, 0.2, 60)
    assert (k, c) == (want, 60)


def test_an_interval_of_length_zero_computes_one_phase() -> None:
    """At the end of the motion (s = 1) every phase is the same: the first one is the answer."""
    basis = GaussianBasis(30)
    W = np.random.default_rng(2).normal(0.0, 1.0, (30, 3)).cumsum(axis=0)
    (k, c, regressor), (want, phi) = _search(basis, W, np.eye(3), True, W[4], 1.0, 1.0, 60)
    assert (k, c) == (want, 1) == (0, 1)
    np.testing.assert_array_equal(regressor, phi)


def test_near_ties_the_approximation_breaks_otherwise_are_decided_exactly() -> None:
    """A path symmetric about s = 0.5 and a point between two mirrored samples: their
    distances differ by rounding only, and the approximate distances often order them the
    other way.  Then both are candidates, and the exact ones decide, as in the full search."""
    basis = GaussianBasis(30)
    rng = np.random.default_rng(0)
    c = basis.centers
    disagreements = 0
    for trial in range(100):
        W = np.column_stack([(c - 0.5) ** 2, np.cos(2 * np.pi * (c - 0.5))])
        W *= rng.uniform(0.5, 2.0)
        M = 59 if trial % 2 else 61
        grid = np.linspace(1.0, 0.0, M)
        y = basis.values(grid) @ W
        m = rng.integers(0, M // 2)
        point = 0.5 * (y[m] + y[M - 1 - m]) + rng.normal(0.0, 1e-15, 2)
        (k, _, regressor), (want, phi) = _search(basis, W, np.eye(2), True, point, 1.0, 0.0, M)
        assert k == want
        np.testing.assert_array_equal(regressor, phi)
        Y, work = np.empty((5, M)), np.empty((4, M))
        assert approximate_sums(grid, c, basis.h, W, 0.0, Y, work)
        approximate_distances(Y, np.eye(2), True, point)
        disagreements += first_nearest(Y[4].copy()) != want
    assert disagreements >= 20  # the bound is what keeps these right


@pytest.mark.parametrize("scaling", ["tiny weights", "tiny metric"])
def test_distances_at_the_subnormal_range_are_searched_exactly(scaling: str) -> None:
    """Distances whose squares fall below the normal range: the relative bound does not hold
    there, so such a scale is searched in full (found by a review: the pruned search had
    picked the next phase)."""
    basis = GaussianBasis(30)
    if scaling == "tiny weights":
        W = (1e-155 + 6e-163 * np.arange(30))[:, None]
        KsT, identity, point = np.eye(1), True, np.array([float.fromhex("0x1.1297a079ec7fap-515")])
    else:
        W = (1.0 + 6e-8 * np.arange(30))[:, None]
        KsT, identity = np.array([[1e-155]]), False
        point = np.array([float.fromhex("0x1.0000181325c57p+0")])
    (k, c, regressor), (want, phi) = _search(basis, W, KsT, identity, point, 1.0, 0.0, 60)
    assert (k, c) == (want, 60)
    np.testing.assert_array_equal(regressor, phi)


def test_a_demonstration_like_path_is_decided_by_one_exact_phase() -> None:
    """On a smooth path the bound (~1e-10) is far below the distances' spread."""
    basis = GaussianBasis(30)
    s = np.linspace(0.0, 1.0, 30)
    W = np.column_stack([np.sin(3 * s), np.cos(2 * s), s**2])
    counts = []
    for target in np.linspace(0.15, 0.95, 17):
        point = np.array([np.sin(3 * target), np.cos(2 * target), target**2]) + 0.01
        (k, c, _), (want, _) = _search(basis, W, np.eye(3), True, point, 1.0, 0.1, 60)
        assert k == want
        counts.append(c)
    assert max(counts) <= 2 and counts.count(1) >= 15
    scale = distance_scale(W, np.eye(3), True, point)
    bound = distance_error_bound(scale, 30, 3, 60, basis.h)
    assert 1e-13 < bound < 1e-9


@pytest.mark.parametrize(
    "case", ["truncated basis", "narrow kernels", "phases past the centres", "NaN weight"]
)
def test_outside_the_bound_s_assumptions_the_search_is_full(case: str) -> None:
    """A truncated basis, exponents past the normal range, phases outside the centres and
    values that are not finite are searched in full, with the full search's answer."""
    rng = np.random.default_rng(5)
    n_kernels = 400 if case == "narrow kernels" else 30
    truncate = 1e-8 if case == "truncated basis" else None
    basis = GaussianBasis(n_kernels, truncate=truncate)
    W = rng.normal(0.0, 1.0, (n_kernels, 2)).cumsum(axis=0)
    if case == "NaN weight":
        W[7, 1] = np.nan
    start, stop = (1.05, 0.2) if case == "phases past the centres" else (1.0, 0.0)
    point = W[10] + 0.01
    (k, c, regressor), (want, phi) = _search(basis, W, np.eye(2), True, point, start, stop, 60)
    assert (k, c) == (want, 60)
    np.testing.assert_array_equal(regressor, phi)


@settings(max_examples=100, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n_kernels=st.sampled_from([2, 5, 30, 60, 80]),
    M=st.sampled_from([3, 60, 80]),
    width=st.sampled_from([0.5, 1.5, 4.0]),
)
def test_the_kernel_values_and_their_sums_are_within_their_error_bounds(
    seed: int, n_kernels: int, M: int, width: float
) -> None:
    """The exact kernel values and the recurrences' sums, against 80-bit references: each
    value within the relative ``e_psi`` of docs/method.md §5.10.1 (or, below the normal
    range, 2.3e-308 absolute), each sum of positive terms within ``e_psi + N u``."""
    rng = np.random.default_rng(seed)
    basis = GaussianBasis(n_kernels, width=width)
    N, u = n_kernels, 2.0**-53
    e_psi = kernel_error(N, M, basis.h)
    a, b = np.sort(rng.uniform(0.0, 1.0, 2))
    grid = np.linspace(b, a, M)
    ld = np.longdouble  # exp(-h (s - c_i)^2) of the given doubles, in 80 bits
    x = np.subtract.outer(basis.centers.astype(ld), grid.astype(ld))
    exact = np.exp(-ld(basis.h) * x * x)  # (N, M)
    psi = np.empty(N)
    for m in range(M):  # the exact search's values (the basis's recurrence)
        gaussian_values(grid[m], basis.centers, basis.h, psi)
        excess = np.abs(psi - exact[:, m]) - e_psi * exact[:, m]
        assert np.all(excess <= 2.3e-308), excess.max()
    W = np.abs(rng.normal(0.0, 1.0, (N, 3)))  # positive terms: the relative bound applies
    Y, work = np.empty((7, M)), np.empty((4, M))
    if not approximate_sums(grid, basis.centers, basis.h, W, 0.0, Y, work):
        return  # exponents beyond the range: the full search (checked above)
    sums = np.hstack([exact.T @ W.astype(ld), exact.sum(axis=0)[:, None]]).T  # (4, M)
    got = np.vstack([Y[:3], Y[6:7]])
    assert np.all(np.abs(got - sums) <= (e_psi + (N + 1) * u) * sums + 2.3e-306)
