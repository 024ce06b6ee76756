"""The compiled step of the classical family (DMP, DMP-rot, DMP-bio+; docs/method.md §2-§4).

One call of :func:`forcing_step` advances an execution of
:class:`dmpbench.variants.classical.dmp.ForcingTermDMP` by ``dt``: the phase ``s = t/tau``,
the gating ``u(s)`` (:func:`dmpbench.variants.core.gating.gate_value`), the kernel
values ``phi(s)`` (:func:`dmpbench.variants.core.kernels.gaussian_rows` or
:func:`~dmpbench.variants.core.kernels.mollifier_values`), the forcing
``W^T phi u``, the acceleration of the transformation system and the explicit
Euler update (in equal sub-steps beyond the stable step).

The execution lives in one packed vector (:func:`pack_execution`; index constants below),
``e = [p, z]``, so that the step takes one array argument besides its output:

* ``p``: the scalars -- gains ``K, D``, ``tau``, the stable Euler step, the
  formulation, the gating's kind and parameter, the current gate value ``u``,
  the phase clock ``t`` (``s = t/tau``), the basis' kind and parameters, ``N`` --
  followed by the ``N`` kernel centres and ``N`` entries of scratch (the
  kernel values, so that a step allocates nothing);
* ``z`` (5 + n + N, n), row-major: the rows ``y, dy, g, y0``, the gated forcing
  ``f = W^T phi u`` (demo space) at the current phase, then ``K_s^T`` (n rows)
  and the weights ``W`` (N rows).

Goal changes (``g`` and ``K_s^T``) are written into the view ``z`` from Python.  The
caller passes the output array (numba's boxing of a returned array costs more
than the allocation).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.gating import Gating
from ..core.kernels import Basis, GaussianBasis, MollifierBasis
from ..interface import FloatArray
from .basis import gaussian_rows, mollifier_values
from .entry_points import ARRAY1, ARRAY2, FLOAT, signature
from .gating import gate_value
from .jit import jit
from .layout import Layout, rows_view
from .substeps import MAX_SUBSTEPS

#: Entries of ``p``: gains, time scale, stable Euler step, formulation (1 = bio), the
#: gating's kind and parameter (:func:`gate_value`) and ``u`` at the current phase, the
#: phase clock ``t``, the basis' kind (``BASIS_*``) and parameters (``h, eps, truncate,
#: s_min, s_max``), the number ``N`` of kernels, then the ``N`` kernel centres and ``N``
#: entries of scratch; ``z`` follows them in the packed vector.
PARAMS = Layout(
    "p",
    ("k", "d", "tau", "h_max", "bio", "gate_kind", "gate_param", "u", "t")
    + ("basis_kind", "h", "eps", "trunc", "s_min", "s_max", "n_kernels", "centers"),
    "P_",
)
(P_K, P_D, P_TAU, P_H_MAX, P_BIO, P_GATE_KIND, P_GATE_PARAM, P_U, P_T) = PARAMS.indices[:9]
(P_BASIS_KIND, P_H, P_EPS, P_TRUNC, P_S_MIN, P_S_MAX, P_N_KERNELS, P_CENTERS) = PARAMS.indices[9:]

#: Rows of ``z``: position, velocity, goal, start, gated forcing, then the n rows of
#: ``K_s^T`` and the N rows of the weights ``W``.
ROWS = Layout("z", ("y", "dy", "g", "y0", "f", "kst"), "Z_")
Z_Y, Z_DY, Z_G, Z_Y0, Z_F, Z_KST = ROWS.indices

#: Basis kinds: Gaussians with ``s`` clipped to ``[s_min, s_max]`` (untruncated
#: :class:`GaussianBasis`), Gaussians unclipped (truncated), mollifiers.
BASIS_GAUSSIAN_CLIPPED, BASIS_GAUSSIAN, BASIS_MOLLIFIER = 0, 1, 2


def basis_kind(basis: Basis) -> int:
    """The ``BASIS_*`` code of ``basis``.

    Raises
    ------
    TypeError
        For a basis other than :class:`GaussianBasis` and :class:`MollifierBasis`, or a
        subclass of them that overrides ``values``.
    """
    for cls in (GaussianBasis, MollifierBasis):
        if isinstance(basis, cls) and type(basis).values is not cls.values:
            raise TypeError(
                f"basis {type(basis).__name__} overrides values(): the compiled step evaluates "
                f"the {cls.__name__} kernels, so its fit and steps would differ"
            )
    if isinstance(basis, GaussianBasis):
        return BASIS_GAUSSIAN_CLIPPED if basis.truncate is None else BASIS_GAUSSIAN
    if isinstance(basis, MollifierBasis):
        return BASIS_MOLLIFIER
    raise TypeError(
        f"the classical family's compiled step needs a GaussianBasis or MollifierBasis, "
        f"got {type(basis).__name__}"
    )


def pack_execution(
    K: float,
    D: float,
    tau: float,
    h_max: float,
    bio: bool,
    gate: Gating,
    basis: Basis,
    y0: FloatArray,
    W: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The packed vector ``e`` of one execution at ``t = 0`` and its views ``p`` and ``z``.

    ``p`` holds the scalars (index constants ``P_*``), ``z`` (5 + n + N, n) the rows
    (``Z_*``): ``y = y0``, ``y0``, ``W``; the goal rows are left zero.  Both are views
    of ``e``, made once: :func:`forcing_step` takes ``e``.
    """
    N, n = basis.n_kernels, y0.shape[0]
    size = P_CENTERS + 2 * N
    e = np.zeros(size + (Z_KST + n + N) * n)
    p, z = e[:size], e[size:].reshape(Z_KST + n + N, n)
    _fill_params(p, K, D, tau, h_max, bio, gate, basis)
    z[Z_Y] = y0
    z[Z_Y0] = y0
    z[Z_KST + n :] = W
    return e, p, z


def state_rows(e: FloatArray, n: int) -> FloatArray:
    """The view ``z`` (5 + n + N, n) of the packed vector ``e`` of an execution with ``n`` DoF."""
    size = P_CENTERS + 2 * int(e[P_N_KERNELS])
    return e[size:].reshape(-1, n)


def _fill_params(
    p: FloatArray,
    K: float,
    D: float,
    tau: float,
    h_max: float,
    bio: bool,
    gate: Gating,
    basis: Basis,
) -> None:
    """Write the scalars, centres and ``N`` of one execution at ``t = 0`` into ``p``."""
    kind = basis_kind(basis)
    p[P_K], p[P_D], p[P_TAU], p[P_H_MAX], p[P_BIO] = K, D, tau, h_max, float(bio)
    p[P_N_KERNELS] = basis.n_kernels
    p[P_GATE_KIND], p[P_GATE_PARAM] = gate.kind, gate.param
    p[P_BASIS_KIND] = kind
    if isinstance(basis, GaussianBasis):
        centers, h, eps, trunc = basis.params
        p[P_H], p[P_EPS], p[P_TRUNC] = h, eps, trunc
        p[P_S_MIN], p[P_S_MAX] = basis.s_min, basis.s_max
    else:
        assert isinstance(basis, MollifierBasis)  # basis_kind() refused any other basis
        centers, h, eps = basis.params
        p[P_H], p[P_EPS] = h, eps
    p[P_CENTERS : P_CENTERS + basis.n_kernels] = centers


@jit
def _forcing(p: FloatArray, z: FloatArray, s: float, rows: FloatArray) -> None:
    """``z[Z_F] = W^T phi(s) u(s)`` and ``p[P_U] = u(s)`` (docs/method.md §2, §4).

    ``phi`` as :meth:`GaussianBasis.values` (``s`` clipped to ``[s_min, s_max]``
    for the untruncated basis) or :meth:`MollifierBasis.values`; ``rows`` (1, N)
    is scratch.
    """
    centers = p[P_CENTERS : P_CENTERS + rows.shape[1]]
    kind = p[P_BASIS_KIND]
    if kind == BASIS_MOLLIFIER:
        mollifier_values(s, centers, p[P_H], p[P_EPS], rows[0])
    else:
        sc = s
        if kind == BASIS_GAUSSIAN_CLIPPED:
            if sc < p[P_S_MIN]:
                sc = p[P_S_MIN]
            elif sc > p[P_S_MAX]:
                sc = p[P_S_MAX]
        gaussian_rows(sc, centers, p[P_H], p[P_EPS], p[P_TRUNC], p[P_S_MIN], p[P_S_MAX], 0, rows)
    u = gate_value(int(p[P_GATE_KIND]), p[P_GATE_PARAM], s)
    p[P_U] = u
    n = z.shape[1]
    w0 = Z_KST + n
    for j in range(n):
        acc = 0.0
        for i in range(centers.shape[0]):
            acc += rows[0, i] * z[w0 + i, j]
        z[Z_F, j] = acc * u


@jit
def _acceleration(p: FloatArray, z: FloatArray, out: FloatArray) -> None:
    """``out = y''`` of the transformation system with the forcing in ``z[Z_F]``.

    Classical (docs/method.md §2): ``tau^2 y'' = K (g - y) - D tau y' + K_s f``;
    bio (§4): ``tau^2 y'' = K (g - y) - D tau y' + K K_s f - K (g - y_0) u``,
    with ``f = W^T phi(s) u(s)``.
    """
    n = z.shape[1]
    K, tau, u = p[P_K], p[P_TAU], p[P_U]
    Dtau = p[P_D] * tau
    tau2 = tau * tau
    bio = p[P_BIO] != 0.0
    for j in range(n):
        fk = 0.0
        for k in range(n):
            fk += z[Z_F, k] * z[Z_KST + k, j]
        a = K * (z[Z_G, j] - z[Z_Y, j]) - Dtau * z[Z_DY, j]
        if bio:
            a = a + (K * fk - K * (z[Z_G, j] - z[Z_Y0, j]) * u)
        else:
            a = a + fk
        out[j] = a / tau2


@jit(signatures=(signature(ARRAY1, ARRAY2, FLOAT),), nogil=False)
def forcing_step(e: FloatArray, out: FloatArray, dt: float) -> float:
    """Advance the execution ``e = [p, z]`` by ``dt``; ``out = (y, y', y'')`` (3, n); the phase.

    The clock ``t = p[P_T]`` advances to ``t + dt``; the return value is the phase
    ``s = (t + dt)/tau`` there.  Called once per control step, it keeps the GIL
    (``jit(nogil=False)``, docs/performance.md §4).

    Explicit Euler with the old values (docs/method.md §2)::

        y <- y + h y',   y' <- y' + h y''(t, y, y'),   t <- t + h

    with ``h = dt`` if ``dt`` is within the stable step ``p[P_H_MAX]``, else
    ``ceil(dt / h_max)`` equal sub-steps (at most :data:`MAX_SUBSTEPS`: a longer
    ``dt`` raises ``ValueError``); the forcing is re-evaluated at
    ``s = t/tau`` after each (sub-)step (:func:`_forcing`).  ``dt = 0`` only
    evaluates the state at ``t`` (the start of an execution).
    """
    n = out.shape[1]
    N = int(e[P_N_KERNELS])
    size = P_CENTERS + 2 * N
    p = e[:size]
    z = rows_view(e, size, Z_KST + n + N, n)
    rows = p[P_CENTERS + N :][None, :]  # scratch: p's last N entries, as the row (1, N)
    tau = p[P_TAU]
    t = p[P_T]
    if dt == 0.0:
        _forcing(p, z, t / tau, rows)
    else:
        h_max = p[P_H_MAX]
        if dt > MAX_SUBSTEPS * h_max:  # Variant.step refuses it first (Variant.max_step)
            raise ValueError("dt needs more than MAX_SUBSTEPS Euler sub-steps")
        steps = 1 if dt <= h_max else math.ceil(dt / h_max)
        h = dt if steps == 1 else dt / steps
        t_end = t + dt
        for k in range(steps):
            if k > 0:  # the forcing at t is cached in z from the previous (sub-)step
                _forcing(p, z, t / tau, rows)
            _acceleration(p, z, out[2])
            for j in range(n):
                z[Z_Y, j] = z[Z_Y, j] + h * z[Z_DY, j]
                z[Z_DY, j] = z[Z_DY, j] + h * out[2, j]
            t += h
        t = t_end
        _forcing(p, z, t / tau, rows)
    _acceleration(p, z, out[2])
    for j in range(n):
        out[0, j] = z[Z_Y, j]
        out[1, j] = z[Z_DY, j]
    p[P_T] = t
    return t / tau
