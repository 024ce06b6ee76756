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

Implementation: every map is written once, as a compiled function on one quaternion,
vector or matrix (:mod:`dmpbench.variants.compiled.quaternion_maps`); the functions
below validate their inputs and apply it to every row in compiled code
(:func:`dmpbench.variants.compiled.quaternion_rows.apply`).  The per-step decoding of
the pose variants (:func:`decode_pose`) is composed of the same compiled maps.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..compiled.quaternion_maps import SMALL_ANGLE
from ..compiled.quaternion_rows import apply, decode_pose
from .inputs import FloatArray

__all__ = [
    "IDENTITY",
    "SMALL_ANGLE",
    "align",
    "angle",
    "angular_acceleration",
    "angular_velocity",
    "conjugate",
    "decode_pose",
    "diff",
    "exp",
    "inverse",
    "jacobian",
    "jacobian_dot",
    "jacobian_inv",
    "jacobian_inv_dot",
    "log",
    "log_sequence",
    "log_to_quat_state",
    "logdiff",
    "normalize",
    "product",
    "quat_derivatives",
    "quat_to_log_state",
    "skew",
    "unwrap",
]

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _arr(x: ArrayLike, last: int, name: str) -> FloatArray:
    a = np.asarray(x, dtype=float)
    if a.shape[-1:] != (last,):
        raise ValueError(f"{name} must have shape (..., {last}), got {a.shape}")
    return a


def _map(name: str, *args: tuple[ArrayLike, int, str]) -> tuple[FloatArray, ...]:
    """Map ``name`` applied row-wise to ``(value, width, argument name)`` inputs."""
    return apply(name, *(_arr(x, width, label) for x, width, label in args))


def _one(name: str, *args: tuple[ArrayLike, int, str]) -> FloatArray:
    """The single output of map ``name``."""
    return _map(name, *args)[0]


def _matrices(name: str, *args: tuple[ArrayLike, int, str]) -> FloatArray:
    """The 3x3 matrices (..., 3, 3) of map ``name`` (computed as rows of 9)."""
    out = _one(name, *args)
    return out.reshape(out.shape[:-1] + (3, 3))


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
    return _one("product", (q1, 4, "q1"), (q2, 4, "q2"))


def conjugate(q: ArrayLike) -> FloatArray:
    """Conjugate ``Q̄ = [w, -v]`` of quaternions ``(..., 4)``."""
    return _one("conjugate", (q, 4, "q"))


def inverse(q: ArrayLike) -> FloatArray:
    """Inverse ``Q^-1 = Q̄ / ||Q||²`` of a general quaternion (0 where ``||Q||² < 1e-16``)."""
    return _one("inverse", (q, 4, "q"))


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
    norm = np.sqrt(np.sum(a * a, axis=-1, keepdims=True))
    if norm.size and float(norm.min()) < 1e-12:
        raise ValueError(f"{name} has (near) zero norm and is not a rotation")
    out: FloatArray = a / norm
    return out


def log(q: ArrayLike) -> FloatArray:
    """Quaternion logarithm (eq. (19), atan2 form): the rotation vector ``θ k``, ``||·|| = θ``.

    ``θ = 2 atan2(||v||, w)`` is in ``[0, 2π]``; apply :func:`diff` (hemisphere
    selection) first to get the shortest rotation.
    """
    return _one("log", (q, 4, "q"))


def exp(eta: ArrayLike) -> FloatArray:
    """Quaternion exponential (eq. (20)): ``[cos(θ/2), sin(θ/2) η/θ]`` with ``θ = ||η||``."""
    return _one("exp", (eta, 3, "eta"))


def align(q: ArrayLike, ref: ArrayLike) -> FloatArray:
    """Flip ``q`` to ``-q`` where ``q · ref < 0`` (sign alignment, docs/method-pose.md §5.2)."""
    return _one("align", (q, 4, "q"), (ref, 4, "ref"))


def diff(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """``Q1 * Q2^-1`` after replacing ``Q2`` by ``-Q2`` when ``Q1 · Q2 < 0``.

    The result has ``w >= 0``, i.e. it is the shortest relative rotation
    (docs/method-pose.md §2).
    """
    return _one("diff", (q1, 4, "q1"), (q2, 4, "q2"))


def logdiff(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """``log(diff(Q1, Q2))``: the shortest rotation vector from ``Q2`` to ``Q1`` (norm ≤ π)."""
    return _one("logdiff", (q1, 4, "q1"), (q2, 4, "q2"))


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
    sign = np.cumprod(np.where(np.sum(a[1:] * a[:-1], axis=1) < 0.0, -1.0, 1.0))
    out = np.array(a)
    out[1:] *= sign[:, None]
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
    return _matrices("skew", (v, 3, "v"))


def _coefficients(
    theta: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """``α, β, γ, dα/dθ, dβ/dθ`` at angles ``theta`` (any shape; docs/method-pose.md §5.1)."""
    th = np.asarray(theta, dtype=float)
    out = _one("coefficients", (th[..., None], 1, "theta"))
    a, b, g, da, db = (out[..., k] for k in range(5))
    return a, b, g, da, db


def jacobian(eta: ArrayLike) -> FloatArray:
    """``J_η`` of eq. (23), k-free: ``I + α [η]× + β [η]×²`` (``ω = J_η η̇``), shape (..., 3, 3)."""
    return _matrices("jacobian", (eta, 3, "eta"))


def jacobian_inv(eta: ArrayLike) -> FloatArray:
    """``J_η^†`` of eq. (24), k-free: ``I - ½ [η]× + γ [η]×²`` (the exact inverse of ``J_η``)."""
    return _matrices("jacobian_inv", (eta, 3, "eta"))


def jacobian_dot(eta: ArrayLike, eta_dot: ArrayLike) -> FloatArray:
    """``J̇_η`` (eq. (27), k-free form of docs/method-pose.md §4.3).

    ``J̇_η = α̇ [η]× + α [η̇]× + β̇ [η]×² + β ([η̇]× [η]× + [η]× [η̇]×)``, ``θ̇ = ηᵀη̇/θ``.
    """
    return _matrices("jacobian_dot", (eta, 3, "eta"), (eta_dot, 3, "eta_dot"))


def jacobian_inv_dot(eta: ArrayLike, eta_dot: ArrayLike) -> FloatArray:
    """``J̇_η^†`` (eq. (28)), evaluated as ``-J_η^† J̇_η J_η^†``.

    This is exactly the derivative of the inverse (``J^† J = I``) and equals
    the k-free ``-½ [η̇]× + γ̇ [η]×² + γ ([η̇]× [η]× + [η]× [η̇]×)``; unlike the
    closed form of ``γ̇`` (a difference of terms ~1/θ³) it has no cancellation.
    To evaluate ``J̇^† ω`` when only ``ω`` is known, pass ``η̇ = J^† ω`` (docs/method-pose.md §4.3).
    """
    return _matrices("jacobian_inv_dot", (eta, 3, "eta"), (eta_dot, 3, "eta_dot"))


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
    q, w, dw = _map(
        "log_to_quat_state",
        (eta, 3, "eta"),
        (eta_dot, 3, "eta_dot"),
        (eta_ddot, 3, "eta_ddot"),
        (q0, 4, "q0"),
    )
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
    e, de, dde = _map(
        "quat_to_log_state",
        (q, 4, "q"),
        (omega, 3, "omega"),
        (omega_dot, 3, "omega_dot"),
        (q0, 4, "q0"),
    )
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
    dq, ddq = _map(
        "quat_derivatives", (q, 4, "q"), (omega, 3, "omega"), (omega_dot, 3, "omega_dot")
    )
    return dq, ddq


def angular_velocity(q: ArrayLike, q_dot: ArrayLike) -> FloatArray:
    """Spatial angular velocity ``ω = 2 vec(Q̇ * Q̄)`` (docs/method-pose.md §1), shape (..., 3)."""
    return _one("rate", (q, 4, "q"), (q_dot, 4, "q_dot"))


def angular_acceleration(q: ArrayLike, q_ddot: ArrayLike) -> FloatArray:
    """``ω̇ = 2 vec(Q̈ * Q̄)`` (the term ``Q̇ * conj(Q̇) = ||Q̇||²`` is real), shape (..., 3)."""
    return _one("rate", (q, 4, "q"), (q_ddot, 4, "q_ddot"))
