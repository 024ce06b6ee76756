"""Kinematic-limit violations (spec metrics.md §1.6, M14).

For a derivative order ``o`` (position, velocity, acceleration) with soft limits
``[lb_o, ub_o]`` and slack ``σ_o`` (hard limits ``[lb_o − σ_o, ub_o + σ_o]``)::

    v_o(t)   = max(0, x_o(t) − ub_o, lb_o − x_o(t))      (max over DoFs)
    V_soft   = max_t v_o(t),   V_hard the same with the hard limits
    F_o      = (1 / (t_end − t_0)) ∫ 1[v_o(t) > 0] dt
    I_o      = ∫ v_o(t) dt

Integrals use the trapezoidal rule on the samples.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from metrics.alignment import as_samples, dedupe
from variants.base import FloatArray


def violation(x: FloatArray, lower: ArrayLike, upper: ArrayLike) -> FloatArray:
    """``max(0, x − ub, lb − x)`` per sample, the maximum over DoFs; shape (M,)."""
    lo = np.broadcast_to(np.asarray(lower, dtype=float), x.shape[1:])
    hi = np.broadcast_to(np.asarray(upper, dtype=float), x.shape[1:])
    if np.any(lo > hi):
        raise ValueError("lower limits must not exceed upper limits")
    return np.maximum(0.0, np.maximum(x - hi, lo - x)).max(axis=1)


def limit_violations(
    t: ArrayLike, x: ArrayLike, lower: ArrayLike, upper: ArrayLike, slack: ArrayLike = 0.0
) -> dict[str, float]:
    """M14 for one derivative order: ``soft``, ``hard``, ``time_fraction``, ``integrated``.

    Parameters
    ----------
    t : array_like, shape (M,)
    x : array_like, shape (M, n)
        The position, velocity or acceleration samples.
    lower, upper : float or array_like, shape (n,)
        Soft limits.
    slack : float or array_like, shape (n,)
        Width of the slack band (hard = soft widened by ``slack``), >= 0.
    """
    t, x = as_samples(t, x)
    t, x = dedupe(t, x)
    sl = np.asarray(slack, dtype=float)
    if np.any(sl < 0):
        raise ValueError("slack must be >= 0")
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    soft = violation(x, lo, hi)
    hard = violation(x, lo - sl, hi + sl)
    span = float(t[-1] - t[0])
    outside = (soft > 0).astype(float)
    return {
        "soft": float(soft.max()),
        "hard": float(hard.max()),
        "time_fraction": float(np.trapezoid(outside, t) / span) if span > 0 else float("nan"),
        "integrated": float(np.trapezoid(soft, t)),
    }
