"""DTW, Fréchet (similaritymeasures) and swept error area with known answers (L2-L4)."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.metrics import similarity
from hypothesis import given, settings
from hypothesis import strategies as st

U = np.linspace(0.0, 1.0, 101)
LINE = np.column_stack([U, np.zeros_like(U)])


def test_identical_curves_are_at_distance_zero() -> None:
    a = np.column_stack([U, np.sin(3 * U)])
    assert similarity.dtw(a, a) == (0.0, 0.0)
    assert similarity.frechet(a, a) == 0.0
    assert similarity.swept_area(a, a) == 0.0


def test_parallel_lines() -> None:
    """Lines 0.2 apart: DTW matches along the diagonal, Fréchet = 0.2, SEA = 1 * 0.2."""
    b = LINE + [0.0, 0.2]
    total, mean = similarity.dtw(LINE, b)
    assert mean == pytest.approx(0.2)
    assert total == pytest.approx(0.2 * len(U))
    assert similarity.frechet(LINE, b) == pytest.approx(0.2)
    assert similarity.swept_area(LINE, b) == pytest.approx(0.2)


def test_dtw_ignores_timing_that_rmse_sees() -> None:
    """The same straight path traversed with u and u^2 timing."""
    a = LINE
    b = np.column_stack([U**2, np.zeros_like(U)])
    rmse = float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))
    assert rmse > 0.15
    assert similarity.dtw(a, b)[1] < 0.02
    assert similarity.frechet(a, b) < 0.02


def test_frechet_sees_a_single_excursion() -> None:
    b = LINE.copy()
    b[50, 1] = 0.5
    assert similarity.frechet(LINE, b) == pytest.approx(0.5)


@settings(max_examples=25, deadline=None)
@given(
    h=st.floats(0.01, 2.0),
    angles=st.lists(st.floats(0, 2 * np.pi), min_size=2, max_size=2),
)
def test_swept_area_of_parallel_segments_in_3d(h: float, angles: list[float]) -> None:
    """Any rotation of two parallel unit segments h apart sweeps h (triangle split in R^3)."""
    a = np.column_stack([U, np.zeros_like(U), np.zeros_like(U)])
    b = a + [0.0, h, 0.0]
    ca, sa = np.cos(angles[0]), np.sin(angles[0])
    cb, sb = np.cos(angles[1]), np.sin(angles[1])
    R = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]]) @ np.array(
        [[1, 0, 0], [0, cb, -sb], [0, sb, cb]]
    )
    assert similarity.swept_area(a @ R.T, b @ R.T) == pytest.approx(h, rel=1e-9)


def test_input_validation() -> None:
    with pytest.raises(ValueError, match="dimensions"):
        similarity.dtw(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="corresponding"):
        similarity.swept_area(np.zeros((3, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="2 dimensions"):
        similarity.swept_area(np.zeros((3, 1)), np.zeros((3, 1)))


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 40),
    m=st.integers(1, 40),
    dim=st.integers(1, 3),
    seed=st.integers(0, 2**31 - 1),
    tie=st.booleans(),
)
def test_compiled_recursions_equal_similaritymeasures_bit_for_bit(n, m, dim, seed, tie) -> None:
    """dtw/frechet compile the library's recursions: the same values, exactly (ties too)."""
    import similaritymeasures

    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(n, dim)), rng.normal(size=(m, dim))
    if tie:
        b[: min(n, m)] = a[: min(n, m)]
    total, acc = similaritymeasures.dtw(a, b)
    path = similaritymeasures.dtw_path(acc)
    assert similarity.dtw(a, b) == (float(total), float(total) / len(path))
    assert similarity.frechet(a, b) == float(similaritymeasures.frechet_dist(a, b))
