"""The kinematic limits of a motion (soft limits and slack bounds per order) and MPC failures."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.inputs import FloatArray

ORDERS = ("position", "velocity", "acceleration")

#: OSQP's infinity (its ``OSQP_INFTY``): the solver takes a bound of this magnitude or more as
#: unlimited, so a finite limit beyond it would silently be a different limit.
OSQP_INFINITY = 1e30


class MPCFailure(RuntimeError):
    """The kinematic-limits MPC found no admissible solution (infeasible limits, slack overrun)."""

    def __init__(self, message: str, status: str, t: float) -> None:
        super().__init__(message)
        self.status = status
        self.t = t


def _check_solvable(side: str, limit: FloatArray, where: Callable[[int, int], str]) -> None:
    """Raise ``ValueError`` if a ``side`` (lower/upper) limit admits no value for OSQP.

    ``where(order, dof)`` names the offending entry (its first index in ``limit``).
    """
    sign = 1.0 if side == "lower" else -1.0
    bad = np.atleast_2d(sign * limit >= OSQP_INFINITY)
    if np.any(bad):
        o, d = (int(i[0]) for i in np.nonzero(bad))
        value = np.atleast_2d(limit)[o, d]
        raise ValueError(
            f"kinematic limits: {where(o, d)} has the {side} limit {float(value)!r}, which "
            f"admits no value (OSQP takes |bounds| >= {OSQP_INFINITY:g} as infinite); the {side} "
            f"limit must be {'<' if sign > 0 else '>'} {sign * OSQP_INFINITY:g} "
            f"(use {'-' if sign > 0 else ''}inf for none)"
        )


@dataclass(frozen=True)
class KinematicLimits:
    """Soft limits and slack bounds per order (rows: position, velocity, acceleration).

    Attributes
    ----------
    lower, upper : numpy.ndarray, shape (3, n)
        Soft limits (``±inf`` where unlimited).
    slack : numpy.ndarray, shape (3, n)
        Slack bound ``σ̄``: the hard limits are ``lower - σ̄`` and ``upper + σ̄``.

    Raises
    ------
    ValueError
        For NaN, a lower limit above its upper limit, a negative or infinite
        slack, or a bound the QP solver cannot take: a lower limit of ``+inf``
        (or ``>= 1e30``, OSQP's infinity) admits no value, as does an upper
        limit of ``-inf`` (``<= -1e30``).
    """

    lower: FloatArray
    upper: FloatArray
    slack: FloatArray

    def __post_init__(self) -> None:
        for k in ("lower", "upper", "slack"):
            if np.any(np.isnan(getattr(self, k))):
                raise ValueError(f"kinematic limits: '{k}' contains NaN")
        if np.any(self.lower > self.upper):
            raise ValueError("a lower kinematic limit exceeds its upper limit")
        for k in ("lower", "upper"):
            _check_solvable(k, getattr(self, k), lambda o, d: f"{ORDERS[o]} limit of DoF {d}")
        if np.any(self.slack < 0) or not np.all(np.isfinite(self.slack)):
            raise ValueError("slack limits must be finite and >= 0")

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any] | KinematicLimits | None, n: int) -> KinematicLimits:
        """Build from a mapping of ``(lower, upper)`` per order and ``"slack": (σp, σv, σa)``.

        Keys: ``"position"``, ``"velocity"``, ``"acceleration"``, ``"slack"``.
        A mapping with ``"lower"``/``"upper"`` keys is the :meth:`to_dict`
        form (see :meth:`from_dict`).

        Missing orders are unlimited; bounds may be scalars or per-DoF sequences.

        Raises
        ------
        ValueError
            For unknown keys, lower > upper or a negative slack.
        """
        if isinstance(spec, KinematicLimits):
            return spec
        spec = dict(spec or {})
        if "lower" in spec or "upper" in spec:
            return cls.from_dict(spec, n)
        unknown = set(spec) - {*ORDERS, "slack"}
        if unknown:
            raise ValueError(f"unknown limit keys {sorted(unknown)}; use {[*ORDERS, 'slack']}")
        lo = np.full((3, n), -np.inf)
        hi = np.full((3, n), np.inf)
        for o, key in enumerate(ORDERS):
            if key in spec:
                pair = spec[key]
                if len(pair) != 2:
                    raise ValueError(f"limits['{key}'] must be (lower, upper), got {pair!r}")
                lo[o] = np.broadcast_to(np.asarray(pair[0], dtype=float), (n,))
                hi[o] = np.broadcast_to(np.asarray(pair[1], dtype=float), (n,))
        slack = np.zeros((3, n))
        if "slack" in spec:
            s = np.asarray(spec["slack"], dtype=float)
            if s.shape[0] != 3:
                raise ValueError(f"limits['slack'] needs 3 values (pos, vel, acc), got {s.shape}")
            slack[:] = s.reshape(3, -1) if s.ndim == 2 else s[:, None]
        return cls(lo, hi, slack)

    @staticmethod
    def check_spec(spec: Mapping[str, Any] | KinematicLimits | None) -> None:
        """Reject a spec whose numbers are NaN or not numbers, before the DoF count is known.

        Raises
        ------
        ValueError
            Naming the key whose value contains NaN or is not numeric, or whose
            lower limit is ``+inf`` (upper ``-inf``), see :class:`KinematicLimits`.
        """
        if spec is None or isinstance(spec, KinematicLimits):
            return
        for key, value in dict(spec).items():
            items = value if isinstance(value, (list, tuple)) else [value]
            arrays = []
            for item in items:
                try:
                    a = np.asarray(item, dtype=float)
                except (TypeError, ValueError):
                    raise ValueError(f"limits['{key}']: {value!r} is not numeric") from None
                if np.any(np.isnan(a)):
                    raise ValueError(f"limits['{key}'] contains NaN: {value!r}")
                arrays.append(a)
            if key in ORDERS and len(arrays) == 2:
                for side, a in zip(("lower", "upper"), arrays, strict=True):
                    _check_solvable(side, a, lambda *_, key=key: f"limits['{key}']")

    def to_dict(self) -> dict[str, Any]:
        """``{"lower": (3, n), "upper": (3, n), "slack": (3, n)}`` as nested lists.

        Unlimited bounds stay ``±inf`` floats (a JSON writer may spell them as
        strings such as ``"inf"``: :meth:`from_dict` reads both back).
        """
        return {k: getattr(self, k).tolist() for k in ("lower", "upper", "slack")}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], n: int | None = None) -> KinematicLimits:
        """Inverse of :meth:`to_dict` (also what a JSON dump of the dataclass's fields gives).

        Parameters
        ----------
        data : mapping
            ``"lower"``, ``"upper"`` and ``"slack"``, each ``(3, n)`` (numbers, or
            strings ``"inf"``/``"-inf"``).
        n : int, optional
            Required number of DoFs.

        Raises
        ------
        ValueError
            For missing or unknown keys, wrong shapes, lower > upper or a
            negative or infinite slack.
        """
        keys = {"lower", "upper", "slack"}
        if set(data) != keys:
            raise ValueError(f"limits as arrays need exactly the keys {sorted(keys)}")
        lo, hi, slack = (np.array(data[k], dtype=float) for k in ("lower", "upper", "slack"))
        shape = (3, lo.shape[-1] if n is None else n)
        for k, a in (("lower", lo), ("upper", hi), ("slack", slack)):
            if a.shape != shape:
                raise ValueError(f"limits['{k}'] must have shape {shape}, got {a.shape}")
        return cls(lo, hi, slack)

    @property
    def hard_lower(self) -> FloatArray:
        """``lower - slack``."""
        return self.lower - self.slack

    @property
    def hard_upper(self) -> FloatArray:
        """``upper + slack``."""
        return self.upper + self.slack
