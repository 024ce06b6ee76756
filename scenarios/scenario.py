"""Declarative scenarios and the record of one executed cell.

A :class:`Scenario` is data: which demo, start, goal, duration, control
period, timed :class:`Event` s (goal change, via-point group set or removed),
the stopping rule and per-variant settings.  The runner applies events only
through the public :class:`dmpbench.variants.Variant` interface, so every variant,
plug-ins included, runs on every scenario whose capabilities it declares.

Scenarios register by name in a module-level registry (:func:`register`),
and suites are named groups of scenarios (:func:`register_suite`).

Every scenario hands :data:`KERNELS_PER_DOF`, the grid's one basis size, to every
ranked variant that declares a basis (:meth:`Scenario.params_for`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Final, Literal

import numpy as np

from .. import variants
from ..registry import Registry
from ..variants import Demo, StoppingRule, Trajectory
from ..variants.basis import with_basis
from .plant import Plant

EventKind = Literal["goal", "via_points", "clear_via_points"]

#: Basis functions (kernels) per DoF of every variant with a basis, built-in and peer:
#: the paper's value for its DMPs (Sec. 4; docs/method-scenarios.md §5).  The
#: kinematic-limits variants get it for their reference generator; their MPC keeps
#: the paper's 30 truncated kernels.
KERNELS_PER_DOF: Final = 25


@dataclass(frozen=True)
class Event:
    """A change applied during execution, before the first step starting at/after ``t``.

    Attributes
    ----------
    t : float
        Event time [s].
    kind : {"goal", "via_points", "clear_via_points"}
        What changes.
    goal : tuple of float, optional
        New goal (``kind == "goal"``).
    group : str, optional
        Via-point group name (via-point kinds).
    points : tuple of tuple of float, optional
        Via-points (L, n) in traversal order (``kind == "via_points"``).
    phases : tuple of float, optional
        Explicit phases of the points (searched by the variant when None).
    strict : bool
        Fire at the first step with ``t_k > t`` instead of ``t_k >= t``
        (the paper's "first step with t > 1.8 s").
    """

    t: float
    kind: EventKind
    goal: tuple[float, ...] | None = None
    group: str | None = None
    points: tuple[tuple[float, ...], ...] | None = None
    phases: tuple[float, ...] | None = None
    strict: bool = False

    def __post_init__(self) -> None:
        if self.kind not in ("goal", "via_points", "clear_via_points"):
            raise ValueError(f"unknown event kind '{self.kind}'")
        if self.kind == "goal" and self.goal is None:
            raise ValueError("a 'goal' event needs a goal")
        if self.kind != "goal" and not self.group:
            raise ValueError(f"a '{self.kind}' event needs a group name")
        if self.kind == "via_points" and not self.points:
            raise ValueError("a 'via_points' event needs points")

    def due(self, t: float, dt: float) -> bool:
        """True when the event fires before a step that starts at ``t``."""
        tol = 1e-9 * max(dt, 1e-12)
        return t > self.t + tol if self.strict else t >= self.t - tol

    @property
    def capability(self) -> str:
        """The variant capability this event needs."""
        return "online_goal" if self.kind == "goal" else "via_points"


@dataclass(frozen=True)
class Scenario:
    """One generalization task.

    Attributes
    ----------
    name : str
        Registry id.
    demo : str
        Demo name for :func:`dmpbench.scenarios.demos.load`.
    goal : tuple of float
        Initial goal.
    dt : float
        Control period [s].
    y0 : tuple of float, optional
        Start (default: the demo's first sample).
    duration : float, optional
        Commanded duration ``T_f`` (default: the demo duration).
    events : tuple of Event
        Timed changes, applied in time order.
    stopping : StoppingRule, optional
        Stopping rule (default: each variant's own).
    variant_params : mapping
        Per-variant constructor keywords (e.g. the baselines' paper settings),
        keyed by variant name.
    requires : frozenset of str
        Capabilities needed beyond those implied by the events.
    description : str
        One line for ``dmpbench list`` and reports.
    figure : str
        The paper figure it reproduces, if any.
    extras : mapping
        Scenario data used by metrics and figures (obstacle/box geometry,
        limits, ...).
    demo_derivative : str
        How the demo's derivatives are computed for training.
    plant : Plant, optional
        The robot between command and measurement (docs/method-scenarios.md
        §9); None (default): perfect tracking, executed open loop.
    """

    name: str
    demo: str
    goal: tuple[float, ...]
    dt: float
    y0: tuple[float, ...] | None = None
    duration: float | None = None
    events: tuple[Event, ...] = ()
    stopping: StoppingRule | None = None
    variant_params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    requires: frozenset[str] = frozenset()
    description: str = ""
    figure: str = ""
    extras: Mapping[str, Any] = field(default_factory=dict)
    demo_derivative: str = "forward"
    plant: Plant | None = None

    def __post_init__(self) -> None:
        if not self.dt > 0:
            raise ValueError(f"scenario '{self.name}': dt must be > 0, got {self.dt!r}")
        if self.duration is not None and not self.duration > 0:
            raise ValueError(f"scenario '{self.name}': duration must be > 0")
        object.__setattr__(self, "events", tuple(sorted(self.events, key=lambda e: e.t)))
        if self.plant is not None and not isinstance(self.plant, Plant):
            raise TypeError(f"scenario '{self.name}': plant must be a Plant, got {self.plant!r}")

    @property
    def capabilities(self) -> frozenset[str]:
        """Every capability a variant needs to run this scenario."""
        return frozenset(self.requires) | {e.capability for e in self.events}

    def load_demo(self) -> Demo:
        """Load the scenario's demonstration."""
        from . import demos

        return demos.load(self.demo, derivative=self.demo_derivative)

    def start(self, demo: Demo) -> np.ndarray:
        """The start position ``y0`` (the demo's first sample by default)."""
        return demo.y0 if self.y0 is None else np.asarray(self.y0, dtype=float)

    def commanded_duration(self, demo: Demo) -> float:
        """``T_f`` (the demo duration by default)."""
        return demo.duration if self.duration is None else float(self.duration)

    def final_goal(self) -> np.ndarray:
        """The goal after the last goal event."""
        g = self.goal
        for e in self.events:
            if e.kind == "goal":
                g = e.goal  # type: ignore[assignment]
        return np.asarray(g, dtype=float)

    def params_for(self, variant: str) -> dict[str, Any]:
        """Constructor keywords this scenario sets for ``variant``.

        Its own :attr:`variant_params`, and :data:`KERNELS_PER_DOF` at the
        variant's ``basis_parameter`` unless those set it.  A labelled second
        configuration (``name@configuration``, not ranked:
        :func:`dmpbench.variants.registry.is_ranked`) and a variant without a basis
        get only their own settings; so does an unknown name (it fails where the
        variant is created).
        """
        own = dict(self.variant_params.get(variant, {}))
        if not variants.is_ranked(variant):
            return own
        try:
            cls = variants.get(variant)
        except ValueError:
            return own
        return with_basis(own, cls.basis_parameter, KERNELS_PER_DOF)


@dataclass
class CellResult:
    """What one (scenario, variant) execution produced; metrics read this.

    Attributes
    ----------
    scenario : Scenario
    variant : str
        Variant name.
    demo : variants.Demo
    trajectory : variants.Trajectory or None
        The executed trajectory (None when not applicable or failed).
    step_times : numpy.ndarray
        Wall time of each control step [s].
    params : dict
        Variant hyper-parameters used.
    status : {"ok", "not_applicable", "failed"}
    note : str
        Why a cell is not applicable or failed.
    info : dict
        Variant-specific extras (e.g. assigned via-point phases per event).
    """

    scenario: Scenario
    variant: str
    demo: Demo
    trajectory: Trajectory | None
    step_times: np.ndarray
    params: dict[str, Any] = field(default_factory=dict)
    status: str = "ok"
    note: str = ""
    info: dict[str, Any] = field(default_factory=dict)


# --------------------------------------------------------------------------- #
# registries
# --------------------------------------------------------------------------- #
#: Entry-point group of scenario plug-ins.
SCENARIOS_GROUP = "dmpbench.scenarios"

_SUITES: dict[str, Callable[[], list[str]]] = {}
_PROVIDERS: dict[str, Callable[[], Iterable[Scenario]]] = {}


def _validate(scenario: Scenario) -> None:
    if not isinstance(scenario, Scenario):
        raise TypeError(f"register() expects a Scenario, got {type(scenario).__name__}")


def _from_entry_point(ep_name: str, obj: Any) -> list[Scenario]:
    """An entry point names a Scenario, or a callable returning one or an iterable of them."""
    if not isinstance(obj, Scenario):
        if not callable(obj):
            raise TypeError(f"entry point must name a Scenario or a callable, got {obj!r}")
        obj = obj()
    items = [obj] if isinstance(obj, Scenario) else list(obj) if isinstance(obj, Iterable) else []
    if not items or not all(isinstance(sc, Scenario) for sc in items):
        raise TypeError(f"entry point '{ep_name}' did not give Scenario objects (got {obj!r})")
    return items


def _expand(prefix: str | None = None) -> None:
    """Run the providers whose prefix ``prefix`` starts with (all for None), once each."""
    for key in [k for k in _PROVIDERS if prefix is None or prefix.startswith(k)]:
        provide = _PROVIDERS.pop(key)
        for scenario in provide():
            register(scenario)


#: The registered scenarios by name (a :class:`dmpbench.registry.Registry`).
SCENARIOS: Registry[Scenario] = Registry(
    "scenario",
    group=SCENARIOS_GROUP,
    from_entry_point=_from_entry_point,
    validate=_validate,
)
SCENARIOS.add_source(_expand)
#: The live name -> scenario mapping of :data:`SCENARIOS` (tests remove entries from it).
_SCENARIOS: dict[str, Scenario] = SCENARIOS.entries


def register_provider(prefix: str, provide: Callable[[], Iterable[Scenario]]) -> None:
    """Register scenarios lazily: ``provide()`` runs once, when a name starting with
    ``prefix`` is looked up or the full list is asked for (large data-driven grids)."""
    _PROVIDERS[prefix] = provide


def register(scenario: Scenario) -> Scenario:
    """Register ``scenario`` under its name.

    Registering an equal definition again (a module reload, a plug-in group
    discovered twice) is a no-op.

    Raises
    ------
    TypeError
        If ``scenario`` is not a :class:`Scenario`.
    ValueError
        If another definition is already registered under the name (a plug-in
        must not silently replace a scenario that reports are built on); the
        message names the fields in which they differ.
    """
    return SCENARIOS.register(scenario)


def unregister(name: str) -> None:
    """Remove the scenario ``name`` from the registry (for tests and plug-in reloading)."""
    SCENARIOS.unregister(name)


def get(name: str) -> Scenario:
    """Return the scenario ``name``; ``ValueError`` lists the known ones."""
    return SCENARIOS.get(name)


def available() -> list[str]:
    """Sorted scenario names (built-ins, lazily provided grids and plug-ins)."""
    return SCENARIOS.available()


def register_suite(name: str, members: Iterable[str] | Callable[[], list[str]]) -> None:
    """Register a suite: a fixed list of scenario names or a callable returning one."""
    if callable(members):
        _SUITES[name] = members  # type: ignore[assignment]
    else:
        fixed = list(members)
        _SUITES[name] = lambda: fixed


def suite(name: str) -> list[str]:
    """Scenario names of suite ``name``."""
    try:
        return _SUITES[name]()
    except KeyError:
        raise ValueError(f"unknown suite '{name}'; available: {', '.join(suites())}") from None


def suites() -> list[str]:
    """Sorted suite names."""
    return sorted(_SUITES)
