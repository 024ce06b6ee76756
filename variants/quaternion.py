"""Unit-quaternion tools for running DMPs on orientation (paper Sec. 2 and App. A).

Conventions (docs/method-pose.md §1):

* ``Q = [w, v]`` scalar first, ``Q = [cos(θ/2), sin(θ/2) k]``;
* product ``Q1 * Q2 = [w1 w2 - v1·v2, w1 v2 + w2 v1 + v1 × v2]``;
* ``ω`` is the spatial (world-frame) angular velocity, ``ω = 2 vec(Q̇ * Q̄)``,
  so ``Q̇ = ½ [0, ω] * Q``; with this convention ``J_η`` below is the left
  Jacobian of SO(3).

Every function broadcasts over leading axes: quaternions are ``(..., 4)``,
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
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from .base import FloatArray

#: Below this angle [rad] the Jacobian coefficients use 10-term Taylor series
#: (docs/method-pose.md §5.1).  The usual small-angle threshold of 1e-4 is too
#: low: the closed forms of dα/dθ and dβ/dθ lose up to ~12 digits to
#: cancellation at small angles (measured: relative error ~1e-4 at
#: θ = 1e-4, ~1e-10 at θ = 0.1); at θ = 1 both branches agree to ~2e-12.
SMALL_ANGLE = 1.0
#: Below this norm ``log`` returns 0 and ``exp`` the identity (docs/method-pose.md §2).
_TINY = 1e-16

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _arr(x: ArrayLike, last: int, name: str) -> FloatArray:
    a = np.asarray(x, dtype=float)
    if a.shape[-1:] != (last,):
        raise ValueError(f"{name} must have shape (..., {last}), got {a.shape}")
    return a


# --------------------------------------------------------------------------- #
# algebra
# --------------------------------------------------------------------------- #
def product(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """Quaternion product ``Q1 * Q2`` (docs/method-pose.md §1), broadcasting over leading axes."""
    a = _arr(q1, 4, "q1")
    b = _arr(q2, 4, "q2")
    w1, x1, y1, z1 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    w2, x2, y2, z2 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    # w = w1 w2 - v1·v2,  v = w1 v2 + w2 v1 + v1 × v2 (component-wise: no per-call np.cross)
    out[..., 0] = w1 * w2 - (x1 * x2 + y1 * y2 + z1 * z2)
    out[..., 1] = w1 * x2 + w2 * x1 + (y1 * z2 - z1 * y2)
    out[..., 2] = w1 * y2 + w2 * y1 + (z1 * x2 - x1 * z2)
    out[..., 3] = w1 * z2 + w2 * z1 + (x1 * y2 - y1 * x2)
    return out


def conjugate(q: ArrayLike) -> FloatArray:
    """Conjugate ``Q̄ = [w, -v]``."""
    a = _arr(q, 4, "q")
    return np.concatenate([a[..., :1], -a[..., 1:]], axis=-1)


def inverse(q: ArrayLike) -> FloatArray:
    """Inverse ``Q^-1 = Q̄ / ||Q||²`` of a general quaternion (0 where ``||Q||² < 1e-16``)."""
    a = _arr(q, 4, "q")
    n2 = np.sum(a * a, axis=-1, keepdims=True)
    safe = np.where(n2 < 1e-16, 1.0, n2)
    return np.where(n2 < 1e-16, 0.0, conjugate(a) / safe)


def normalize(q: ArrayLike, name: str = "quaternion") -> FloatArray:
    """Return ``q / ||q||``; ``ValueError`` naming ``name`` for non-finite or ~zero input."""
    a = _arr(q, 4, name)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite values")
    n = np.linalg.norm(a, axis=-1, keepdims=True)
    if np.any(n < 1e-12):
        raise ValueError(f"{name} has (near) zero norm and is not a rotation")
    return a / n


def log(q: ArrayLike) -> FloatArray:
    """Quaternion logarithm (eq. (19), atan2 form): the rotation vector ``θ k``, ``||·|| = θ``.

    ``θ = 2 atan2(||v||, w)`` is in ``[0, 2π]``; apply :func:`diff` (hemisphere
    selection) first to get the shortest rotation.
    """
    a = _arr(q, 4, "q")
    w, v = a[..., 0], a[..., 1:]
    nv = np.linalg.norm(v, axis=-1)
    theta = 2.0 * np.arctan2(nv, w)
    scale = np.where(nv > _TINY, theta / np.where(nv > _TINY, nv, 1.0), 0.0)
    return scale[..., None] * v


def exp(eta: ArrayLike) -> FloatArray:
    """Quaternion exponential (eq. (20)): ``[cos(θ/2), sin(θ/2) η/θ]`` with ``θ = ||η||``."""
    e = _arr(eta, 3, "eta")
    theta = np.linalg.norm(e, axis=-1)
    half = 0.5 * theta
    big = theta > _TINY
    scale = np.where(big, np.sin(half) / np.where(big, theta, 1.0), 0.5)
    w = np.where(big, np.cos(half), 1.0)
    return np.concatenate([w[..., None], scale[..., None] * e], axis=-1)


def align(q: ArrayLike, ref: ArrayLike) -> FloatArray:
    """Flip ``q`` to ``-q`` where ``q · ref < 0`` (sign alignment).

    See docs/method-pose.md §3 and §5.2.
    """
    a = _arr(q, 4, "q")
    r = _arr(ref, 4, "ref")
    sign = np.where(np.sum(a * r, axis=-1, keepdims=True) < 0.0, -1.0, 1.0)
    return sign * a


def diff(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """``Q1 * Q2^-1`` after replacing ``Q2`` by ``-Q2`` when ``Q1 · Q2 < 0``.

    The result has ``w >= 0``, i.e. it is the shortest relative rotation
    (docs/method-pose.md §2).
    """
    a = _arr(q1, 4, "q1")
    return product(a, inverse(align(q2, a)))


def logdiff(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """``log(diff(Q1, Q2))``: the shortest rotation vector from ``Q2`` to ``Q1`` (norm ≤ π)."""
    return log(diff(q1, q2))


def angle(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """Rotation angle [rad] between two orientations, in ``[0, π]`` (sign-invariant)."""
    return np.linalg.norm(logdiff(q1, q2), axis=-1)


def unwrap(q: ArrayLike) -> FloatArray:
    """Make a quaternion sequence ``(m, 4)`` sign-continuous: ``Q_j · Q_{j-1} >= 0``.

    See docs/method-pose.md §5.2.
    """
    a = _arr(q, 4, "q")
    if a.ndim != 2:
        raise ValueError(f"unwrap expects a sequence of shape (m, 4), got {a.shape}")
    flips = np.sum(a[1:] * a[:-1], axis=1) < 0.0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)])
    return a * sign[:, None]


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
    a = _arr(v, 3, "v")
    x, y, z = a[..., 0], a[..., 1], a[..., 2]
    out = np.zeros(a.shape + (3,))
    out[..., 0, 1], out[..., 0, 2] = -z, y
    out[..., 1, 0], out[..., 1, 2] = z, -x
    out[..., 2, 0], out[..., 2, 1] = -y, x
    return out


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


def _series(theta: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``Σ c_k θ^2k`` for α, β, γ and their θ-derivatives ``Σ 2k c_k θ^(2k-1)``.

    Horner in θ², the three series at once: shapes ``(*theta.shape, 3)``.
    """
    q = (theta * theta)[..., None]
    val = _SER[0]
    for c in _SER[1:]:
        val = val * q + c
    der = _SER_D[0]
    for c in _SER_D[1:]:
        der = der * q + c
    return val, der * np.asarray(theta)[..., None]


def _coefficients(
    theta: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """``α, β, γ, dα/dθ, dβ/dθ``; Taylor series below :data:`SMALL_ANGLE`.

    ``1 - cos θ`` is evaluated as ``2 sin²(θ/2)``.
    """
    small = theta < SMALL_ANGLE
    t = np.where(small, 1.0, theta)
    t2, t3 = t * t, t**3
    s = np.sin(t)
    sh = np.sin(0.5 * t)
    one_m_c = 2.0 * sh * sh
    alpha = one_m_c / t2
    beta = (t - s) / t3
    gamma = 1.0 / t2 - 0.5 * (np.cos(0.5 * t) / sh) / t
    d_alpha = (t * s - 2.0 * one_m_c) / t3
    d_beta = (t * one_m_c - 3.0 * (t - s)) / (t3 * t)
    if not np.any(small):
        return alpha, beta, gamma, d_alpha, d_beta
    x = np.where(small, theta, 0.0)
    val, der = _series(x)
    sa, sb, sg = val[..., 0], val[..., 1], val[..., 2]
    sda, sdb = der[..., 0], der[..., 1]
    return (
        np.where(small, sa, alpha),
        np.where(small, sb, beta),
        np.where(small, sg, gamma),
        np.where(small, sda, d_alpha),
        np.where(small, sdb, d_beta),
    )


def jacobian(eta: ArrayLike) -> FloatArray:
    """``J_η`` of eq. (23), k-free: ``I + α [η]× + β [η]×²`` (``ω = J_η η̇``)."""
    e = _arr(eta, 3, "eta")
    a, b, *_ = _coefficients(np.linalg.norm(e, axis=-1))
    K = skew(e)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def jacobian_inv(eta: ArrayLike) -> FloatArray:
    """``J_η^†`` of eq. (24), k-free: ``I - ½ [η]× + γ [η]×²`` (the exact inverse of ``J_η``)."""
    e = _arr(eta, 3, "eta")
    g = _coefficients(np.linalg.norm(e, axis=-1))[2]
    K = skew(e)
    return np.eye(3) - 0.5 * K + g[..., None, None] * (K @ K)


def _theta_dot(e: FloatArray, de: FloatArray) -> tuple[FloatArray, FloatArray]:
    theta = np.linalg.norm(e, axis=-1)
    safe = np.where(theta > 0.0, theta, 1.0)
    return theta, np.where(theta > 0.0, np.sum(e * de, axis=-1) / safe, 0.0)


def jacobian_dot(eta: ArrayLike, eta_dot: ArrayLike) -> FloatArray:
    """``J̇_η`` (eq. (27), k-free form of docs/method-pose.md §4.3).

    ``J̇_η = α̇ [η]× + α [η̇]× + β̇ [η]×² + β ([η̇]× [η]× + [η]× [η̇]×)``, ``θ̇ = ηᵀη̇/θ``.
    """
    e = _arr(eta, 3, "eta")
    de = _arr(eta_dot, 3, "eta_dot")
    theta, th_dot = _theta_dot(e, de)
    a, b, _, da, db = _coefficients(theta)
    K, dK = skew(e), skew(de)
    ex = lambda x: x[..., None, None]  # noqa: E731
    return ex(da * th_dot) * K + ex(a) * dK + ex(db * th_dot) * (K @ K) + ex(b) * (dK @ K + K @ dK)


def jacobian_inv_dot(eta: ArrayLike, eta_dot: ArrayLike) -> FloatArray:
    """``J̇_η^†`` (eq. (28)), evaluated as ``-J_η^† J̇_η J_η^†``.

    This is exactly the derivative of the inverse (``J^† J = I``) and equals
    the k-free ``-½ [η̇]× + γ̇ [η]×² + γ ([η̇]× [η]× + [η]× [η̇]×)``; unlike the
    closed form of ``γ̇`` (a difference of terms ~1/θ³) it has no cancellation.
    To evaluate ``J̇^† ω`` when only ``ω`` is known, pass ``η̇ = J^† ω`` (docs/method-pose.md §4.3).
    """
    Ji = jacobian_inv(eta)
    return -Ji @ jacobian_dot(eta, eta_dot) @ Ji


def _mv(M: FloatArray, x: FloatArray) -> FloatArray:
    return np.einsum("...ij,...j->...i", M, x)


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
    """
    e = _arr(eta, 3, "eta")
    de = _arr(eta_dot, 3, "eta_dot")
    dde = _arr(eta_ddot, 3, "eta_ddot")
    J = jacobian(e)
    q = product(exp(e), _arr(q0, 4, "q0"))
    return q, _mv(J, de), _mv(J, dde) + _mv(jacobian_dot(e, de), de)


def quat_to_log_state(
    q: ArrayLike, omega: ArrayLike, omega_dot: ArrayLike, q0: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(Q, ω, ω̇) -> (η, η̇, η̈)``: ``η = logdiff(Q, Q_0)``, eqs. (22), (26).

    See docs/method-pose.md §3.

    ``η̇ = J_η^† ω`` and ``η̈ = J_η^† ω̇ + J̇_η^† ω`` (with ``J̇^†`` evaluated at ``η̇``).
    """
    e = logdiff(q, q0)
    w = _arr(omega, 3, "omega")
    dw = _arr(omega_dot, 3, "omega_dot")
    Ji = jacobian_inv(e)
    de = _mv(Ji, w)
    return e, de, _mv(Ji, dw) + _mv(jacobian_inv_dot(e, de), w)


def quat_derivatives(
    q: ArrayLike, omega: ArrayLike, omega_dot: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """``(Q̇, Q̈)`` from ``(Q, ω, ω̇)``: ``Q̇ = ½ [0,ω] * Q``, ``Q̈ = ½ [0,ω̇] * Q + ½ [0,ω] * Q̇``."""
    qq = _arr(q, 4, "q")
    w = _arr(omega, 3, "omega")
    dw = _arr(omega_dot, 3, "omega_dot")
    zero = np.zeros((*w.shape[:-1], 1))
    pw = np.concatenate([zero, w], axis=-1)
    dq = 0.5 * product(pw, qq)
    ddq = 0.5 * product(np.concatenate([zero, dw], axis=-1), qq) + 0.5 * product(pw, dq)
    return dq, ddq


def angular_velocity(q: ArrayLike, q_dot: ArrayLike) -> FloatArray:
    """Spatial angular velocity ``ω = 2 vec(Q̇ * Q̄)`` (docs/method-pose.md §1)."""
    return 2.0 * product(_arr(q_dot, 4, "q_dot"), conjugate(q))[..., 1:]


def angular_acceleration(q: ArrayLike, q_ddot: ArrayLike) -> FloatArray:
    """``ω̇ = 2 vec(Q̈ * Q̄)`` (the term ``Q̇ * conj(Q̇) = ||Q̇||²`` is real)."""
    return 2.0 * product(_arr(q_ddot, 4, "q_ddot"), conjugate(q))[..., 1:]
