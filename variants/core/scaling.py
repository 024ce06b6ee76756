"""Spatial scaling strategies ``K_s`` (paper eqs. (2), (4); docs/method.md §2-§4).

A scaling maps the demo's start-to-goal vector ``x_d = g_d - y_d0`` to the new
one ``x = g - y_0``; variants multiply their forcing term (classical family)
or their reference (DMP++, paper Sec. 4.2) by the matrix.  Each strategy is a
small object with one method, :meth:`Scaling.matrix`, so the variants that
differ only in the scaling share one implementation.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..interface import FloatArray


class Scaling:
    """Base class: ``K_s = matrix(x_demo, x_new)``."""

    name: ClassVar[str] = ""

    def matrix(self, x_demo: FloatArray, x_new: FloatArray) -> FloatArray:
        """Return ``K_s`` (n, n) for demo vector ``x_demo`` and new vector ``x_new``."""
        raise NotImplementedError


class NoScaling(Scaling):
    """``K_s = I`` (DMP++, paper eq. (10))."""

    name = "none"

    def matrix(self, x_demo: FloatArray, x_new: FloatArray) -> FloatArray:
        return np.eye(x_demo.shape[0])


class DiagonalScaling(Scaling):
    """Classical scaling ``K_s = diag((g - y_0) ./ (g_d - y_d0))`` (eq. (4); Ijspeert 2013).

    Raises
    ------
    ValueError
        If a DoF of the demo starts and ends at the same position: the
        classical scaling is undefined there.
    """

    name = "classical"

    def matrix(self, x_demo: FloatArray, x_new: FloatArray) -> FloatArray:
        zero = np.flatnonzero(x_demo == 0.0)
        if zero.size:
            raise ValueError(
                f"classical scaling is undefined: the demo starts and ends at the same "
                f"position in DoF {zero.tolist()} (g_d - y_d0 = 0)"
            )
        return np.diag(x_new / x_demo)


def _norm(x: FloatArray) -> float:
    """``||x||`` without underflow for tiny ``x`` (squares of ~1e-160 are subnormal)."""
    m = float(np.max(np.abs(x)))
    return m * float(np.linalg.norm(x / m)) if m > 0.0 else 0.0


def _unit(x: FloatArray, what: str) -> tuple[FloatArray, float]:
    """Return ``(x / ||x||, ||x||)``, raising ``ValueError`` for a zero-length ``x``."""
    norm = _norm(x)
    if not norm > 0.0:
        raise ValueError(
            f"{what} has zero length (start and goal coincide): "
            "the scaling's direction is undefined"
        )
    return x / norm, norm


def _perpendicular(u: FloatArray) -> FloatArray:
    """A unit vector orthogonal to the unit vector ``u`` (n >= 2), chosen deterministically."""
    e = np.zeros_like(u)
    e[int(np.argmin(np.abs(u)))] = 1.0
    w = e - (e @ u) * u
    return w / np.linalg.norm(w)


def minimum_rotation(u: FloatArray, n: FloatArray) -> FloatArray:
    """The rotation of smallest angle taking the unit vector ``u`` to the unit vector ``n``.

    It acts only in ``span{u, n}``.  With ``c = u.n`` and ``v`` the unit vector
    along ``n - c u`` (so ``n = cos(t) u + sin(t) v``, ``t = atan2(s, c)``):

    * ``n = 3`` (docs/method.md §3, rot-min): Rodrigues' formula with the axis
      ``k = u x v = (u x n)/||u x n||`` and the angle ``t``,
      ``R = I + sin(t) [k]_x + (1 - cos(t)) [k]_x^2``;
    * ``n != 3`` (**our design choice**, docs/method.md §3 "proposed generalization"):
      the plane rotation ``R = I + sin(t)(v u^T - u v^T) + (cos(t) - 1)(u u^T + v v^T)``,
      which equals the Rodrigues matrix for ``n = 3``;
    * ``n = 1``: ``R = sign(u n)`` (a "rotation" in 1-D is the identity or a
      reflection, so DMP-rot reduces to the classical scaling, mirroring included).

    Antiparallel vectors (``n = -u``), where the axis ``u x n`` vanishes, get a
    proper 180-degree rotation about an axis orthogonal to ``u`` (the MATLAB code
    returns ``I`` there, which does not map ``u`` to ``n``).  ``v`` is taken from
    ``n - c u`` itself (not from ``sqrt(1 - c^2)``), so ``R u = n`` holds to
    rounding error even for nearly (anti)parallel vectors.

    Parameters
    ----------
    u, n : numpy.ndarray, shape (n,)
        Unit vectors.

    Returns
    -------
    numpy.ndarray, shape (n, n)
        Orthogonal, ``det = +1`` for ``n >= 2``, ``R @ u = n``.
    """
    dim = u.shape[0]
    if dim == 1:
        return np.array([[1.0 if u[0] * n[0] > 0 else -1.0]])
    c = float(u @ n)
    w = n - c * u
    m = float(np.max(np.abs(w)))
    v = w / m if m > 0.0 else w
    v -= (v @ u) * u  # re-orthogonalize against u (matters for tiny ||w||)
    nv = float(np.linalg.norm(v))
    if nv > 0.5:  # ||w/m|| >= 1 unless w was pure rounding noise along u
        s = m * nv
        v /= nv
    else:  # (numerically) parallel or antiparallel: any axis orthogonal to u
        v = _perpendicular(u)
        s = 0.0
    theta = float(np.arctan2(s, c))
    sin_t, cos_t = np.sin(theta), np.cos(theta)
    if dim == 3:
        k = np.cross(u, v)
        kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        return np.eye(3) + sin_t * kx + (1.0 - cos_t) * (kx @ kx)
    uu, vv, vu = np.outer(u, u), np.outer(v, v), np.outer(v, u)
    return np.eye(dim) + sin_t * (vu - vu.T) + (cos_t - 1.0) * (uu + vv)


class RotationScaling(Scaling):
    """DMP-rot's scaling (Koutras & Doulgeri 2020, rot-min; docs/method.md §3).

    ``K_s = (||x|| / ||x_d||) R`` with ``R`` the minimum-angle rotation taking
    the direction of ``x_d = g_d - y_d0`` to that of ``x = g - y_0``
    (:func:`minimum_rotation`; Rodrigues for ``n = 3``, the plane-rotation
    generalisation -- our design choice -- for other ``n``, ``sign · ratio`` for
    ``n = 1``).  So ``K_s x_d = x``, ``K_s`` is a positive multiple of a proper
    rotation for ``n >= 2`` and ``K_s^-1 = (||x_d||/||x||) R^T``.

    When the new goal equals the start (``x = 0``) the scale factor is 0 and
    ``K_s = 0`` whatever the rotation: the forcing term vanishes and the DMP
    does not move -- the formulation's own answer, as for the classical DMP.

    Raises
    ------
    ValueError
        If ``x_d`` has zero length (the demo's direction is undefined).
    """

    name = "rot"

    def matrix(self, x_demo: FloatArray, x_new: FloatArray) -> FloatArray:
        u, nd = _unit(x_demo, "the demo's start-to-goal vector g_d - y_d0")
        if _norm(x_new) == 0.0:
            return np.zeros((x_demo.shape[0], x_demo.shape[0]))
        v, nn = _unit(x_new, "the new start-to-goal vector g - y_0")
        return (nn / nd) * minimum_rotation(u, v)


def givens_alignment(x: FloatArray) -> FloatArray:
    """Ginesi's ``A(x)``: an orthogonal matrix with ``A x = ||x|| e_1`` (docs/method.md §4).

    A cascade of Givens rotations: stages with strides ``step = 1, 2, 4, ...``
    while ``step < n``; in a stage the pairs ``(p, p + step)`` for
    ``p = 0, 2 step, 4 step, ...`` with ``p + step < n``.  A pair with
    ``r = sqrt(x_p^2 + x_q^2) > 0`` is rotated so that ``x_p := r`` and
    ``x_q := 0``; each stage matrix is applied to ``x`` and accumulated
    (``A = S_last ... S_1``).  For ``n = 1``, ``A = 1`` (no stages).

    Parameters
    ----------
    x : numpy.ndarray, shape (n,)
        A non-zero vector.

    Returns
    -------
    numpy.ndarray, shape (n, n)
    """
    dim = x.shape[0]
    A = np.eye(dim)
    z = x.astype(float).copy()
    step = 1
    while step < dim:
        S = np.eye(dim)
        for p in range(0, dim - step, 2 * step):
            q = p + step
            m = max(abs(z[p]), abs(z[q]))
            if m > 0.0:  # r = sqrt(x_p^2 + x_q^2) > 0 (scaled: no subnormal squares)
                a, b = z[p] / m, z[q] / m
                r = float(np.hypot(a, b))
                c, s = a / r, b / r
                S[p, p], S[p, q], S[q, p], S[q, q] = c, s, -s, c
        z = S @ z
        A = S @ A
        step *= 2
    return A


class RotoDilatation(Scaling):
    """DMP-bio+'s roto-dilatation (Ginesi et al. 2021; docs/method.md §4).

    ``M = (||x|| / ||x_d||) A(x)^T A(x_d)`` with ``A`` the Givens cascade of
    :func:`givens_alignment` (``A(x) x = ||x|| e_1``), so ``M x_d = x``.  For
    ``n = 3`` this is in general *not* the minimum-angle rotation of
    :class:`RotationScaling`.  For ``n = 1``, ``M = |x| / |x_d|`` (no sign: it
    cannot mirror or reverse).

    As for :class:`RotationScaling`, ``x = 0`` (goal at the start) gives
    ``M = 0``.

    Raises
    ------
    ValueError
        If ``x_d`` has zero length.
    """

    name = "rotodilation"

    def matrix(self, x_demo: FloatArray, x_new: FloatArray) -> FloatArray:
        _, nd = _unit(x_demo, "the demo's start-to-goal vector g_d - y_d0")
        if _norm(x_new) == 0.0:
            return np.zeros((x_demo.shape[0], x_demo.shape[0]))
        _, nn = _unit(x_new, "the new start-to-goal vector g - y_0")
        return (nn / nd) * (givens_alignment(x_new).T @ givens_alignment(x_demo))


SCALINGS: dict[str, type[Scaling]] = {
    "none": NoScaling,
    "classical": DiagonalScaling,
    "rot": RotationScaling,
    "rotodilation": RotoDilatation,
}


def make_scaling(spec: str | Scaling) -> Scaling:
    """Return a :class:`Scaling` from its name or instance."""
    if isinstance(spec, Scaling):
        return spec
    try:
        return SCALINGS[spec]()
    except KeyError:
        raise ValueError(
            f"unknown scaling '{spec}'; available: {', '.join(sorted(SCALINGS))}"
        ) from None
