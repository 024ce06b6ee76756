"""The compiled control cycle of VMP (docs/method.md §6): polynomial re-solve, phase, state.

VMP's execution lives in one packed vector ``e = [x, k, w]`` (index constants below),
re-packed when the via-point list changes (:func:`pack`), so that the cycle takes one
argument besides its output, the vector's address (:func:`address`):

* ``x``: the canonical system's state (indices ``PHASE_*`` of
  :mod:`dmpbench.variants.core.canonical`, advanced in place by
  :func:`~dmpbench.variants.core.canonical.phase_step`), the segment ``s_1``, its
  length, the phase at which the scratch rows of ``w`` hold the quintic's values
  (``left_at``), ``min_gap``, the continuity flag, the basis parameters (with the
  kernels' recurrence ratio), ``N`` and ``m``, then the ``N`` kernel centres and the
  ``m`` phases of the sorted via-point list;
* ``k`` (3, N): scratch, the kernel values and their two phase derivatives of a cycle;
* ``w`` (9 + N + 3m, n), row-major: the quintic's local coefficients ``b`` (6 rows),
  3 rows of scratch (the left end of a re-solve: the quintic's values at the phase
  ``left_at``), ``W`` (N rows), then the list's
  residuals ``(y_v - f_p, 0, 0)`` in the phase domain (3 rows per entry).

The quintic ``A^T phi_2(s)`` of eq. (18) is kept as ``q(s) = sum_k b_k sigma^k``,
``sigma = (s - s_1)/gap`` (docs/method.md §6, "Numerics").
"""

from __future__ import annotations

import math

import numpy as np

from ..interface import FloatArray
from .addresses import address, address_view
from .basis import gaussian_recurrence, gaussian_rows
from .entry_points import ARRAY1, ARRAY2, ARRAY3, FLOAT, INT, signature
from .jit import jit
from .layout import Layout, rows_view
from .phase import PHASE, PHASE_S, PHASE_SDDOT, PHASE_SDOT, phase_step

#: Entries of ``x``: the phase state (:data:`~.phase.PHASE`), the segment's start and length,
#: the phase where the rows ``left`` of ``w`` hold the current quintic's ``(q, q', q'')``
#: (:data:`NOWHERE` if they do not), the minimum gap, continuity, the basis parameters
#: ``h``, the recurrence ratio ``q`` (:func:`recurrence_ratio`), ``eps, truncate, s_min,
#: s_max``, the DoF ``n``, the number of kernels ``N`` and of via-point list entries ``m``,
#: then the ``N`` kernel centres (the list's phases follow them).
STATE = Layout(
    "x",
    (("phase", len(PHASE)), "s1", "gap", "left_at", "min_gap", "continuity")
    + ("h", "ratio", "eps", "trunc", "s_min", "s_max", "dof", "n", "m", "centers"),
    "V_",
)
(V_PHASE, V_S1, V_GAP, V_LEFT_AT, V_MIN_GAP, V_CONTINUITY) = STATE.indices[:6]
(V_H, V_RATIO, V_EPS, V_TRUNC, V_S_MIN, V_S_MAX, V_DOF, V_N, V_M, V_CENTERS) = STATE.indices[6:]
#: ``x[V_LEFT_AT]`` when the rows ``left`` hold no values of the current quintic (NaN equals
#: no phase).
NOWHERE = math.nan
#: Rows of ``w``: the quintic's coefficients ``b`` (6 rows), 3 rows of scratch, then the ``N``
#: rows of the weights ``W`` (the list's residuals follow them).
ROWS = Layout("w", (("b", 6), ("left", 3), "w"), "W_")
W_B, W_LEFT, W_W = ROWS.indices


def pack(
    x: FloatArray, w: FloatArray, phases: FloatArray, res: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A new packed vector ``e`` with the via-point list ``phases`` (m,), ``res`` (m, 3, n).

    The state, parameters, kernels and ``W`` are copied from ``x`` and ``w`` (views of
    the previous vector, or arrays of the same layout), the quintic too (its values in the
    scratch rows marked as :data:`NOWHERE`); returns ``e`` and its views ``x`` and ``w``
    (:func:`views`).
    """
    N, m, n = int(x[V_N]), phases.shape[0], w.shape[1]
    head, rows = V_CENTERS + N, W_W + N
    e = np.zeros(head + m + 3 * N + (rows + 3 * m) * n)
    e[V_N], e[V_M] = N, m
    x_new, w_new = views(e, n)
    x_new[:V_N] = x[:V_N]
    x_new[V_LEFT_AT] = NOWHERE  # the next solve evaluates the left end itself
    x_new[V_CENTERS:head] = x[V_CENTERS:head]
    x_new[head:] = phases
    w_new[:rows] = w[:rows]
    w_new[rows:] = res.reshape(-1, n)
    return e, x_new, w_new


def packed_address(e: FloatArray) -> int:
    """The address of the packed vector ``e`` (:func:`~.addresses.address`), checked against
    its own header: :func:`vmp_cycle` sizes its views of the memory from ``n, N, m`` there.

    Raises
    ------
    ValueError
        If ``e`` is not a writeable C-contiguous float64 vector, or its length is not the
        one its header describes.
    """
    at = address(e)
    n, N, m = int(e[V_DOF]), int(e[V_N]), int(e[V_M])
    size = V_CENTERS + N + m + 3 * N + (W_W + N + 3 * m) * n
    if e.shape[0] != size:
        raise ValueError(f"vmp: the packed vector has {e.shape[0]} entries, its header {size}")
    return at


def views(e: FloatArray, n: int) -> tuple[FloatArray, FloatArray]:
    """The views ``x`` and ``w`` of the packed vector ``e`` of an execution with ``n`` DoF."""
    N, m = int(e[V_N]), int(e[V_M])
    size = V_CENTERS + N + m
    return e[:size], e[size + 3 * N :].reshape(W_W + N + 3 * m, n)


#: d^j/dsigma^j sigma^k at sigma = 1 for k = 3, 4, 5 and j = 0, 1, 2.
HERMITE_RIGHT = np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]])
HERMITE_RIGHT_INV = np.linalg.inv(HERMITE_RIGHT)
#: d^j/dsigma^j sigma^k at sigma = 1 for k = 0, 1, 2 and j = 0, 1, 2.
HERMITE_LEFT_AT_1 = np.array([[1.0, 1.0, 1.0], [0.0, 1.0, 2.0], [0.0, 0.0, 2.0]])


@jit
def quintic_eval(s1: float, gap: float, b: FloatArray, s: float, out: FloatArray) -> None:
    """``out = (q, q', q'')`` at ``s`` (s-derivatives, (3, n)) of ``q = sum_k b_k sigma^k``.

    With ``sigma = (s - s_1)/gap`` and ``g = 1/gap`` the rows mapping ``b`` are
    ``sigma^k``, ``k sigma^(k-1) g`` and ``k (k-1) sigma^(k-2) g^2`` (docs/method.md §6).

    Raises
    ------
    ZeroDivisionError
        For a segment of zero length (two entries of the via-point list at one
        phase with ``continuity=False``).
    """
    if gap == 0.0:
        raise ZeroDivisionError("vmp: the polynomial segment has zero length (s_1 = s_2)")
    x = (s - s1) / gap
    ig = 1.0 / gap
    x2 = x * x
    x3 = x2 * x
    r0 = (1.0, x, x2, x3, x3 * x, x3 * x2)
    r1 = (0.0, ig, 2.0 * x * ig, 3.0 * x2 * ig, 4.0 * x3 * ig, 5.0 * x3 * x * ig)
    r2 = (
        0.0,
        0.0,
        2.0 * ig * ig,
        6.0 * x * ig * ig,
        12.0 * x2 * ig * ig,
        20.0 * x3 * ig * ig,
    )
    for j in range(b.shape[1]):
        q0 = 0.0
        q1 = 0.0
        q2 = 0.0
        for k in range(6):
            q0 += r0[k] * b[k, j]
            q1 += r1[k] * b[k, j]
            q2 += r2[k] * b[k, j]
        out[0, j] = q0
        out[1, j] = q1
        out[2, j] = q2


@jit(signatures=(signature(FLOAT, FLOAT, ARRAY2, ARRAY1, ARRAY3),))
def quintic_table(s1: float, gap: float, b: FloatArray, s: FloatArray, out: FloatArray) -> None:
    """:func:`quintic_eval` at every phase of ``s`` (M,): ``out[m]`` is (3, n) at ``s[m]``."""
    for m in range(s.shape[0]):
        quintic_eval(s1, gap, b, s[m], out[m])


@jit(signatures=(signature(FLOAT, ARRAY2, FLOAT, ARRAY2, ARRAY2),))
def hermite(s1: float, left: FloatArray, s2: float, right: FloatArray, b: FloatArray) -> None:
    """``b`` of the quintic with ``(q, q', q'')`` equal to ``left`` at ``s1``, ``right`` at ``s2``.

    The unique solution of the 6x6 system of docs/method.md §6 in
    ``sigma = (s - s_1)/gap``, ``gap = s_2 - s_1``: the left conditions give
    ``b_0 = l_0``, ``b_1 = l_1 gap``, ``b_2 = l_2 gap^2/2`` and the right ones the
    constant 3x3 system ``H b_{3..5} = (r_0, r_1 gap, r_2 gap^2) - L b_{0..2}``
    (``H``: :data:`HERMITE_RIGHT`, ``L``: :data:`HERMITE_LEFT_AT_1`).
    """
    hermite_rows(s1, left, 0, s2, right, 0, b, 0)


@jit(inline=True)  # the cycle's solve calls it on the rows of one array, every step
def hermite_rows(
    s1: float,
    left: FloatArray,
    i: int,
    s2: float,
    right: FloatArray,
    j: int,
    b: FloatArray,
    k: int,
) -> None:
    """:func:`hermite` on rows, without views: ``left[i:i+3]``, ``right[j:j+3]`` -> ``b[k:k+6]``.

    The rows of ``b`` may be of the array holding the others (not overlapping them).
    """
    gap = s2 - s1
    half_gap2 = 0.5 * gap * gap
    scale = (1.0, gap, gap * gap)
    L = HERMITE_LEFT_AT_1
    H_inv = HERMITE_RIGHT_INV
    for d in range(b.shape[1]):
        b0 = left[i, d]
        b1 = left[i + 1, d] * gap
        b2 = left[i + 2, d] * half_gap2
        b[k, d] = b0
        b[k + 1, d] = b1
        b[k + 2, d] = b2
        q0 = right[j, d] * scale[0] - (L[0, 0] * b0 + L[0, 1] * b1 + L[0, 2] * b2)
        q1 = right[j + 1, d] * scale[1] - (L[1, 0] * b0 + L[1, 1] * b1 + L[1, 2] * b2)
        q2 = right[j + 2, d] * scale[2] - (L[2, 0] * b0 + L[2, 1] * b1 + L[2, 2] * b2)
        for r in range(3):
            b[k + 3 + r, d] = H_inv[r, 0] * q0 + H_inv[r, 1] * q1 + H_inv[r, 2] * q2


@jit(signatures=(signature(ARRAY1, FLOAT),))
def recurrence_ratio(centers: FloatArray, h: float) -> float:
    """``q = exp(-2 h Δc^2)`` of the kernels' recurrence (:func:`~.basis.gaussian_values`).

    The same for every phase: the cycle reads it from ``x`` (``ratio``) instead of
    computing it per step.
    """
    N = centers.shape[0]
    dc = (centers[N - 1] - centers[0]) / (N - 1)
    return math.exp(-2.0 * h * dc * dc)


@jit
def segment_end(x: FloatArray, s: float) -> int:
    """``i_2`` at phase ``s``: the first list entry from the second on with ``s_{v,i_2} > s``.

    The last entry if there is none (docs/method.md §6, "Segment").
    """
    N, m = int(x[V_N]), int(x[V_M])
    phases = x[V_CENTERS + N : V_CENTERS + N + m]
    i2 = 1
    while i2 < m and phases[i2] <= s:
        i2 += 1
    return m - 1 if i2 > m - 1 else i2


@jit(signatures=(signature(ARRAY1, ARRAY2, FLOAT),))
def vmp_solve(x: FloatArray, w: FloatArray, s: float) -> None:
    """Re-solve the quintic at phase ``s`` (docs/method.md §6, continuity rule).

    ``i_2`` is :func:`segment_end`'s.  With continuity the left end is ``s_1 = s``
    (``s_2 - min_gap`` if ``|s - s_2| < min_gap``) with the current quintic's
    ``(q, q', q'')`` there: the scratch rows ``left`` of ``w`` when ``x[V_LEFT_AT]`` is
    ``s_1`` (:func:`vmp_cycle` wrote them there with the same operations as
    :func:`quintic_eval`), else evaluated; without continuity it is entry ``i_2 - 1``.
    The new ``b`` is :func:`hermite`'s, on the rows of ``w`` (:func:`hermite_rows`: no
    views, the cycle calls this every step).
    """
    N = int(x[V_N])
    base = V_CENTERS + N  # the list's phases
    r0 = W_W + N  # the residuals of entry i are the rows r0 + 3 i .. r0 + 3 i + 2 of w
    i2 = segment_end(x, s)
    s2 = x[base + i2]
    if x[V_CONTINUITY] != 0.0:
        min_gap = x[V_MIN_GAP]
        s1 = s2 - min_gap if abs(s - s2) < min_gap else s
        left = W_LEFT
        if x[V_LEFT_AT] != s1:
            quintic_eval(x[V_S1], x[V_GAP], w[W_B : W_B + 6], s1, w[W_LEFT : W_LEFT + 3])
    else:
        s1 = x[base + i2 - 1]
        left = r0 + 3 * (i2 - 1)
    right = r0 + 3 * i2
    hermite_rows(s1, w, left, s2, w, right, w, W_B)  # hermite's, on the rows of w
    x[V_S1] = s1
    x[V_GAP] = s2 - s1
    x[V_LEFT_AT] = NOWHERE  # a new quintic


@jit
def kernel_rows(x: FloatArray, s: float, k: FloatArray) -> None:
    """``k = (phi, phi', phi'')`` at ``s``: :func:`~.basis.gaussian_rows` with ``order=2``.

    The same operations in the same order, so the same bits (tests/test_vmp_step.py),
    in loops that vectorize: the kernels by the recurrence (its ratio ``q`` read from
    ``x``), ``psi'`` and ``psi''`` element-wise, the three sums, then the normalization.
    """
    N = int(x[V_N])
    centers = x[V_CENTERS : V_CENTERS + N]
    s_min, s_max = x[V_S_MIN], x[V_S_MAX]
    h, trunc = x[V_H], x[V_TRUNC]
    if s < s_min or s > s_max:  # the first or last unit vector
        gaussian_rows(s, centers, h, x[V_EPS], trunc, s_min, s_max, 2, k)
        return
    gaussian_recurrence(s, centers, h, x[V_RATIO], k[0])
    for i in range(N):
        psi = k[0, i]
        psi = 0.0 if psi < trunc else psi
        k[0, i] = psi
        d = s - centers[i]
        dpsi = -2.0 * h * d * psi
        k[1, i] = dpsi
        k[2, i] = -2.0 * h * (psi + d * dpsi)
    S = x[V_EPS]
    dS = 0.0
    ddS = 0.0
    for i in range(N):
        S += k[0, i]
        dS += k[1, i]
        ddS += k[2, i]
    for i in range(N):
        phi = k[0, i] / S
        dphi = (k[1, i] - phi * dS) / S
        k[0, i] = phi
        k[1, i] = dphi
        k[2, i] = (k[2, i] - 2.0 * dphi * dS - phi * ddS) / S


@jit(signatures=(signature(INT, INT, FLOAT),), nogil=False)
def vmp_cycle(address: int, rows: int, dt: float) -> float:
    """One VMP control cycle of the packed vector at ``address``: ``(y, y', y'')`` at ``rows``.

    ``address`` is that of ``e = [x, k, w]`` (:func:`address`), ``rows`` that of the
    C-contiguous (3, n) float64 output (:func:`rows_address`); the caller holds both
    arrays.  An integer argument costs numba's wrapper about 340 instructions less than
    an array (docs/performance.md §4).  Re-solves the quintic at the current phase
    (:func:`vmp_solve`, whose left end is the quintic's value there that the previous
    cycle left in the rows ``left``), advances the canonical system by ``dt`` (eq. (5))
    and sets the state to the reference there, kinematically (``dt = 0`` only evaluates
    the state: the start)::

        y   = f_p + q,               f_p = W^T phi(s),  q = A^T phi_2(s) (eq. (18))
        y'  = (f_p' + q') sdot
        y'' = (f_p'' + q'') sdot^2 + (f_p' + q') sddot

    Called once per control step (docs/method.md §6), it keeps the GIL
    (``jit(nogil=False)``, docs/performance.md §4).  Returns the phase there.

    Raises
    ------
    ZeroDivisionError
        For a segment of zero length (two entries of the via-point list at one
        phase with ``continuity=False``).
    """
    head = address_view(address, V_CENTERS)
    n, N, m = int(head[V_DOF]), int(head[V_N]), int(head[V_M])
    out = rows_view(address_view(rows, 3 * n), 0, 3, n)
    size = V_CENTERS + N + m
    e = address_view(address, size + 3 * N + (W_W + N + 3 * m) * n)
    x = e[:size]
    k = rows_view(e, size, 3, N)  # scratch: the kernel values
    w = rows_view(e, size + 3 * N, W_W + N + 3 * m, n)
    if dt > 0.0:
        vmp_solve(x, w, x[PHASE_S])
        phase_step(x, dt)
    s, sdot, sddot = x[PHASE_S], x[PHASE_SDOT], x[PHASE_SDDOT]
    kernel_rows(x, s, k)
    gap = x[V_GAP]
    if gap == 0.0:
        raise ZeroDivisionError("vmp: the polynomial segment has zero length (s_1 = s_2)")
    # the quintic's rows at s, as quintic_eval writes them
    sg = (s - x[V_S1]) / gap
    ig = 1.0 / gap
    sg2 = sg * sg
    sg3 = sg2 * sg
    r0 = (1.0, sg, sg2, sg3, sg3 * sg, sg3 * sg2)
    r1 = (0.0, ig, 2.0 * sg * ig, 3.0 * sg2 * ig, 4.0 * sg3 * ig, 5.0 * sg3 * sg * ig)
    r2 = (0.0, 0.0, 2.0 * ig * ig, 6.0 * sg * ig * ig, 12.0 * sg2 * ig * ig, 20.0 * sg3 * ig * ig)
    sdot2 = sdot * sdot
    for j in range(n):
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        for i in range(N):
            wij = w[W_W + i, j]
            f0 += k[0, i] * wij
            f1 += k[1, i] * wij
            f2 += k[2, i] * wij
        q0 = 0.0
        q1 = 0.0
        q2 = 0.0
        for c in range(6):
            q0 += r0[c] * w[W_B + c, j]
            q1 += r1[c] * w[W_B + c, j]
            q2 += r2[c] * w[W_B + c, j]
        w[W_LEFT, j] = q0  # the next solve's left end (continuity), as quintic_eval gives it
        w[W_LEFT + 1, j] = q1
        w[W_LEFT + 2, j] = q2
        ds = f1 + q1
        out[0, j] = f0 + q0
        out[2, j] = (f2 + q2) * sdot2 + ds * sddot
        out[1, j] = ds * sdot
    x[V_LEFT_AT] = s
    return s
