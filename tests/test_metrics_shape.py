"""Shape metrics on trajectories with known answers (docs/method-metrics.md §1.1-§1.2, L1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dmpbench.metrics import shape
from hypothesis import given, settings
from hypothesis import strategies as st

U = np.linspace(0.0, 1.0, 201)
HUMP = np.sin(np.pi * U) ** 2  # zero at both ends


def demo_path() -> np.ndarray:
    """1-DoF hump over a ramp from 0 to 0.2."""
    return (0.2 * U + 0.4 * HUMP)[:, None]


def test_endpoint_residual_of_a_straight_line_is_zero() -> None:
    y0, g = np.array([1.0, -2.0]), np.array([3.0, 0.5])
    line = y0 + U[:, None] * (g - y0)
    np.testing.assert_allclose(shape.endpoint_residual(U, line, y0, g), 0.0, atol=1e-15)


def test_endpoint_residual_recovers_the_hump() -> None:
    y = demo_path()
    r = shape.endpoint_residual(U, y, y[0], y[-1])
    np.testing.assert_allclose(r[:, 0], 0.4 * HUMP, atol=1e-15)


def test_rms_difference_of_a_constant_offset() -> None:
    a = np.zeros((50, 2))
    b = np.tile([3.0, 4.0], (50, 1))
    per, norm = shape.rms_difference(a, b)
    np.testing.assert_allclose(per, [3.0, 4.0])
    assert norm == pytest.approx(5.0)


def test_rms_difference_rejects_different_grids() -> None:
    with pytest.raises(ValueError, match="same grid"):
        shape.rms_difference(np.zeros((5, 1)), np.zeros((6, 1)))


def test_shape_error_is_zero_when_only_the_endpoints_move() -> None:
    """Same hump on a different endpoint line: RMSE > 0 but E_shape = 0 (M3)."""
    yd = demo_path()
    y0, g = np.array([0.5]), np.array([-0.3])
    y = y0 + U[:, None] * (g - y0) + 0.4 * HUMP[:, None]
    r = shape.endpoint_residual(U, y, y0, g)
    rd = shape.endpoint_residual(U, yd, yd[0], yd[-1])
    assert shape.rms_difference(r, rd)[1] == pytest.approx(0.0, abs=1e-14)
    assert shape.rms_difference(y, yd)[1] > 0.1


def test_shape_error_of_a_doubled_hump_is_the_hump_rms() -> None:
    yd = demo_path()
    y = (0.2 * U + 0.8 * HUMP)[:, None]
    r = shape.endpoint_residual(U, y, y[0], y[-1])
    rd = shape.endpoint_residual(U, yd, yd[0], yd[-1])
    expected = math.sqrt(np.mean((0.4 * HUMP) ** 2))
    assert shape.rms_difference(r, rd)[1] == pytest.approx(expected, rel=1e-12)


def test_profile_error_known_values() -> None:
    x = np.column_stack([np.sin(2 * np.pi * U), np.cos(2 * np.pi * U)])
    assert shape.profile_error(x, x) == 0.0
    assert shape.profile_error(2 * x, x) == pytest.approx(1.0)
    assert shape.profile_error(np.zeros_like(x), x) == pytest.approx(1.0)
    assert shape.profile_error(-x, x) == pytest.approx(2.0)
    assert math.isnan(shape.profile_error(x, np.zeros_like(x)))


def test_amplitude_ratio_and_overscaling_of_a_scaled_copy() -> None:
    yd = np.column_stack([U, 0.4 * HUMP, np.zeros_like(U)])
    y = yd * np.array([2.0, -0.5, 1.0])
    a = shape.amplitude_ratio(y, yd)
    np.testing.assert_allclose(a[:2], [2.0, 0.5])
    assert math.isnan(a[2])  # the demo does not move along z
    y_iso = 1.35 * yd
    assert shape.overscaling(y_iso, yd) == pytest.approx(1.35)


def test_motion_extent_of_the_no_motion_failure_is_zero() -> None:
    assert shape.motion_extent(np.full((10, 1), 0.3)) == 0.0
    y = (0.4 * HUMP)[:, None]
    assert shape.motion_extent(y) == pytest.approx(0.4)
    assert shape.motion_extent(y, y0=[0.1]) == pytest.approx(0.3)


def test_mirroring_indicator_and_correlation_of_a_mirrored_copy() -> None:
    yd = demo_path()
    mirrored = 2 * yd[0] - yd
    assert shape.mirroring_sign(U, mirrored, yd)[0] == -1.0
    assert shape.mirroring_sign(U, yd, yd)[0] == 1.0
    r = shape.endpoint_residual(U, mirrored, mirrored[0], mirrored[-1])
    rd = shape.endpoint_residual(U, yd, yd[0], yd[-1])
    assert shape.correlation(r, rd)[0] == pytest.approx(-1.0)
    assert shape.correlation(rd, rd)[0] == pytest.approx(1.0)


def test_correlation_with_a_constant_signal_is_nan() -> None:
    const = np.full((U.size, 1), 0.2)
    assert math.isnan(shape.correlation(const, demo_path())[0])


def test_peak_norm_and_path_length() -> None:
    theta = np.linspace(0, 2 * np.pi, 2001)
    circle = np.column_stack([np.cos(theta), np.sin(theta)])
    assert shape.peak_norm(circle * 3.0) == pytest.approx(3.0)
    assert shape.path_length(circle) == pytest.approx(2 * np.pi, rel=1e-6)
    seg = np.array([[0.0, 0.0], [3.0, 4.0]])
    assert shape.path_length(seg) == pytest.approx(5.0)


@settings(max_examples=40, deadline=None)
@given(k=st.floats(-5, 5).filter(lambda v: abs(v) > 1e-3), c=st.floats(-3, 3))
def test_amplitude_and_overscaling_equal_the_scale_of_a_scaled_translated_copy(
    k: float, c: float
) -> None:
    yd = np.column_stack([U, 0.4 * HUMP])
    y = k * yd + c
    np.testing.assert_allclose(shape.amplitude_ratio(y, yd), abs(k), rtol=1e-9)
    assert shape.overscaling(y, yd) == pytest.approx(abs(k), rel=1e-9)


@settings(max_examples=40, deadline=None)
@given(c=st.lists(st.floats(-3, 3), min_size=2, max_size=2))
def test_shape_error_is_translation_invariant(c: list[float]) -> None:
    yd = np.column_stack([U, 0.4 * HUMP])
    y = yd + np.asarray(c)
    r = shape.endpoint_residual(U, y, y[0], y[-1])
    rd = shape.endpoint_residual(U, yd, yd[0], yd[-1])
    assert shape.rms_difference(r, rd)[1] == pytest.approx(0.0, abs=1e-12)
