"""Sample hygiene and normalized-time alignment (docs/method-metrics.md §0)."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.metrics.alignment import (
    central_difference,
    covers,
    dedupe,
    duplicate_mask,
    normalized_grid,
    resample_normalized,
)
from hypothesis import given, settings
from hypothesis import strategies as st


def test_dedupe_keeps_first_or_last_sample_of_each_stamp() -> None:
    t = np.array([0.0, 0.1, 0.1, 0.2, 0.2, 0.2, 0.3])
    y = np.arange(7.0)[:, None]
    t1, y1 = dedupe(t, y)
    np.testing.assert_array_equal(t1, [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_array_equal(y1[:, 0], [0, 1, 3, 6])
    _, y2 = dedupe(t, y, keep="last")
    np.testing.assert_array_equal(y2[:, 0], [0, 2, 5, 6])


def test_dedupe_of_a_doubled_log_recovers_the_original() -> None:
    """demo_data3 stores every sample twice."""
    t = np.linspace(0, 1, 11)
    y = np.sin(t)[:, None]
    t2, y2 = np.repeat(t, 2), np.repeat(y, 2, axis=0)
    td, yd = dedupe(t2, y2)
    np.testing.assert_array_equal(td, t)
    np.testing.assert_array_equal(yd, y)


def test_dedupe_rejects_decreasing_time_and_bad_options() -> None:
    with pytest.raises(ValueError, match="non-decreasing"):
        dedupe([0.0, 0.2, 0.1], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="keep"):
        duplicate_mask([0.0, 1.0], keep="middle")
    with pytest.raises(ValueError, match="signal 0"):
        dedupe([0.0, 1.0], [1.0, 2.0, 3.0])


def test_central_difference_is_exact_for_quadratics_on_nonuniform_steps() -> None:
    t = np.cumsum(np.r_[0.0, np.linspace(0.01, 0.03, 60)])
    y = 3 * t**2 - t
    np.testing.assert_allclose(central_difference(t, y)[:, 0], 6 * t - 1, atol=1e-10)


def test_central_difference_requires_deduplicated_time() -> None:
    with pytest.raises(ValueError, match="dedupe"):
        central_difference([0.0, 0.1, 0.1, 0.2], [0.0, 1.0, 1.0, 2.0])


def test_normalized_grid() -> None:
    u = normalized_grid(5)
    np.testing.assert_allclose(u, [0, 0.25, 0.5, 0.75, 1.0])
    with pytest.raises(ValueError, match="Q >= 2"):
        normalized_grid(1)


def test_resample_rescales_derivatives_by_powers_of_the_duration() -> None:
    """y(t) = sin(pi t / T): dy/du = pi cos(pi u), d2y/du2 = -pi^2 sin(pi u), any T."""
    for T in (0.5, 3.0, 7.0):
        t = np.linspace(0, T, 2001)
        w = np.pi / T
        y, dy, ddy = np.sin(w * t), w * np.cos(w * t), -(w**2) * np.sin(w * t)
        u = normalized_grid(101)
        np.testing.assert_allclose(
            resample_normalized(t, y, T, 101)[:, 0], np.sin(np.pi * u), atol=1e-5
        )
        np.testing.assert_allclose(
            resample_normalized(t, dy, T, 101, order=1)[:, 0], np.pi * np.cos(np.pi * u), atol=1e-4
        )
        np.testing.assert_allclose(
            resample_normalized(t, ddy, T, 101, order=2)[:, 0],
            -(np.pi**2) * np.sin(np.pi * u),
            atol=1e-3,
        )


def test_resample_excludes_the_tail_after_the_duration() -> None:
    t = np.linspace(0, 2.0, 201)
    y = np.where(t <= 1.0, t, 100.0)  # a wild tail after T = 1
    out = resample_normalized(t, y, 1.0, 11)
    np.testing.assert_allclose(out[:, 0], np.linspace(0, 1, 11), atol=1e-12)


def test_resample_refuses_a_run_that_ends_early() -> None:
    t = np.linspace(0, 0.8, 81)
    assert not covers(t, 1.0)
    with pytest.raises(ValueError, match="before t0 \\+ T"):
        resample_normalized(t, t, 1.0)
    # within half a step of T is fine
    assert covers(np.linspace(0, 0.999, 334), 1.0)  # step 0.003, 1 ms short


@settings(max_examples=30, deadline=None)
@given(
    T=st.floats(0.2, 20.0),
    stretch=st.floats(0.3, 3.0),
    n=st.integers(50, 400),
)
def test_resampling_is_invariant_to_time_scaling(T: float, stretch: float, n: int) -> None:
    """The same path executed over T and stretch*T has the same normalized samples."""
    u = np.linspace(0, 1, n)
    y = np.column_stack([u**2, np.sin(3 * u)])
    a = resample_normalized(u * T, y, T, 50)
    b = resample_normalized(u * T * stretch, y, T * stretch, 50)
    np.testing.assert_allclose(a, b, atol=1e-12)
