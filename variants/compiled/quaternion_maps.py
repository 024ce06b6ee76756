"""The compiled unit-quaternion maps, each written once (docs/method-pose.md §1-§4).

Every map is one compiled function on a single quaternion, vector or 3x3 matrix held
as a tuple of floats (``q_*``, ``v_*``, ``m_*``, ``s_*``: plain values, no array
views or allocations).  :mod:`.quaternion_rows` applies them row-wise and composes
them into the per-cycle pose decoding.

The conventions and the closed forms are those of
:mod:`dmpbench.variants.core.quaternion`, which validates the inputs and documents
the public maps.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.inputs import FloatArray
from .jit import jit

#: Below this angle [rad] the Jacobian coefficients use 10-term Taylor series
#: (docs/method-pose.md §5.1): the closed forms of dα/dθ and dβ/dθ lose up to ~12
#: digits to cancellation at small angles; at θ = 1 both branches agree to ~2e-12.
SMALL_ANGLE = 1.0
#: Below this norm ``log`` returns 0 and ``exp`` the identity (docs/method-pose.md §2).
_TINY = 1e-16
#: Below this squared norm the inverse is 0.
_TINY_NORM2 = 1e-16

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

# Quaternions are 4-tuples (w, x, y, z), vectors 3-tuples, 3x3 matrices row-major 9-tuples.
_EYE3 = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
Q4 = tuple[float, float, float, float]
V3 = tuple[float, float, float]
T = tuple[float, ...]


@jit
def r3(a: FloatArray) -> V3:
    return a[0], a[1], a[2]


@jit
def r4(a: FloatArray) -> Q4:
    return a[0], a[1], a[2], a[3]


@jit
def put(out: FloatArray, t: T) -> None:
    """``out[:] = t`` for a tuple of any length."""
    for j in range(len(t)):
        out[j] = t[j]


# ------------------------------------------------------------------ algebra (§1, §2)
@jit
def q_scale(c: float, a: T) -> Q4:
    return c * a[0], c * a[1], c * a[2], c * a[3]


@jit
def q_add(a: T, b: T) -> Q4:
    return a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]


@jit
def q_product(a: T, b: T) -> Q4:
    """``a * b = [w1 w2 - v1·v2, w1 v2 + w2 v1 + v1 × v2]``."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (
        w1 * w2 - (x1 * x2 + y1 * y2 + z1 * z2),
        w1 * x2 + w2 * x1 + (y1 * z2 - z1 * y2),
        w1 * y2 + w2 * y1 + (z1 * x2 - x1 * z2),
        w1 * z2 + w2 * z1 + (x1 * y2 - y1 * x2),
    )


@jit
def q_conjugate(a: T) -> Q4:
    return a[0], -a[1], -a[2], -a[3]


@jit
def q_inverse(a: T) -> Q4:
    """``Q̄ / ||Q||²``, and 0 where ``||Q||² < 1e-16``."""
    n2 = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3]
    if n2 < _TINY_NORM2:
        return 0.0, 0.0, 0.0, 0.0
    return a[0] / n2, -a[1] / n2, -a[2] / n2, -a[3] / n2


@jit
def q_align(a: T, ref: T) -> Q4:
    """``-a`` if ``a · ref < 0``, else ``a`` (§5.2)."""
    dot = a[0] * ref[0] + a[1] * ref[1] + a[2] * ref[2] + a[3] * ref[3]
    return q_scale(-1.0 if dot < 0.0 else 1.0, a)


@jit
def q_diff(a: T, b: T) -> Q4:
    """``Q1 * Q2^-1`` with ``Q2 -> -Q2`` where ``Q1 · Q2 < 0`` (the shortest rotation)."""
    return q_product(a, q_inverse(q_align(b, a)))


@jit
def q_log(q: T) -> V3:
    """``θ v/||v||`` with ``θ = 2 atan2(||v||, w)`` (eq. (19)); 0 if ``||v|| <= 1e-16``."""
    nv = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    theta = 2.0 * math.atan2(nv, q[0])
    scale = theta / nv if nv > _TINY else 0.0
    return scale * q[1], scale * q[2], scale * q[3]


@jit
def q_exp(e: T) -> Q4:
    """``[cos(θ/2), sin(θ/2) η/θ]``, ``θ = ||η||`` (eq. (20)); the identity if ``θ <= 1e-16``."""
    theta = v_norm(e)
    if theta > _TINY:
        half = 0.5 * theta
        scale = math.sin(half) / theta
        w = math.cos(half)
    else:
        scale = 0.5
        w = 1.0
    return w, scale * e[0], scale * e[1], scale * e[2]


@jit
def q_logdiff(a: T, b: T) -> V3:
    return q_log(q_diff(a, b))


@jit
def v_norm(v: T) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@jit
def v_add(a: T, b: T) -> V3:
    return a[0] + b[0], a[1] + b[1], a[2] + b[2]


# ------------------------------------------------------------------ Jacobians (§4, §5.1)
@jit
def s_coefficients(theta: float) -> tuple[float, float, float, float, float]:
    """``(α, β, γ, dα/dθ, dβ/dθ)`` at ``θ``; below :data:`SMALL_ANGLE` their Taylor series.

    ``α = (1 - cos θ)/θ²``, ``β = (θ - sin θ)/θ³``, ``γ = 1/θ² - cot(θ/2)/(2θ)``,
    ``dα/dθ = (θ sin θ - 2(1 - cos θ))/θ³``, ``dβ/dθ = (θ(1 - cos θ) - 3(θ - sin θ))/θ⁴``
    with ``1 - cos θ = 2 sin²(θ/2)``; the series in ``θ²`` by Horner (derivatives
    ``Σ 2k c_k θ^(2k-1)``).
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
def m_skew(v: T) -> T:
    """``[v]×``, with ``[v]× x = v × x``."""
    return 0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0


@jit
def m_scale(c: float, a: T) -> T:
    return (c * a[0], c * a[1], c * a[2], c * a[3], c * a[4], c * a[5],
            c * a[6], c * a[7], c * a[8])  # fmt: skip


@jit
def m_add(a: T, b: T) -> T:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4], a[5] + b[5],
            a[6] + b[6], a[7] + b[7], a[8] + b[8])  # fmt: skip


@jit
def m_matmul(a: T, b: T) -> T:
    """``a b`` (each entry ``Σ_k a_ik b_kj``, k in order)."""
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
def m_matvec(m: T, x: T) -> V3:
    return (
        m[0] * x[0] + m[1] * x[1] + m[2] * x[2],
        m[3] * x[0] + m[4] * x[1] + m[5] * x[2],
        m[6] * x[0] + m[7] * x[1] + m[8] * x[2],
    )


@jit
def m_jacobian(e: T) -> T:
    """``J_η = I + α [η]× + β [η]×²`` (eq. (23), k-free)."""
    a, b, _, _, _ = s_coefficients(v_norm(e))
    K = m_skew(e)
    return m_add(m_add(_EYE3, m_scale(a, K)), m_scale(b, m_matmul(K, K)))


@jit
def m_jacobian_inv(e: T) -> T:
    """``J_η^† = I - ½ [η]× + γ [η]×²`` (eq. (24), k-free)."""
    g = s_coefficients(v_norm(e))[2]
    K = m_skew(e)
    return m_add(m_add(_EYE3, m_scale(-0.5, K)), m_scale(g, m_matmul(K, K)))


@jit
def m_jacobian_dot(e: T, de: T) -> T:
    """``α̇ [η]× + α [η̇]× + β̇ [η]×² + β ([η̇]× [η]× + [η]× [η̇]×)``, ``θ̇ = ηᵀη̇/θ`` (§4.3)."""
    theta = v_norm(e)
    th_dot = (e[0] * de[0] + e[1] * de[1] + e[2] * de[2]) / theta if theta > 0.0 else 0.0
    a, b, _, da, db = s_coefficients(theta)
    K, dK = m_skew(e), m_skew(de)
    out = m_add(m_scale(da * th_dot, K), m_scale(a, dK))
    out = m_add(out, m_scale(db * th_dot, m_matmul(K, K)))
    return m_add(out, m_scale(b, m_add(m_matmul(dK, K), m_matmul(K, dK))))


@jit
def m_jacobian_inv_dot(e: T, de: T) -> T:
    """``J̇_η^† = -J_η^† J̇_η J_η^†`` (eq. (28))."""
    Ji = m_jacobian_inv(e)
    return m_matmul(m_matmul(m_scale(-1.0, Ji), m_jacobian_dot(e, de)), Ji)


# ------------------------------------------------------------------ state maps (§1, §3)
@jit
def q_log_to_quat_state(e: T, de: T, dde: T, q0: T) -> tuple[Q4, V3, V3]:
    """``Q = exp(η) * Q_0``, ``ω = J_η η̇``, ``ω̇ = J_η η̈ + J̇_η η̇`` (eqs. (20), (21), (25))."""
    J = m_jacobian(e)
    q = q_product(q_exp(e), q0)
    dw = v_add(m_matvec(J, dde), m_matvec(m_jacobian_dot(e, de), de))
    return q, m_matvec(J, de), dw


@jit
def q_quat_to_log_state(q: T, w: T, dw: T, q0: T) -> tuple[V3, V3, V3]:
    """``η = logdiff(Q, Q_0)``, ``η̇ = J^† ω``, ``η̈ = J^† ω̇ + J̇^† ω`` (eqs. (22), (26))."""
    e = q_logdiff(q, q0)
    Ji = m_jacobian_inv(e)
    de = m_matvec(Ji, w)
    return e, de, v_add(m_matvec(Ji, dw), m_matvec(m_jacobian_inv_dot(e, de), w))


@jit
def q_derivatives(q: T, w: T, dw: T) -> tuple[Q4, Q4]:
    """``Q̇ = ½ [0, ω] * Q`` and ``Q̈ = ½ [0, ω̇] * Q + ½ [0, ω] * Q̇``."""
    pw = (0.0, w[0], w[1], w[2])
    dq = q_scale(0.5, q_product(pw, q))
    pdw = (0.0, dw[0], dw[1], dw[2])
    ddq = q_add(q_scale(0.5, q_product(pdw, q)), q_scale(0.5, q_product(pw, dq)))
    return dq, ddq


@jit
def q_rate(q: T, q_rate: T) -> V3:
    """``2 vec(Q̇ * Q̄)`` (``ω`` from ``Q̇``, or ``ω̇`` from ``Q̈``)."""
    c = q_product(q_rate, q_conjugate(q))
    return 2.0 * c[1], 2.0 * c[2], 2.0 * c[3]
