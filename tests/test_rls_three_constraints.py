"""The three-constraint batch ``rls_apply3`` gives ``rls_apply``'s bits for a symmetric ``P``.

DMP++'s via-point events remove and add groups of three points with it (docs/performance.md
§4.2); ``rls_apply`` is the general batch (docs/method.md §5.5).
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants.compiled.rls import rls_apply, rls_apply3
from hypothesis import given, settings
from hypothesis import strategies as st


def _symmetric(rng: np.random.Generator, N: int) -> np.ndarray:
    A = rng.normal(0.0, 1.0, (N, N))
    P = A @ A.T / N + 1e-3 * np.eye(N)
    return np.ascontiguousarray((P + P.T) / 2)  # exactly symmetric, as every update keeps it


@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    N=st.integers(3, 40),
    n=st.integers(1, 4),
    sign=st.sampled_from([1.0, -1.0]),
)
def test_three_constraints_give_the_general_batch_bits(seed: int, N: int, n: int, sign: float):
    rng = np.random.default_rng(seed)
    P = _symmetric(rng, N)
    W = rng.normal(0.0, 1.0, (N, n))
    H = rng.random((N, 3))
    Z = rng.normal(0.0, 1.0, (3, n))
    r = sign * rng.uniform(1e-6, 1.0, 3)  # a removal is the batch with -r
    W1, P1, W2, P2 = W.copy(), P.copy(), W.copy(), P.copy()
    assert rls_apply3(W1, P1, H, Z, r) == rls_apply(W2, P2, H, Z, r)
    np.testing.assert_array_equal(W1, W2)
    np.testing.assert_array_equal(P1, P2)
    np.testing.assert_array_equal(P1, P1.T)


def test_a_singular_innovation_matrix_changes_nothing_and_gives_the_same_info() -> None:
    N = 6
    P = np.zeros((N, N))  # S = diag(r) = 0: the first pivot is zero
    W = np.ones((N, 2))
    H = np.ones((N, 3))
    args = (H, np.zeros((3, 2)), np.zeros(3))
    W1, P1, W2, P2 = W.copy(), P.copy(), W.copy(), P.copy()
    info = rls_apply3(W1, P1, *args)
    assert info == rls_apply(W2, P2, *args) == 1
    np.testing.assert_array_equal(W1, W)
    np.testing.assert_array_equal(P1, P)


def test_another_number_of_constraints_is_refused() -> None:
    with pytest.raises(ValueError, match="three constraints"):
        rls_apply3(np.zeros((4, 1)), np.eye(4), np.ones((4, 2)), np.zeros((2, 1)), np.ones(2))
