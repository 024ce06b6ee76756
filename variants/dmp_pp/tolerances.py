"""The per-constraint tolerances ε of DMP++'s recursive update (docs/method.md §5.7, Remark 4)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class Tolerances:
    """Per-constraint ε of the recursive update (docs/method.md §5.7, Remark 4).

    Attributes
    ----------
    initial, final : tuple of float
        Position, velocity, acceleration ε at s = 0 and s = 1.
    state : tuple of float
        Position, velocity, acceleration ε of the current-state constraints.
    via : float
        Via-point position ε.
    """

    initial: tuple[float, float, float]
    final: tuple[float, float, float]
    state: tuple[float, float, float]
    via: float

    def __post_init__(self) -> None:
        for name in ("initial", "final", "state"):
            vals = getattr(self, name)
            if len(vals) != 3 or any(not (v > 0) for v in vals):
                raise ValueError(f"Tolerances.{name} must be three values > 0, got {vals!r}")
        if not self.via > 0:
            raise ValueError(f"Tolerances.via must be > 0, got {self.via!r}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready ``{"initial": [..], "final": [..], "state": [..], "via": ε}``."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Tolerances:
        """Inverse of :meth:`to_dict` (sequences become tuples; unknown keys raise)."""
        unknown = set(data) - {"initial", "final", "state", "via"}
        if unknown:
            raise ValueError(f"unknown Tolerances keys {sorted(unknown)}")
        return cls(
            tuple(float(x) for x in data["initial"]),  # type: ignore[arg-type]
            tuple(float(x) for x in data["final"]),  # type: ignore[arg-type]
            tuple(float(x) for x in data["state"]),  # type: ignore[arg-type]
            float(data["via"]),
        )


#: ε of the authors' MATLAB simulations (reproduce the figures).
SIMULATION_TOLERANCES = Tolerances(
    (1e-10, 1e-7, 1e-7), (1e-10, 1e-7, 1e-7), (1e-7, 1e-7, 1e-6), 1e-8
)
#: ε printed in the paper (and used in its experiments).
PAPER_TOLERANCES = Tolerances((1e-9, 1e-7, 1e-7), (1e-9, 1e-7, 1e-7), (1e-6, 1e-6, 1e-4), 1e-7)
_NAMED = {"simulation": SIMULATION_TOLERANCES, "paper": PAPER_TOLERANCES}


def resolve_tolerances(
    spec: str | Tolerances | Mapping[str, Any], adapt_to_state: bool = False
) -> Tolerances:
    """The :class:`Tolerances` named or described by ``spec``.

    Parameters
    ----------
    spec : {"simulation", "paper"}, Tolerances or mapping
        A name, an instance, or its :meth:`Tolerances.to_dict` form (as
        recorded in a run's ``meta.json``).
    adapt_to_state : bool
        The named ``"simulation"`` set becomes ``"paper"`` (the state
        constraints then use the paper's ε).
    """
    if isinstance(spec, Tolerances):
        return spec
    if isinstance(spec, str):
        if spec not in _NAMED:
            raise ValueError(
                f"unknown tolerances '{spec}' (use 'simulation', 'paper' or Tolerances)"
            )
        if adapt_to_state and spec == "simulation":
            spec = "paper"
        return _NAMED[spec]
    if isinstance(spec, Mapping):
        return Tolerances.from_dict(spec)
    raise TypeError(f"tolerances must be a name, Tolerances or a mapping, got {spec!r}")
