"""Shape preservation with respect to the demo (docs/method-metrics.md §1.1, §1.2, L1).

Every function takes plain arrays.  Signals compared point by point (``y`` and
``y_d``, ``r`` and ``r_d``) must already be on the same normalized-time grid
(:func:`dmpbench.metrics.alignment.resample_normalized`); extremum-based quantities
(amplitudes, overscaling, extent) take raw samples.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..variants.interface import FloatArray, as_finite_array


def _rows(x: ArrayLike, name: str) -> FloatArray:
    arr = as_finite_array(x, name)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[0] == 0:
        raise ValueError(f"{name} must have shape (M, n) with M >= 1, got {arr.shape}")
    return arr


def _pair(a: ArrayLike, b: ArrayLike, names: tuple[str, str]) -> tuple[FloatArray, FloatArray]:
    a, b = _rows(a, names[0]), _rows(b, names[1])
    if a.shape != b.shape:
        raise ValueError(
            f"{names[0]} {a.shape} and {names[1]} {b.shape} must be on the same grid "
            "(resample both first)"
        )
    return a, b


def endpoint_residual(u: ArrayLike, y: ArrayLike, y0: ArrayLike, g: ArrayLike) -> FloatArray:
    """``r(u) = y(u) − [y_0 + u (g − y_0)]`` (M3): the path minus the endpoint line.

    Parameters
    ----------
    u : array_like, shape (Q,)
        Normalized time.
    y : array_like, shape (Q, n)
        Positions on ``u``.
    y0, g : array_like, shape (n,)
        Start and goal defining the line.
    """
    u = as_finite_array(u, "u", ndim=1)
    y = _rows(y, "y")
    if y.shape[0] != u.shape[0]:
        raise ValueError(f"y has {y.shape[0]} samples but u has {u.shape[0]}")
    y0 = as_finite_array(y0, "y0").reshape(-1)
    g = as_finite_array(g, "g").reshape(-1)
    if y0.shape != (y.shape[1],) or g.shape != (y.shape[1],):
        raise ValueError(f"y0 and g must have shape ({y.shape[1]},)")
    return y - (y0 + u[:, None] * (g - y0))


def rms_difference(a: ArrayLike, b: ArrayLike) -> tuple[FloatArray, float]:
    """Per-DoF RMS of ``a − b`` and ``RMS_q ||a_q − b_q||`` (L1, M3).

    Returns
    -------
    per_dof : numpy.ndarray, shape (n,)
        ``sqrt(mean_q (a_qi − b_qi)^2)``.
    norm : float
        ``sqrt(mean_q ||a_q − b_q||^2)``.
    """
    a, b = _pair(a, b, ("a", "b"))
    sq = (a - b) ** 2
    return np.sqrt(sq.mean(axis=0)), float(np.sqrt(sq.sum(axis=1).mean()))


def profile_error(x: ArrayLike, x_demo: ArrayLike) -> float:
    """Scale-normalized profile distance (M1 ``E_acc``, M2 ``E_vel``).

    ``E = sqrt(mean_q ||x_q − x_{d,q}||^2) / sqrt(mean_q ||x_{d,q}||^2)`` with both
    profiles already in normalized time (velocities times ``T``, accelerations
    times ``T^2``).  0 means the same profile; NaN when the demo profile is zero.
    """
    x, xd = _pair(x, x_demo, ("x", "x_demo"))
    den = float(np.sqrt((xd**2).sum(axis=1).mean()))
    if den == 0.0:
        return float("nan")
    return float(np.sqrt(((x - xd) ** 2).sum(axis=1).mean())) / den


def amplitude_ratio(y: ArrayLike, y_demo: ArrayLike) -> FloatArray:
    """``A_i = (max y_i − min y_i) / (max y_{d,i} − min y_{d,i})`` per DoF (M4).

    NaN for a DoF along which the demo does not move.
    """
    y, yd = _rows(y, "y"), _rows(y_demo, "y_demo")
    if y.shape[1] != yd.shape[1]:
        raise ValueError(f"y has {y.shape[1]} DoFs but y_demo has {yd.shape[1]}")
    num = np.ptp(y, axis=0)
    den = np.ptp(yd, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def motion_extent(y: ArrayLike, y0: ArrayLike | None = None) -> float:
    """``max_t ||y(t) − y_0||`` (M6); ``y_0`` defaults to the first sample.

    0 reproduces the classical DMP's no-motion failure when ``g = y_0``.
    """
    y = _rows(y, "y")
    ref = y[0] if y0 is None else as_finite_array(y0, "y0").reshape(-1)
    if ref.shape != (y.shape[1],):
        raise ValueError(f"y0 must have shape ({y.shape[1]},), got {ref.shape}")
    return float(np.max(np.linalg.norm(y - ref, axis=1)))


def overscaling(y: ArrayLike, y_demo: ArrayLike) -> float:
    """``O = max_t ||y − y_0|| / max_t ||y_d − y_{d,0}||`` (M4), each about its first sample."""
    den = motion_extent(y_demo)
    if den == 0.0:
        return float("nan")
    return motion_extent(y) / den


def mirroring_sign(u: ArrayLike, y: ArrayLike, y_demo: ArrayLike) -> FloatArray:
    """``sign(∫(y − y_0) du) · sign(∫(y_d − y_{d,0}) du)`` per DoF (M5).

    ``−1`` means the excursion is mirrored, ``+1`` same side, ``0`` when either
    integral vanishes.  ``y`` and ``y_demo`` are on the same grid ``u``.
    """
    u = as_finite_array(u, "u", ndim=1)
    y, yd = _pair(y, y_demo, ("y", "y_demo"))
    if y.shape[0] != u.shape[0]:
        raise ValueError(f"y has {y.shape[0]} samples but u has {u.shape[0]}")
    a = np.trapezoid(y - y[0], u, axis=0)
    b = np.trapezoid(yd - yd[0], u, axis=0)
    return np.sign(a) * np.sign(b)


def correlation(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Pearson correlation per DoF of two signals on one grid (M5 alternative on ``r, r_d``).

    NaN for a DoF where either signal is constant.
    """
    a, b = _pair(a, b, ("a", "b"))
    da = a - a.mean(axis=0)
    db = b - b.mean(axis=0)
    sa = np.sqrt((da**2).sum(axis=0))
    sb = np.sqrt((db**2).sum(axis=0))
    n = np.sqrt(a.shape[0])
    flat = (sa <= 1e-12 * n * np.abs(a).max(axis=0)) | (sb <= 1e-12 * n * np.abs(b).max(axis=0))
    flat |= (sa == 0) | (sb == 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (da * db).sum(axis=0) / (sa * sb)
    return np.where(flat, np.nan, np.clip(r, -1.0, 1.0))


def peak_norm(x: ArrayLike) -> float:
    """``max_t ||x(t)||`` (M7 ``v_max``, ``a_max``)."""
    return float(np.max(np.linalg.norm(_rows(x, "x"), axis=1)))


def path_length(y: ArrayLike) -> float:
    """``L = Σ_k ||y_{k+1} − y_k||`` (M8)."""
    y = _rows(y, "y")
    return float(np.linalg.norm(np.diff(y, axis=0), axis=1).sum())
