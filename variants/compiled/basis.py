"""Kernel values on the phase, compiled: the normalized Gaussians with their phase
derivatives (docs/method.md §1) and the mollifiers of DMP-bio+ (docs/method.md §4).

:class:`dmpbench.variants.core.kernels.GaussianBasis` and
:class:`~dmpbench.variants.core.kernels.MollifierBasis` evaluate them; the control cycles
of this package call them per step.
"""

from __future__ import annotations

import math

import numpy as np

from ..interface import FloatArray
from .entry_points import ARRAY1, ARRAY2, ARRAY3, FLOAT, INT, signature
from .jit import jit


@jit
def gaussian_values(s: float, centers: FloatArray, h: float, psi: FloatArray) -> None:
    """``psi_i = exp(-h (s - c_i)^2)`` on the equally spaced centres, with two ``exp`` calls.

    From the centre ``c_k`` nearest to ``s`` (``d = s - c_k``), the neighbours follow by
    the ratios ``psi_{i+1} / psi_i = exp(h Δc (2 d_i - Δc))`` and
    ``psi_{i-1} / psi_i = exp(-h Δc (2 d_i + Δc))``, each the previous one times
    ``q = exp(-2 h Δc^2)`` (:func:`gaussian_recurrence`).  Within ~1e-14 relative of the direct
    evaluation where the kernels matter (a few ulps per step, against 3e-16 for the direct
    form; ``psi`` falls as ``exp(-(i-k)^2 / a_h^2)``), and it underflows to 0 as the direct
    form does.
    """
    N = centers.shape[0]
    dc = (centers[N - 1] - centers[0]) / (N - 1)
    gaussian_recurrence(s, centers, h, math.exp(-2.0 * h * dc * dc), psi)


@jit(inline=True)  # called once per phase of a table: inlined there
def gaussian_recurrence(s: float, centers: FloatArray, h: float, q: float, psi: FloatArray) -> None:
    """``psi_i(s)`` by :func:`gaussian_values`' recurrence, ``q = exp(-2 h Δc^2)`` given.

    ``q`` is the same for every phase: a table of many phases
    (:func:`~.via_event.add_searched_group`'s search) computes it once.  ``psi`` may be
    a strided view (a column of such a table).
    """
    N = centers.shape[0]
    dc = (centers[N - 1] - centers[0]) / (N - 1)
    k = min(max(math.floor((s - centers[0]) / dc + 0.5), 0), N - 1)
    d = s - centers[k]
    p0 = math.exp(-h * d * d)
    psi[k] = p0
    # unsigned indices: numba adds no negative-index fix-up to the stores
    u, end = np.uint64(k + 1), np.uint64(N)
    p, r = p0, math.exp(h * dc * (2.0 * d - dc))
    while u < end:
        p *= r
        r *= q
        psi[u] = p
        u += np.uint64(1)
    u = np.uint64(k)
    p, r = p0, math.exp(-h * dc * (2.0 * d + dc))
    while u > np.uint64(0):
        u -= np.uint64(1)
        p *= r
        r *= q
        psi[u] = p


@jit(signatures=(signature(FLOAT, ARRAY1, FLOAT, FLOAT, FLOAT, FLOAT, FLOAT, INT, ARRAY2),))
def gaussian_rows(
    s: float,
    centers: FloatArray,
    h: float,
    eps: float,
    truncate: float,
    s_min: float,
    s_max: float,
    order: int,
    out: FloatArray,
) -> None:
    """``out[k] = phi^(k)(s)`` for ``k <= order`` of the normalized Gaussians (docs/method.md §1).

    ``psi_i = exp(-h (s - c_i)^2)`` (:func:`gaussian_values`; 0 below ``truncate``),
    ``S = sum psi + eps``,
    ``phi = psi / S``; with ``psi' = -2h (s - c) psi``, ``psi'' = -2h (psi + (s - c) psi')``::

        phi'  = (psi' - phi S') / S
        phi'' = (psi'' - 2 phi' S' - phi S'') / S

    Outside ``[s_min, s_max]`` ``phi`` is the first/last unit vector and the
    derivatives are zero.  ``out`` is (3, N); rows above ``order`` are left as they are.
    """
    N = centers.shape[0]
    if s < s_min or s > s_max:
        for k in range(order + 1):
            for j in range(N):
                out[k, j] = 0.0
        out[0, 0 if s < s_min else N - 1] = 1.0
        return
    gaussian_values(s, centers, h, out[0])
    S = eps
    for j in range(N):
        psi = out[0, j]
        if psi < truncate:
            psi = 0.0
            out[0, j] = 0.0
        S += psi
    if order == 0:
        for j in range(N):
            out[0, j] = out[0, j] / S
        return
    dS = 0.0
    ddS = 0.0
    for j in range(N):
        d = s - centers[j]
        psi = out[0, j]
        dpsi = -2.0 * h * d * psi
        ddpsi = -2.0 * h * (psi + d * dpsi)
        out[1, j] = dpsi
        out[2, j] = ddpsi
        dS += dpsi
        ddS += ddpsi
    for j in range(N):
        phi = out[0, j] / S
        dphi = (out[1, j] - phi * dS) / S
        out[0, j] = phi
        out[1, j] = dphi
        out[2, j] = (out[2, j] - 2.0 * dphi * dS - phi * ddS) / S


@jit(signatures=(signature(ARRAY1, ARRAY1, FLOAT, FLOAT, FLOAT, FLOAT, FLOAT, INT, ARRAY3),))
def gaussian_table(
    s: FloatArray,
    centers: FloatArray,
    h: float,
    eps: float,
    truncate: float,
    s_min: float,
    s_max: float,
    order: int,
    out: FloatArray,
) -> None:
    """:func:`gaussian_rows` at every phase of ``s`` (M,): ``out[:, m]`` is (3, N) at ``s[m]``."""
    for m in range(s.shape[0]):
        gaussian_rows(s[m], centers, h, eps, truncate, s_min, s_max, order, out[:, m, :])


@jit
def mollifier_values(s: float, centers: FloatArray, h: float, eps: float, out: FloatArray) -> None:
    """``out = phi(s)`` of the mollifier kernels (:class:`MollifierBasis`, docs/method.md §4)."""
    S = eps
    for j in range(centers.shape[0]):
        r = h * (s - centers[j])
        q = 1.0 - r * r
        psi = math.exp(-1.0 / q) if q > 0.0 else 0.0
        out[j] = psi
        S += psi
    for j in range(centers.shape[0]):
        out[j] = out[j] / S


@jit(signatures=(signature(ARRAY1, ARRAY1, FLOAT, FLOAT, ARRAY2),))
def mollifier_table(
    s: FloatArray, centers: FloatArray, h: float, eps: float, out: FloatArray
) -> None:
    """:func:`mollifier_values` at every phase of ``s`` (M,) into the rows of ``out`` (M, N)."""
    for m in range(s.shape[0]):
        mollifier_values(s[m], centers, h, eps, out[m])
