"""The transformation system's gains and its Euler sub-steps, shared by the variants."""

from __future__ import annotations

import math

import numpy as np

from ..compiled.substeps import MAX_SUBSTEPS


def spring_damper(stiffness: float, damping: float | None) -> tuple[float, float]:
    """Validated gains ``(K, D)`` of a transformation system; default ``D = 2 sqrt(K + 10)``.

    Parameters
    ----------
    stiffness : float
        ``K``, finite and > 0.
    damping : float or None
        ``D``, finite and >= 0; ``None`` gives ``2 sqrt(K + 10)`` (gmp_lib, [M]).

    Returns
    -------
    tuple of float
        ``(K, D)``.

    Raises
    ------
    ValueError
        If ``stiffness`` is not a finite number > 0 or ``damping`` not a finite number >= 0.
    """
    try:
        ok = math.isfinite(stiffness) and stiffness > 0
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"stiffness must be > 0, got {stiffness!r}")
    if damping is None:
        return float(stiffness), float(2.0 * np.sqrt(stiffness + 10.0))
    try:
        ok = math.isfinite(damping) and damping >= 0
    except TypeError:
        ok = False
    if not ok:
        raise ValueError(f"damping must be finite and >= 0, got {damping!r}")
    return float(stiffness), float(damping)


def euler_step_bound(stiffness: float, damping: float, time_scale: float = 1.0) -> float:
    """The largest explicit-Euler step [s] this module treats as stable for a spring-damper.

    For ``tau^2 y'' = -K y - D tau y'`` (``tau = time_scale``) with eigenvalues
    ``lambda``, explicit Euler is stable for ``h < 2 Re(-lambda) / |lambda|^2``;
    the bound returned is half of that, ``min Re(-lambda) / |lambda|^2``
    (``1/|lambda|`` for real eigenvalues: no overshoot of the mode either).

    Parameters
    ----------
    stiffness, damping : float
        ``K > 0`` and ``D >= 0``.
    time_scale : float
        ``tau > 0``.

    Returns
    -------
    float
        The bound (``inf`` if the system has no damping: explicit Euler then
        grows at any step, and sub-stepping would not help).
    """
    disc = complex(damping * damping - 4.0 * stiffness) ** 0.5
    bound = math.inf
    for lam in ((-damping + disc) / (2.0 * time_scale), (-damping - disc) / (2.0 * time_scale)):
        mag2 = abs(lam) ** 2
        if mag2 > 0 and -lam.real > 1e-9 * abs(lam):  # undamped: sub-steps cannot help
            bound = min(bound, -lam.real / mag2)
    return bound


def substep_limit(bound: float) -> float:
    """The longest step [s] that :data:`MAX_SUBSTEPS` sub-steps of at most ``bound`` cover."""
    return MAX_SUBSTEPS * bound


def euler_substeps(dt: float, bound: float) -> int:
    """Number of equal sub-steps of ``dt`` within ``bound`` each (1 if ``dt <= bound``).

    Raises
    ------
    ValueError
        If that would be more than :data:`MAX_SUBSTEPS` (the count stays a small int).
    """
    if dt <= bound:
        return 1
    if not dt <= substep_limit(bound):
        raise ValueError(f"dt = {dt!r} s needs more than {MAX_SUBSTEPS} sub-steps of {bound!r} s")
    return math.ceil(dt / bound)
