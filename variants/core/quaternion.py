"""Unit-quaternion tools for running DMPs on orientation (paper Sec. 2 and App. A).

Conventions (docs/method-pose.md §1):

* ``Q = [w, v]`` scalar first, ``Q = [cos(θ/2), sin(θ/2) k]``;
* product ``Q1 * Q2 = [w1 w2 - v1·v2, w1 v2 + w2 v1 + v1 × v2]``;
* ``ω`` is the spatial (world-frame) angular velocity, ``ω = 2 vec(Q̇ * Q̄)``,
  so ``Q̇ = ½ [0, ω] * Q``; with this convention ``J_η`` below is the left
  Jacobian of SO(3).

Every public function broadcasts over leading axes: quaternions are ``(..., 4)``,
rotation vectors ``(..., 3)`` and Jacobians ``(..., 3, 3)``.

Maps (paper eqs. (19)-(26), docs/method-pose.md §2 and §4)::

    log(Q) = 2 atan2(||v||, w) v/||v||                      (eq. 19, atan2 form)
    exp(η) = [cos(||η||/2), sin(||η||/2) η/||η||]          (eq. 20)
    ω  = J_η η̇,         J_η   = I + α [η]× + β [η]×²       (eqs. 21, 23, k-free)
    η̇  = J_η^† ω,       J_η^† = I - ½ [η]× + γ [η]×²       (eqs. 22, 24, exact inverse)
    ω̇  = J_η η̈ + J̇_η η̇                                     (eq. 25)
    η̈  = J_η^† ω̇ + J̇_η^† ω                                 (eq. 26)

with ``θ = ||η||``, ``α = (1 - cos θ)/θ²``, ``β = (θ - sin θ)/θ³`` and
``γ = 1/θ² - (1 + cos θ)/(2 θ sin θ)``.  Below ``θ < SMALL_ANGLE`` the coefficients
use their Taylor series (docs/method-pose.md §5.1; the threshold is 1 rad rather
than the usual 1e-4, see :data:`SMALL_ANGLE`), so the maps stay accurate to
~1e-12 at and near the identity.  ``J_η^†`` is singular at ``θ = 2π``
(docs/method-pose.md §5.4); keep ``||η|| < π`` in practice.

Implementation: every map is one compiled function (:func:`dmpbench.variants.compiled.jit.jit`)
on a single quaternion, vector or 3x3 matrix held as a tuple of floats (the
``_q_*``, ``_v_*``, ``_m_*`` and ``_s_*`` functions below: no array views or
allocations inside); the public functions validate and broadcast their inputs
and loop the compiled map over the rows in compiled code.  The per-step decoding of
the pose variants (:func:`decode_pose`) is composed of the same compiled maps.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..compiled.jit import jit
from ..interface import FloatArray

#: Below this angle [rad] the Jacobian coefficients use 10-term Taylor series
#: (docs/method-pose.md §5.1).  The usual small-angle threshold of 1e-4 is too
#: low: the closed forms of dα/dθ and dβ/dθ lose up to ~12 digits to
#: cancellation at small angles (measured: relative error ~1e-4 at
#: θ = 1e-4, ~1e-10 at θ = 0.1); at θ = 1 both branches agree to ~2e-12.
SMALL_ANGLE = 1.0
#: Below this norm ``log`` returns 0 and ``exp`` the identity (docs/method-pose.md §2).
_TINY = 1e-16
#: Below this squared norm :func:`inverse` returns 0.
_TINY_NORM2 = 1e-16

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])

_N_SERIES = 10
_BERNOULLI = (1 / 6, -1 / 30, 1 / 42, -1 / 30, 5 / 66, -691 / 2730, 7 / 6, -3617 / 510,
              43867 / 798, -174611 / 330)  # fmt: skip
# Taylor coefficients in θ² (index k multiplies θ^(2k)):
#   α = Σ (-1)^k θ^2k/(2k+2)!,  β = Σ (-1)^k θ^2k/(2k+3)!,  γ = Σ (-1)^k B_(2k+2) θ^2k/(2k+2)!
_SER_ALPHA = np.array([(-1) ** k / math.factorial(2 * k + 2) for k in range(_N_SERIES)])
_SER_BETA = np.array([(-1) ** k / math.factorial(2 * k + 3) for k in range(_N_SERIES)])
_SER_GAMMA = np.array(
    [(-1) ** k * _BERNOULLI[k] / math.factorial(2 * k + 2) for k in range(_N_SERIES)]
)
#: The three series side by side (columns α, β, γ), and the coefficients ``2k c_k`` of their
#: θ-derivatives, one row per power of θ² (rows reversed for Horner).
_SER = np.stack([_SER_ALPHA, _SER_BETA, _SER_GAMMA], axis=-1)[::-1].copy()
_SER_D = (np.stack([_SER_ALPHA, _SER_BETA, _SER_GAMMA], axis=-1)[1:]
          * (2.0 * np.arange(1, _N_SERIES))[:, None])[::-1].copy()  # fmt: skip


# --------------------------------------------------------------------------- #
# the compiled maps on one element
# --------------------------------------------------------------------------- #
# Quaternions are 4-tuples (w, x, y, z), vectors 3-tuples and 3x3 matrices row-major
# 9-tuples of floats: plain values in registers, no array views or allocations.
_EYE3 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
Q4 = tuple[float, float, float, float]
V3 = tuple[float, float, float]


@jit
def _r3(a: FloatArray) -> V3:
    """The 3-vector ``a`` as a tuple."""
    return a[0], a[1], a[2]


@jit
def _r4(a: FloatArray) -> Q4:
    """The quaternion ``a`` as a tuple."""
    return a[0], a[1], a[2], a[3]


@jit
def _w3(out: FloatArray, t: V3) -> None:
    """``out[:] = t`` for a 3-vector."""
    out[0], out[1], out[2] = t


@jit
def _w4(out: FloatArray, t: Q4) -> None:
    """``out[:] = t`` for a quaternion."""
    out[0], out[1], out[2], out[3] = t


@jit
def _w33(out: FloatArray, m: tuple[float, ...]) -> None:
    """``out[:, :] = m`` for a row-major 3x3 tuple ``m``."""
    for i in range(3):
        for j in range(3):
            out[i, j] = m[3 * i + j]


@jit
def _q_scale(c: float, a: tuple[float, ...]) -> Q4:
    """``c a`` of a quaternion."""
    return c * a[0], c * a[1], c * a[2], c * a[3]


@jit
def _q_add(a: tuple[float, ...], b: tuple[float, ...]) -> Q4:
    """``a + b`` of quaternions."""
    return a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]


@jit
def _q_product(a: tuple[float, ...], b: tuple[float, ...]) -> Q4:
    """``a * b = [w1 w2 - v1·v2, w1 v2 + w2 v1 + v1 × v2]`` (docs/method-pose.md §1)."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (
        w1 * w2 - (x1 * x2 + y1 * y2 + z1 * z2),
        w1 * x2 + w2 * x1 + (y1 * z2 - z1 * y2),
        w1 * y2 + w2 * y1 + (z1 * x2 - x1 * z2),
        w1 * z2 + w2 * z1 + (x1 * y2 - y1 * x2),
    )


@jit
def _q_conjugate(a: tuple[float, ...]) -> Q4:
    """``Q̄ = [w, -v]``."""
    return a[0], -a[1], -a[2], -a[3]


@jit
def _q_inverse(a: tuple[float, ...]) -> Q4:
    """``Q^-1 = Q̄ / ||Q||²``, and 0 where ``||Q||² < 1e-16`` (docs/method-pose.md §1)."""
    n2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3]
    if n2 < _TINY_NORM2:
        return 0.0, 0.0, 0.0, 0.0
    return a[0] / n2, -a[1] / n2, -a[2] / n2, -a[3] / n2


@jit
def _q_align(a: tuple[float, ...], ref: tuple[float, ...]) -> Q4:
    """``-a`` if ``a · ref < 0``, else ``a`` (docs/method-pose.md §5.2)."""
    dot = a[0] * ref[0] + a[1] * ref[1] + a[2] * ref[2] + a[3] * ref[3]
    return _q_scale(-1.0 if dot < 0.0 else 1.0, a)


@jit
def _q_diff(a: tuple[float, ...], b: tuple[float, ...]) -> Q4:
    """``Q1 * Q2^-1`` with ``Q2 -> -Q2`` where ``Q1 · Q2 < 0`` (the shortest rotation, §2)."""
    return _q_product(a, _q_inverse(_q_align(b, a)))


@jit
def _q_log(q: tuple[float, ...]) -> V3:
    """``log(Q) = θ v/||v||`` with ``θ = 2 atan2(||v||, w)`` (eq. (19)).

    0 if ``||v|| <= 1e-16`` (docs/method-pose.md §2).
    """
    nv = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    theta = 2.0 * math.atan2(nv, q[0])
    scale = theta / nv if nv > _TINY else 0.0
    return scale * q[1], scale * q[2], scale * q[3]


@jit
def _q_exp(e: tuple[float, ...]) -> Q4:
    """``exp(η) = [cos(θ/2), sin(θ/2) η/θ]`` with ``θ = ||η||`` (eq. (20)).

    The identity if ``θ <= 1e-16`` (docs/method-pose.md §2).
    """
    theta = _v_norm(e)
    if theta > _TINY:
        half = 0.5 * theta
        scale = math.sin(half) / theta
        w = math.cos(half)
    else:
        scale = 0.5
        w = 1.0
    return w, scale * e[0], scale * e[1], scale * e[2]


@jit
def _v_norm(v: tuple[float, ...]) -> float:
    """``||v||`` of a 3-vector."""
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@jit
def _v_add(a: tuple[float, ...], b: tuple[float, ...]) -> V3:
    """``a + b`` of 3-vectors."""
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


@jit
def _s_coefficients(theta: float) -> tuple[float, float, float, float, float]:
    """``(α, β, γ, dα/dθ, dβ/dθ)`` at ``θ`` (docs/method-pose.md §4.1, §4.3, §5.1).

    ``α = (1 - cos θ)/θ²``, ``β = (θ - sin θ)/θ³``, ``γ = 1/θ² - cot(θ/2)/(2θ)``,
    ``dα/dθ = (θ sin θ - 2(1 - cos θ))/θ³``, ``dβ/dθ = (θ(1 - cos θ) - 3(θ - sin θ))/θ⁴``
    with ``1 - cos θ = 2 sin²(θ/2)``; below :data:`SMALL_ANGLE` their 10-term Taylor
    series in ``θ²`` (Horner; the derivatives ``Σ 2k c_k θ^(2k-1)``).
    """
    if theta < SMALL_ANGLE:
        q = theta * theta
        va, vb, vg = _SER[0, 0], _SER[0, 1], _SER[0, 2]
        for r in range(1, _SER.shape[0]):
            va = va * q + _SER[r, 0]
            vb = vb * q + _SER[r, 1]
            vg = vg * q + _SER[r, 2]
        da, db = _SER_D[0, 0], _SER_D[0, 1]
        for r in range(1, _SER_D.shape[0]):
            da = da * q + _SER_D[r, 0]
            db = db * q + _SER_D[r, 1]
        return va, vb, vg, da * theta, db * theta
    t = theta
    t2 = t * t
    t3 = math.pow(t, 3.0)
    s = math.sin(t)
    sh = math.sin(0.5 * t)
    one_m_c = 2.0 * sh * sh
    alpha = one_m_c / t2
    beta = (t - s) / t3
    gamma = 1.0 / t2 - 0.5 * (math.cos(0.5 * t) / sh) / t
    d_alpha = (t * s - 2.0 * one_m_c) / t3
    d_beta = (t * one_m_c - 3.0 * (t - s)) / (t3 * t)
    return alpha, beta, gamma, d_alpha, d_beta


@jit
def _m_skew(v: tuple[float, ...]) -> tuple[float, ...]:
    """``[v]×`` (row-major 3x3), ``[v]× x = v × x``."""
    return 0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0


@jit
def _m_scale(c: float, a: tuple[float, ...]) -> tuple[float, ...]:
    """``c a`` of a 3x3 matrix."""
    return (c * a[0], c * a[1], c * a[2], c * a[3], c * a[4], c * a[5],
            c * a[6], c * a[7], c * a[8])  # fmt: skip


@jit
def _m_add(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, ...]:
    """``a + b`` of 3x3 matrices."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4], a[5] + b[5],
            a[6] + b[6], a[7] + b[7], a[8] + b[8])  # fmt: skip


@jit
def _m_matmul(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, ...]:
    """``a b`` of 3x3 matrices (each entry ``Σ_k a_ik b_kj``, k in order)."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6],
        a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
        a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6],
        a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )


@jit
def _m_matvec(m: tuple[float, ...], x: tuple[float, ...]) -> V3:
    """``m x`` of a 3x3 matrix and a 3-vector."""
    return (
        m[0] * x[0] + m[1] * x[1] + m[2] * x[2],
        m[3] * x[0] + m[4] * x[1] + m[5] * x[2],
        m[6] * x[0] + m[7] * x[1] + m[8] * x[2],
    )


@jit
def _m_jacobian(e: tuple[float, ...]) -> tuple[float, ...]:
    """``J_η = I + α [η]× + β [η]×²`` (eq. (23), k-free; ``ω = J_η η̇``)."""
    a, b, _, _, _ = _s_coefficients(_v_norm(e))
    K = _m_skew(e)
    return _m_add(_m_add(_EYE3, _m_scale(a, K)), _m_scale(b, _m_matmul(K, K)))


@jit
def _m_jacobian_inv(e: tuple[float, ...]) -> tuple[float, ...]:
    """``J_η^† = I - ½ [η]× + γ [η]×²`` (eq. (24), k-free; the exact inverse of ``J_η``)."""
    g = _s_coefficients(_v_norm(e))[2]
    K = _m_skew(e)
    return _m_add(_m_add(_EYE3, _m_scale(-0.5, K)), _m_scale(g, _m_matmul(K, K)))


@jit
def _m_jacobian_dot(e: tuple[float, ...], de: tuple[float, ...]) -> tuple[float, ...]:
    """``J̇_η = α̇ [η]× + α [η̇]× + β̇ [η]×² + β ([η̇]× [η]× + [η]× [η̇]×)``.

    docs/method-pose.md §4.3: ``α̇ = θ̇ dα/dθ``, ``β̇ = θ̇ dβ/dθ`` with ``θ̇ = ηᵀη̇/θ``
    (0 at ``θ = 0``).
    """
    theta = _v_norm(e)
    th_dot = (e[0] * de[0] + e[1] * de[1] + e[2] * de[2]) / theta if theta > 0.0 else 0.0
    a, b, _, da, db = _s_coefficients(theta)
    K, dK = _m_skew(e), _m_skew(de)
    out = _m_add(_m_scale(da * th_dot, K), _m_scale(a, dK))
    out = _m_add(out, _m_scale(db * th_dot, _m_matmul(K, K)))
    return _m_add(out, _m_scale(b, _m_add(_m_matmul(dK, K), _m_matmul(K, dK))))


@jit
def _m_jacobian_inv_dot(e: tuple[float, ...], de: tuple[float, ...]) -> tuple[float, ...]:
    """``J̇_η^† = -J_η^† J̇_η J_η^†`` (eq. (28), the derivative of the inverse)."""
    Ji = _m_jacobian_inv(e)
    return _m_matmul(_m_matmul(_m_scale(-1.0, Ji), _m_jacobian_dot(e, de)), Ji)


@jit
def _q_log_to_quat_state(
    e: tuple[float, ...], de: tuple[float, ...], dde: tuple[float, ...], q0: tuple[float, ...]
) -> tuple[Q4, V3, V3]:
    """``(η, η̇, η̈) -> (Q, ω, ω̇)``: ``Q = exp(η) * Q_0``, ``ω = J_η η̇``, ``ω̇ = J_η η̈ + J̇_η η̇``.

    Eqs. (20), (21), (25); docs/method-pose.md §3.
    """
    J = _m_jacobian(e)
    q = _q_product(_q_exp(e), q0)
    dw = _v_add(_m_matvec(J, dde), _m_matvec(_m_jacobian_dot(e, de), de))
    return q, _m_matvec(J, de), dw


@jit
def _q_quat_to_log_state(
    q: tuple[float, ...], w: tuple[float, ...], dw: tuple[float, ...], q0: tuple[float, ...]
) -> tuple[V3, V3, V3]:
    """``(Q, ω, ω̇) -> (η, η̇, η̈)``: ``η = logdiff(Q, Q_0)``, ``η̇ = J^† ω``, ``η̈ = J^† ω̇ + J̇^† ω``.

    Eqs. (22), (26) with ``J = J_η``; ``J̇^†`` is evaluated at ``η̇`` (docs/method-pose.md §4.3).
    """
    e = _q_log(_q_diff(q, q0))
    Ji = _m_jacobian_inv(e)
    de = _m_matvec(Ji, w)
    return e, de, _v_add(_m_matvec(Ji, dw), _m_matvec(_m_jacobian_inv_dot(e, de), w))


@jit
def _q_derivatives(
    q: tuple[float, ...], w: tuple[float, ...], dw: tuple[float, ...]
) -> tuple[Q4, Q4]:
    """``Q̇ = ½ [0, ω] * Q`` and ``Q̈ = ½ [0, ω̇] * Q + ½ [0, ω] * Q̇`` (docs/method-pose.md §1)."""
    pw = (0.0, w[0], w[1], w[2])
    dq = _q_scale(0.5, _q_product(pw, q))
    pdw = (0.0, dw[0], dw[1], dw[2])
    ddq = _q_add(_q_scale(0.5, _q_product(pdw, q)), _q_scale(0.5, _q_product(pw, dq)))
    return dq, ddq


@jit
def _q_rate(q: tuple[float, ...], q_rate: tuple[float, ...]) -> V3:
    """``2 vec(Q̇ * Q̄)`` (``ω`` from ``Q̇``, or ``ω̇`` from ``Q̈``; docs/method-pose.md §1)."""
    c = _q_product(q_rate, _q_conjugate(q))
    return 2.0 * c[1], 2.0 * c[2], 2.0 * c[3]


@jit
def decode_pose(
    p: FloatArray,
    dp: FloatArray,
    ddp: FloatArray,
    e: FloatArray,
    de: FloatArray,
    dde: FloatArray,
    q0: FloatArray,
    out: FloatArray,
) -> None:
    """One pose state from the position state ``(p, ṗ, p̈)`` (k,) and the log state ``(η, η̇, η̈)``.

    ``out`` (3 (k + 4) + 6,) receives ``[p, Q | ṗ, Q̇ | p̈, Q̈ | ω | ω̇]`` with
    ``Q = exp(η) * Q_0``, ``ω = J_η η̇``, ``ω̇ = J_η η̈ + J̇_η η̇`` (eqs. (20), (21),
    (25)) and ``Q̇ = ½ [0, ω] * Q``, ``Q̈ = ½ [0, ω̇] * Q + ½ [0, ω] * Q̇``
    (docs/method-pose.md §3); ``k = 0`` decodes an orientation alone.

    Parameters
    ----------
    p, dp, ddp : numpy.ndarray, shape (k,)
        Position, velocity and acceleration of the position part.
    e, de, dde : numpy.ndarray, shape (3,)
        ``η = log(Q * Q̄_0)`` and its time derivatives.
    q0 : numpy.ndarray, shape (4,)
        The reference orientation ``Q_0``.
    out : numpy.ndarray, shape (3 (k + 4) + 6,)
        Receives the pose state (C-contiguous float64; not checked).
    """
    k = p.shape[0]
    n = k + 4
    for i in range(k):
        out[i] = p[i]
        out[n + i] = dp[i]
        out[2 * n + i] = ddp[i]
    q, w, dw = _q_log_to_quat_state(_r3(e), _r3(de), _r3(dde), _r4(q0))
    dq, ddq = _q_derivatives(q, w, dw)
    out[k], out[k + 1], out[k + 2], out[k + 3] = q
    out[n + k], out[n + k + 1], out[n + k + 2], out[n + k + 3] = dq
    m = 2 * n + k
    out[m], out[m + 1], out[m + 2], out[m + 3] = ddq
    m = 3 * n
    out[m], out[m + 1], out[m + 2] = w
    out[m + 3], out[m + 4], out[m + 5] = dw


# --------------------------------------------------------------------------- #
# the compiled loops over rows (the vectorised public functions)
# --------------------------------------------------------------------------- #
@jit
def _rows_product(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_q_product`."""
    for m in range(out.shape[0]):
        _w4(out[m], _q_product(_r4(a[m]), _r4(b[m])))


@jit
def _rows_conjugate(a: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_q_conjugate`."""
    for m in range(out.shape[0]):
        _w4(out[m], _q_conjugate(_r4(a[m])))


@jit
def _rows_inverse(a: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_q_inverse`."""
    for m in range(out.shape[0]):
        _w4(out[m], _q_inverse(_r4(a[m])))


@jit
def _rows_normalize(a: FloatArray, out: FloatArray) -> float:
    """``out = a / ||a||`` row-wise; returns the smallest norm (``inf`` for no rows)."""
    smallest = np.inf
    for m in range(out.shape[0]):
        r = _r4(a[m])
        nrm = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3])
        smallest = min(smallest, nrm)
        _w4(out[m], (r[0] / nrm, r[1] / nrm, r[2] / nrm, r[3] / nrm))
    return smallest


@jit
def _rows_align(a: FloatArray, ref: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_q_align`."""
    for m in range(out.shape[0]):
        _w4(out[m], _q_align(_r4(a[m]), _r4(ref[m])))


@jit
def _rows_diff(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_q_diff`."""
    for m in range(out.shape[0]):
        _w4(out[m], _q_diff(_r4(a[m]), _r4(b[m])))


@jit
def _rows_logdiff(a: FloatArray, b: FloatArray, out: FloatArray) -> None:
    """Row-wise ``log(diff(a, b))`` (:func:`_q_diff`, :func:`_q_log`)."""
    for m in range(out.shape[0]):
        _w3(out[m], _q_log(_q_diff(_r4(a[m]), _r4(b[m]))))


@jit
def _rows_log(q: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_q_log`."""
    for m in range(out.shape[0]):
        _w3(out[m], _q_log(_r4(q[m])))


@jit
def _rows_exp(e: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_q_exp`."""
    for m in range(out.shape[0]):
        _w4(out[m], _q_exp(_r3(e[m])))


@jit
def _rows_unwrap(q: FloatArray, out: FloatArray) -> None:
    """``out_j = ±q_j``, flipped wherever ``q_j · q_(j-1) < 0`` (docs/method-pose.md §5.2)."""
    sign = 1.0
    for j in range(out.shape[0]):
        a = _r4(q[j])
        if j > 0:
            b = _r4(q[j - 1])
            if a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0:
                sign = -sign
        _w4(out[j], _q_scale(sign, a))


@jit
def _rows_coefficients(theta: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_s_coefficients` into the columns of ``out`` (M, 5)."""
    for m in range(theta.shape[0]):
        out[m, 0], out[m, 1], out[m, 2], out[m, 3], out[m, 4] = _s_coefficients(theta[m])


@jit
def _rows_skew(v: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_m_skew`."""
    for m in range(out.shape[0]):
        _w33(out[m], _m_skew(_r3(v[m])))


@jit
def _rows_jacobian(e: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_m_jacobian`."""
    for m in range(out.shape[0]):
        _w33(out[m], _m_jacobian(_r3(e[m])))


@jit
def _rows_jacobian_inv(e: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_m_jacobian_inv`."""
    for m in range(out.shape[0]):
        _w33(out[m], _m_jacobian_inv(_r3(e[m])))


@jit
def _rows_jacobian_dot(e: FloatArray, de: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_m_jacobian_dot`."""
    for m in range(out.shape[0]):
        _w33(out[m], _m_jacobian_dot(_r3(e[m]), _r3(de[m])))


@jit
def _rows_jacobian_inv_dot(e: FloatArray, de: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_m_jacobian_inv_dot`."""
    for m in range(out.shape[0]):
        _w33(out[m], _m_jacobian_inv_dot(_r3(e[m]), _r3(de[m])))


@jit
def _rows_log_to_quat_state(
    e: FloatArray,
    de: FloatArray,
    dde: FloatArray,
    q0: FloatArray,
    q: FloatArray,
    w: FloatArray,
    dw: FloatArray,
) -> None:
    """Row-wise :func:`_q_log_to_quat_state`."""
    for m in range(q.shape[0]):
        qm, wm, dwm = _q_log_to_quat_state(_r3(e[m]), _r3(de[m]), _r3(dde[m]), _r4(q0[m]))
        _w4(q[m], qm)
        _w3(w[m], wm)
        _w3(dw[m], dwm)


@jit
def _rows_quat_to_log_state(
    q: FloatArray,
    w: FloatArray,
    dw: FloatArray,
    q0: FloatArray,
    e: FloatArray,
    de: FloatArray,
    dde: FloatArray,
) -> None:
    """Row-wise :func:`_q_quat_to_log_state`."""
    for m in range(e.shape[0]):
        em, dem, ddem = _q_quat_to_log_state(_r4(q[m]), _r3(w[m]), _r3(dw[m]), _r4(q0[m]))
        _w3(e[m], em)
        _w3(de[m], dem)
        _w3(dde[m], ddem)


@jit
def _rows_derivatives(
    q: FloatArray, w: FloatArray, dw: FloatArray, dq: FloatArray, ddq: FloatArray
) -> None:
    """Row-wise :func:`_q_derivatives`."""
    for m in range(dq.shape[0]):
        dqm, ddqm = _q_derivatives(_r4(q[m]), _r3(w[m]), _r3(dw[m]))
        _w4(dq[m], dqm)
        _w4(ddq[m], ddqm)


@jit
def _rows_rate(q: FloatArray, q_rate: FloatArray, out: FloatArray) -> None:
    """Row-wise :func:`_q_rate`."""
    for m in range(out.shape[0]):
        _w3(out[m], _q_rate(_r4(q[m]), _r4(q_rate[m])))


# --------------------------------------------------------------------------- #
# validation and broadcasting
# --------------------------------------------------------------------------- #
def _arr(x: ArrayLike, last: int, name: str) -> FloatArray:
    a = np.asarray(x, dtype=float)
    if a.shape[-1:] != (last,):
        raise ValueError(f"{name} must have shape (..., {last}), got {a.shape}")
    return a


def _rows(*arrays: FloatArray) -> tuple[tuple[int, ...], list[FloatArray]]:
    """The common leading shape and each array as C-contiguous writable rows ``(M, last)``.

    Leading axes broadcast as in numpy; an array that is already contiguous,
    writable and of the common shape is reshaped without a copy.
    """
    shapes = [a.shape[:-1] for a in arrays]
    lead = shapes[0]
    if any(s != lead for s in shapes[1:]):
        lead = np.broadcast_shapes(*shapes)
    rows = []
    for a in arrays:
        if a.shape[:-1] != lead:
            a = np.broadcast_to(a, lead + a.shape[-1:])
        if not (a.flags.c_contiguous and a.flags.writeable):
            a = np.array(a, order="C")
        rows.append(a.reshape(-1, a.shape[-1]))
    return lead, rows


def _empty(lead: tuple[int, ...], *tail: int) -> tuple[FloatArray, FloatArray]:
    """An output of shape ``lead + tail`` and its rows ``(M, *tail)``."""
    out = np.empty(lead + tail)
    return out, out.reshape((-1, *tail))


# --------------------------------------------------------------------------- #
# algebra
# --------------------------------------------------------------------------- #
def product(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """Quaternion product ``Q1 * Q2`` (docs/method-pose.md §1), broadcasting over leading axes.

    Parameters
    ----------
    q1, q2 : array_like, shape (..., 4)
        Quaternions ``[w, x, y, z]``.

    Returns
    -------
    numpy.ndarray, shape (..., 4)
    """
    lead, (a, b) = _rows(_arr(q1, 4, "q1"), _arr(q2, 4, "q2"))
    out, rows = _empty(lead, 4)
    _rows_product(a, b, rows)
    return out


def conjugate(q: ArrayLike) -> FloatArray:
    """Conjugate ``Q̄ = [w, -v]`` of quaternions ``(..., 4)``."""
    lead, (a,) = _rows(_arr(q, 4, "q"))
    out, rows = _empty(lead, 4)
    _rows_conjugate(a, rows)
    return out


def inverse(q: ArrayLike) -> FloatArray:
    """Inverse ``Q^-1 = Q̄ / ||Q||²`` of a general quaternion (0 where ``||Q||² < 1e-16``)."""
    lead, (a,) = _rows(_arr(q, 4, "q"))
    out, rows = _empty(lead, 4)
    _rows_inverse(a, rows)
    return out


def normalize(q: ArrayLike, name: str = "quaternion") -> FloatArray:
    """Return ``q / ||q||`` row-wise.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Quaternions.
    name : str
        Named in the error messages.

    Raises
    ------
    ValueError
        For a wrong shape, non-finite values or a (near) zero norm (< 1e-12).
    """
    a = _arr(q, 4, name)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    lead, (rows_in,) = _rows(a)
    out, rows = _empty(lead, 4)
    if _rows_normalize(rows_in, rows) < 1e-12:
        raise ValueError(f"{name} has (near) zero norm and is not a rotation")
    return out


def log(q: ArrayLike) -> FloatArray:
    """Quaternion logarithm (eq. (19), atan2 form): the rotation vector ``θ k``, ``||·|| = θ``.

    ``θ = 2 atan2(||v||, w)`` is in ``[0, 2π]``; apply :func:`diff` (hemisphere
    selection) first to get the shortest rotation.
    """
    lead, (a,) = _rows(_arr(q, 4, "q"))
    out, rows = _empty(lead, 3)
    _rows_log(a, rows)
    return out


def exp(eta: ArrayLike) -> FloatArray:
    """Quaternion exponential (eq. (20)): ``[cos(θ/2), sin(θ/2) η/θ]`` with ``θ = ||η||``."""
    lead, (e,) = _rows(_arr(eta, 3, "eta"))
    out, rows = _empty(lead, 4)
    _rows_exp(e, rows)
    return out


def align(q: ArrayLike, ref: ArrayLike) -> FloatArray:
    """Flip ``q`` to ``-q`` where ``q · ref < 0`` (sign alignment).

    See docs/method-pose.md §3 and §5.2.
    """
    lead, (a, r) = _rows(_arr(q, 4, "q"), _arr(ref, 4, "ref"))
    out, rows = _empty(lead, 4)
    _rows_align(a, r, rows)
    return out


def diff(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """``Q1 * Q2^-1`` after replacing ``Q2`` by ``-Q2`` when ``Q1 · Q2 < 0``.

    The result has ``w >= 0``, i.e. it is the shortest relative rotation
    (docs/method-pose.md §2).
    """
    lead, (a, b) = _rows(_arr(q1, 4, "q1"), _arr(q2, 4, "q2"))
    out, rows = _empty(lead, 4)
    _rows_diff(a, b, rows)
    return out


def logdiff(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """``log(diff(Q1, Q2))``: the shortest rotation vector from ``Q2`` to ``Q1`` (norm ≤ π)."""
    lead, (a, b) = _rows(_arr(q1, 4, "q1"), _arr(q2, 4, "q2"))
    out, rows = _empty(lead, 3)
    _rows_logdiff(a, b, rows)
    return out


def angle(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """Rotation angle [rad] between two orientations, in ``[0, π]`` (sign-invariant)."""
    return np.linalg.norm(logdiff(q1, q2), axis=-1)


def unwrap(q: ArrayLike) -> FloatArray:
    """Make a quaternion sequence ``(m, 4)`` sign-continuous: ``Q_j · Q_{j-1} >= 0``.

    See docs/method-pose.md §5.2.

    Raises
    ------
    ValueError
        Unless ``q`` has shape ``(m, 4)``.
    """
    a = _arr(q, 4, "q")
    if a.ndim != 2:
        raise ValueError(f"unwrap expects a sequence of shape (m, 4), got {a.shape}")
    lead, (rows_in,) = _rows(a)
    out, rows = _empty(lead, 4)
    _rows_unwrap(rows_in, rows)
    return out


def log_sequence(q: ArrayLike, q0: ArrayLike) -> FloatArray:
    """Encode a demonstrated sequence as ``y_j = log(Q_j * Q̄_0)`` continuously.

    See docs/method-pose.md §3 and §5.2.

    The sequence is unwrapped (sign-continuous, starting on the hemisphere of
    ``Q_0``) and the per-sample hemisphere flip is skipped, so ``y`` stays
    continuous even when the motion rotates by more than π from ``Q_0``.

    Parameters
    ----------
    q : array_like, shape (m, 4)
        Unit quaternions.
    q0 : array_like, shape (4,)
        Reference orientation (usually ``q[0]``).

    Returns
    -------
    numpy.ndarray, shape (m, 3)
    """
    q0 = normalize(q0, "q0")
    seq = unwrap(normalize(q, "quaternions"))
    if float(seq[0] @ q0) < 0.0:
        seq = -seq
    return log(product(seq, conjugate(q0)))


# --------------------------------------------------------------------------- #
# Jacobians
# --------------------------------------------------------------------------- #
def skew(v: ArrayLike) -> FloatArray:
    """The skew-symmetric matrix ``[v]×`` (..., 3, 3) with ``[v]× x = v × x``."""
    lead, (a,) = _rows(_arr(v, 3, "v"))
    out, rows = _empty(lead, 3, 3)
    _rows_skew(a, rows)
    return out


def _coefficients(
    theta: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """``α, β, γ, dα/dθ, dβ/dθ`` at angles ``theta`` (any shape); see :func:`_s_coefficients`."""
    th = np.asarray(theta, dtype=float)
    out = np.empty((th.size, 5))
    _rows_coefficients(np.array(th, order="C").reshape(-1), out)
    a, b, g, da, db = (out[:, k].reshape(th.shape) for k in range(5))
    return a, b, g, da, db


def jacobian(eta: ArrayLike) -> FloatArray:
    """``J_η`` of eq. (23), k-free: ``I + α [η]× + β [η]×²`` (``ω = J_η η̇``), shape (..., 3, 3)."""
    lead, (e,) = _rows(_arr(eta, 3, "eta"))
    out, rows = _empty(lead, 3, 3)
    _rows_jacobian(e, rows)
    return out


def jacobian_inv(eta: ArrayLike) -> FloatArray:
    """``J_η^†`` of eq. (24), k-free: ``I - ½ [η]× + γ [η]×²`` (the exact inverse of ``J_η``)."""
    lead, (e,) = _rows(_arr(eta, 3, "eta"))
    out, rows = _empty(lead, 3, 3)
    _rows_jacobian_inv(e, rows)
    return out


def jacobian_dot(eta: ArrayLike, eta_dot: ArrayLike) -> FloatArray:
    """``J̇_η`` (eq. (27), k-free form of docs/method-pose.md §4.3).

    ``J̇_η = α̇ [η]× + α [η̇]× + β̇ [η]×² + β ([η̇]× [η]× + [η]× [η̇]×)``, ``θ̇ = ηᵀη̇/θ``.
    """
    lead, (e, de) = _rows(_arr(eta, 3, "eta"), _arr(eta_dot, 3, "eta_dot"))
    out, rows = _empty(lead, 3, 3)
    _rows_jacobian_dot(e, de, rows)
    return out


def jacobian_inv_dot(eta: ArrayLike, eta_dot: ArrayLike) -> FloatArray:
    """``J̇_η^†`` (eq. (28)), evaluated as ``-J_η^† J̇_η J_η^†``.

    This is exactly the derivative of the inverse (``J^† J = I``) and equals
    the k-free ``-½ [η̇]× + γ̇ [η]×² + γ ([η̇]× [η]× + [η]× [η̇]×)``; unlike the
    closed form of ``γ̇`` (a difference of terms ~1/θ³) it has no cancellation.
    To evaluate ``J̇^† ω`` when only ``ω`` is known, pass ``η̇ = J^† ω`` (docs/method-pose.md §4.3).
    """
    lead, (e, de) = _rows(_arr(eta, 3, "eta"), _arr(eta_dot, 3, "eta_dot"))
    out, rows = _empty(lead, 3, 3)
    _rows_jacobian_inv_dot(e, de, rows)
    return out


# --------------------------------------------------------------------------- #
# state mappings
# --------------------------------------------------------------------------- #
def log_to_quat_state(
    eta: ArrayLike, eta_dot: ArrayLike, eta_ddot: ArrayLike, q0: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(η, η̇, η̈) -> (Q, ω, ω̇)`` with ``η = log(Q * Q̄_0)`` (eqs. (20), (21), (25)).

    See docs/method-pose.md §3.

    ``Q = exp(η) * Q_0``, ``ω = J_η η̇``, ``ω̇ = J_η η̈ + J̇_η η̇`` (right-multiplying
    by the constant ``Q_0`` leaves the spatial angular velocity unchanged).

    Parameters
    ----------
    eta, eta_dot, eta_ddot : array_like, shape (..., 3)
        Log state.
    q0 : array_like, shape (..., 4)
        Reference orientation.

    Returns
    -------
    tuple of numpy.ndarray
        ``Q`` (..., 4), ``ω`` and ``ω̇`` (..., 3).
    """
    lead, (e, de, dde, r) = _rows(
        _arr(eta, 3, "eta"),
        _arr(eta_dot, 3, "eta_dot"),
        _arr(eta_ddot, 3, "eta_ddot"),
        _arr(q0, 4, "q0"),
    )
    q, q_rows = _empty(lead, 4)
    w, w_rows = _empty(lead, 3)
    dw, dw_rows = _empty(lead, 3)
    _rows_log_to_quat_state(e, de, dde, r, q_rows, w_rows, dw_rows)
    return q, w, dw


def quat_to_log_state(
    q: ArrayLike, omega: ArrayLike, omega_dot: ArrayLike, q0: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(Q, ω, ω̇) -> (η, η̇, η̈)``: ``η = logdiff(Q, Q_0)``, eqs. (22), (26).

    See docs/method-pose.md §3.

    ``η̇ = J_η^† ω`` and ``η̈ = J_η^† ω̇ + J̇_η^† ω`` (with ``J̇^†`` evaluated at ``η̇``).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Orientation.
    omega, omega_dot : array_like, shape (..., 3)
        Spatial angular velocity and acceleration.
    q0 : array_like, shape (..., 4)
        Reference orientation.

    Returns
    -------
    tuple of numpy.ndarray
        ``η``, ``η̇`` and ``η̈``, each (..., 3).
    """
    lead, (a, w, dw, r) = _rows(
        _arr(q, 4, "q1"),
        _arr(omega, 3, "omega"),
        _arr(omega_dot, 3, "omega_dot"),
        _arr(q0, 4, "q2"),
    )
    e, e_rows = _empty(lead, 3)
    de, de_rows = _empty(lead, 3)
    dde, dde_rows = _empty(lead, 3)
    _rows_quat_to_log_state(a, w, dw, r, e_rows, de_rows, dde_rows)
    return e, de, dde


def quat_derivatives(
    q: ArrayLike, omega: ArrayLike, omega_dot: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """``(Q̇, Q̈)`` from ``(Q, ω, ω̇)``: ``Q̇ = ½ [0,ω] * Q``, ``Q̈ = ½ [0,ω̇] * Q + ½ [0,ω] * Q̇``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Orientation.
    omega, omega_dot : array_like, shape (..., 3)
        Spatial angular velocity and acceleration.

    Returns
    -------
    tuple of numpy.ndarray
        ``Q̇`` and ``Q̈``, each (..., 4).
    """
    lead, (a, w, dw) = _rows(
        _arr(q, 4, "q"), _arr(omega, 3, "omega"), _arr(omega_dot, 3, "omega_dot")
    )
    dq, dq_rows = _empty(lead, 4)
    ddq, ddq_rows = _empty(lead, 4)
    _rows_derivatives(a, w, dw, dq_rows, ddq_rows)
    return dq, ddq


def angular_velocity(q: ArrayLike, q_dot: ArrayLike) -> FloatArray:
    """Spatial angular velocity ``ω = 2 vec(Q̇ * Q̄)`` (docs/method-pose.md §1), shape (..., 3)."""
    lead, (a, da) = _rows(_arr(q, 4, "q"), _arr(q_dot, 4, "q_dot"))
    out, rows = _empty(lead, 3)
    _rows_rate(a, da, rows)
    return out


def angular_acceleration(q: ArrayLike, q_ddot: ArrayLike) -> FloatArray:
    """``ω̇ = 2 vec(Q̈ * Q̄)`` (the term ``Q̇ * conj(Q̇) = ||Q̇||²`` is real), shape (..., 3)."""
    lead, (a, dda) = _rows(_arr(q, 4, "q"), _arr(q_ddot, 4, "q_ddot"))
    out, rows = _empty(lead, 3)
    _rows_rate(a, dda, rows)
    return out
