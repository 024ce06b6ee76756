"""The one interface every DMP variant implements.

The data types (:class:`Demo`, :class:`State`, :class:`Trajectory`), the
:class:`Variant` base class with its input validation, the deferred-change
protocol (goal and via-point changes given between two steps take effect
together at the start of the next :meth:`Variant.step`) and the stopping rules
used by :meth:`Variant.rollout`.

A variant implements five hooks: :meth:`Variant._fit`, :meth:`Variant._start`,
:meth:`Variant._step`, and (when it claims the capability) the via-point and
reverse hooks.  Everything a user calls is validated here, once.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: Capabilities a variant may declare.
CAPABILITIES: frozenset[str] = frozenset(
    {"online_goal", "via_points", "reverse", "orientation", "kinematic_limits"}
)


class UnsupportedFeature(NotImplementedError):
    """Raised when a variant is asked for a feature it does not declare."""

    def __init__(self, variant: str, feature: str) -> None:
        super().__init__(f"variant '{variant}' does not support '{feature}'")
        self.variant = variant
        self.feature = feature


# --------------------------------------------------------------------------- #
# validation helpers
# --------------------------------------------------------------------------- #
def as_finite_array(value: ArrayLike, name: str, ndim: int | None = None) -> FloatArray:
    """Convert ``value`` to a float array, raising ``ValueError`` naming ``name``.

    Parameters
    ----------
    value : array_like
        The input.
    name : str
        Name used in error messages.
    ndim : int, optional
        Required number of dimensions.

    Returns
    -------
    numpy.ndarray
        A float64 copy of ``value``.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric: {exc}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def as_vector(value: ArrayLike, name: str, n: int) -> FloatArray:
    """Return ``value`` as a finite vector of length ``n`` (scalars allowed for ``n == 1``)."""
    arr = as_finite_array(value, name)
    if arr.ndim == 0 and n == 1:
        arr = arr.reshape(1)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got shape {arr.shape}")
    return arr


def positive_scalar(value: float, name: str) -> float:
    """Return ``value`` as a float, raising ``ValueError`` unless finite and > 0."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    if not math.isfinite(x) or x <= 0.0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return x


def finite_differences(t: FloatArray, y: FloatArray, method: str = "central") -> FloatArray:
    """Differentiate samples ``y`` (m, n) with respect to ``t`` (m,).

    Parameters
    ----------
    t, y : numpy.ndarray
        Sample times (strictly increasing) and values.
    method : {"central", "forward"}
        ``"central"``: second-order central differences inside, one-sided at
        the ends (``numpy.gradient``).  ``"forward"``: ``(y[j+1]-y[j])/(t[j+1]-t[j])``
        with a trailing zero, the convention of the paper's MATLAB scripts.

    Returns
    -------
    numpy.ndarray
        The derivative, same shape as ``y``.
    """
    if method == "central":
        if len(t) < 3:
            return np.gradient(y, t, axis=0, edge_order=1)
        return np.gradient(y, t, axis=0, edge_order=2)
    if method == "forward":
        d = np.zeros_like(y)
        d[:-1] = np.diff(y, axis=0) / np.diff(t)[:, None]
        return d
    raise ValueError(f"unknown finite-difference method '{method}' (use 'central' or 'forward')")


# --------------------------------------------------------------------------- #
# data types
# --------------------------------------------------------------------------- #
@dataclass(frozen=True, eq=False)
class Demo:
    """One demonstrated trajectory.

    Parameters
    ----------
    t : array_like, shape (m,)
        Strictly increasing sample times [s].
    y : array_like, shape (m, n) or (m,)
        Positions (a 1-D array is one DoF).
    dy, ddy : array_like, optional
        Velocities and accelerations, same shape as ``y``.  When absent they are
        computed by finite differences (``derivative`` selects the scheme).
    derivative : {"central", "forward"}
        Finite-difference scheme for missing derivatives.

    Raises
    ------
    ValueError
        If any array is non-finite, shapes disagree, fewer than 2 samples are
        given or ``t`` is not strictly increasing.
    """

    t: FloatArray
    y: FloatArray
    dy: FloatArray = field(default=None)  # type: ignore[assignment]
    ddy: FloatArray = field(default=None)  # type: ignore[assignment]
    derivative: str = "central"

    def __post_init__(self) -> None:
        t = as_finite_array(self.t, "Demo.t", ndim=1)
        y = as_finite_array(self.y, "Demo.y")
        if y.ndim == 1:
            y = y[:, None]
        if y.ndim != 2:
            raise ValueError(f"Demo.y must have shape (m, n), got shape {y.shape}")
        if y.shape[0] != t.shape[0]:
            raise ValueError(f"Demo.y has {y.shape[0]} samples but Demo.t has {t.shape[0]}")
        if t.shape[0] < 2:
            raise ValueError("Demo needs at least 2 samples")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0))
            raise ValueError(
                f"Demo.t must be strictly increasing (t[{k}]={t[k]!r} >= t[{k + 1}]={t[k + 1]!r})"
            )
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "y", y)
        for name, order in (("dy", 1), ("ddy", 2)):
            val = getattr(self, name)
            if val is None:
                base = y if order == 1 else self.dy
                val = finite_differences(t, base, self.derivative)
            else:
                val = as_finite_array(val, f"Demo.{name}")
                if val.ndim == 1:
                    val = val[:, None]
                if val.shape != y.shape:
                    raise ValueError(
                        f"Demo.{name} must have the shape of Demo.y {y.shape}, got {val.shape}"
                    )
            object.__setattr__(self, name, val)
        for name in ("t", "y", "dy", "ddy"):
            getattr(self, name).setflags(write=False)

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom ``n``."""
        return int(self.y.shape[1])

    @property
    def duration(self) -> float:
        """Demo duration ``T_d = t_m - t_1`` [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def phase(self) -> FloatArray:
        """Normalized phases ``s_j = (t_j - t_1) / T_d`` in [0, 1]."""
        return (self.t - self.t[0]) / self.duration

    @property
    def y0(self) -> FloatArray:
        """First demonstrated position."""
        return self.y[0].copy()

    @property
    def goal(self) -> FloatArray:
        """Last demonstrated position."""
        return self.y[-1].copy()


@dataclass
class State:
    """The state of one execution at one instant.

    Attributes
    ----------
    t : float
        Time since :meth:`Variant.start` [s].
    s : float
        Phase.
    y, dy, ddy : numpy.ndarray, shape (n,)
        Position, velocity and acceleration.
    """

    t: float
    s: float
    y: FloatArray
    dy: FloatArray
    ddy: FloatArray


@dataclass
class Trajectory:
    """A sampled execution.

    Attributes
    ----------
    t, s : numpy.ndarray, shape (M,)
        Times and phases.
    y, dy, ddy : numpy.ndarray, shape (M, n)
        Positions, velocities, accelerations.
    """

    t: FloatArray
    s: FloatArray
    y: FloatArray
    dy: FloatArray
    ddy: FloatArray

    @classmethod
    def from_states(cls, states: list[State]) -> Trajectory:
        """Stack a list of :class:`State` into a trajectory."""
        if not states:
            raise ValueError("cannot build a Trajectory from no states")
        return cls(
            t=np.array([st.t for st in states], dtype=float),
            s=np.array([st.s for st in states], dtype=float),
            y=np.array([st.y for st in states], dtype=float),
            dy=np.array([st.dy for st in states], dtype=float),
            ddy=np.array([st.ddy for st in states], dtype=float),
        )

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom."""
        return int(self.y.shape[1])

    def __len__(self) -> int:
        return int(self.t.shape[0])


@dataclass(frozen=True)
class StoppingRule:
    """When :meth:`Variant.rollout` (and the scenario runner) stop.

    ``fixed_duration=True``: stop once ``t`` reaches the commanded duration
    (the gmp_lib baselines, no convergence tail).  Otherwise (paper Sec. 4,
    spec §5.11) stop when ``t >= T_f + extra_time`` and ``||y - g|| <
    position_tol`` and ``||dy|| < velocity_tol``, or when ``t >= max_factor·T_f``.
    """

    fixed_duration: bool = False
    extra_time: float = 0.05
    position_tol: float = 1e-3
    velocity_tol: float = 5e-3
    max_factor: float = 1.4

    def done(self, state: State, goal: FloatArray, duration: float) -> bool:
        """Return True when an execution with this rule has finished."""
        eps = 1e-9 * duration
        if self.fixed_duration:
            return state.t >= duration - eps
        if state.t >= self.max_factor * duration - eps:
            return True
        return (
            state.t >= duration + self.extra_time - eps
            and float(np.linalg.norm(state.y - goal)) < self.position_tol
            and float(np.linalg.norm(state.dy)) < self.velocity_tol
        )

    def converged(self, state: State, goal: FloatArray, duration: float) -> bool:
        """True when the convergence criteria hold (False for a ``max_factor`` abort)."""
        if self.fixed_duration:
            return state.t >= duration * (1 - 1e-9)
        return (
            float(np.linalg.norm(state.y - goal)) < self.position_tol
            and float(np.linalg.norm(state.dy)) < self.velocity_tol
        )


CONVERGE = StoppingRule()
FIXED_DURATION = StoppingRule(fixed_duration=True)


@dataclass
class Changes:
    """Changes given between two steps, applied together by the next step.

    Attributes
    ----------
    goal : numpy.ndarray or None
        New goal, or None if unchanged.
    removed : tuple of str
        Active via-point groups to take out (removed or replaced groups).
    added : dict
        Groups to add: name -> (points (L, n), phases (L,) or None).
    """

    goal: FloatArray | None = None
    removed: tuple[str, ...] = ()
    added: dict[str, tuple[FloatArray, FloatArray | None]] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return self.goal is not None or bool(self.removed) or bool(self.added)


# --------------------------------------------------------------------------- #
# the base class
# --------------------------------------------------------------------------- #
class Variant(ABC):
    """Base class of every DMP variant.

    Subclasses set the class attributes ``name`` (registry id), ``label``
    (display name) and ``capabilities``, take their hyper-parameters as
    constructor keywords and implement the underscore hooks.

    Notes
    -----
    Changes requested between two steps (:meth:`set_goal`,
    :meth:`set_via_points`, :meth:`clear_via_points`) are collected and handed
    to the next :meth:`_step` as one :class:`Changes`, so the result does not
    depend on the order of the calls.  A variant applies them in this order:
    take out removed or replaced groups, run its per-cycle update with the
    current goal, add new groups (their phases searched against the updated
    reference).
    """

    name: ClassVar[str] = ""
    label: ClassVar[str] = ""
    capabilities: ClassVar[frozenset[str]] = frozenset()
    #: Scenario features this variant needs (e.g. ``"kinematic_limits"`` for a
    #: limits controller, ``"orientation"`` for a pose variant): it is not
    #: applicable to scenarios that do not ask for them.
    requires: ClassVar[frozenset[str]] = frozenset()
    #: The rule :meth:`rollout` uses unless told otherwise.
    stopping: ClassVar[StoppingRule] = CONVERGE

    def __init__(self) -> None:
        self.demo_: Demo | None = None
        self._state: State | None = None
        self._goal: FloatArray | None = None
        self._y0: FloatArray | None = None
        self._duration: float = 0.0
        self._active_groups: set[str] = set()
        self._pending_goal: FloatArray | None = None
        self._pending_groups: dict[str, tuple[FloatArray, FloatArray | None] | None] = {}

    # ----------------------------------------------------------------- info
    def get_params(self) -> dict[str, Any]:
        """Hyper-parameters as given to the constructor (for reports and reproducibility)."""
        return dict(getattr(self, "_params", {}))

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({params})"

    @property
    def n_dof(self) -> int:
        """Number of DoFs of the fitted demo."""
        return self._require_fit().n_dof

    @property
    def state(self) -> State:
        """The current state of the running execution."""
        if self._state is None:
            raise RuntimeError(f"{self.name}: call start() before using the execution state")
        return self._state

    @property
    def goal(self) -> FloatArray:
        """The goal in force (pending changes not yet applied are not included)."""
        if self._goal is None:
            raise RuntimeError(f"{self.name}: call start() first")
        return self._goal.copy()

    @property
    def duration(self) -> float:
        """The commanded duration ``T_f`` of the running execution."""
        return self._duration

    def supports(self, feature: str) -> bool:
        """Return True if this variant declares ``feature``."""
        return feature in self.capabilities

    def _require(self, feature: str) -> None:
        if feature not in self.capabilities:
            raise UnsupportedFeature(self.name or type(self).__name__, feature)

    def _require_fit(self) -> Demo:
        if self.demo_ is None:
            raise RuntimeError(f"{self.name}: call fit(demo) first")
        return self.demo_

    def _require_started(self) -> None:
        if self._state is None:
            raise RuntimeError(f"{self.name}: call start(y0, goal, duration) first")

    # ------------------------------------------------------------ public API
    def fit(self, demo: Demo) -> Self:
        """Learn from one demonstration.

        Parameters
        ----------
        demo : Demo
            The demonstration.

        Returns
        -------
        Variant
            ``self``.
        """
        if not isinstance(demo, Demo):
            raise TypeError(f"fit() expects a Demo, got {type(demo).__name__}")
        self._fit(demo)
        self.demo_ = demo
        self._state = None
        return self

    def start(self, y0: ArrayLike, goal: ArrayLike, duration: float) -> State:
        """Begin one execution from ``y0`` towards ``goal`` lasting ``duration``.

        Returns
        -------
        State
            The initial state (t = 0).
        """
        n = self._require_fit().n_dof
        y0 = as_vector(y0, "y0", n)
        goal = as_vector(goal, "goal", n)
        duration = positive_scalar(duration, "duration")
        self._y0, self._goal, self._duration = y0, goal, duration
        self._active_groups = set()
        self._pending_goal = None
        self._pending_groups = {}
        self._state = self._start(y0.copy(), goal.copy(), duration)
        return self._state

    def set_goal(self, goal: ArrayLike) -> None:
        """Change the goal; takes effect at the next :meth:`step`."""
        self._require("online_goal")
        self._require_started()
        self._pending_goal = as_vector(goal, "goal", self.n_dof)

    def set_via_points(
        self, group: str, points: ArrayLike, phases: ArrayLike | None = None
    ) -> None:
        """Set (replace) the via-point group ``group``; takes effect at the next step.

        Parameters
        ----------
        group : str
            Group name (e.g. ``"obstacle"``).
        points : array_like, shape (L, n)
            Via-points in traversal order.  An empty array removes the group.
        phases : array_like, shape (L,), optional
            Phases of the points; searched against the reference when omitted.
        """
        self._require("via_points")
        self._require_started()
        if not isinstance(group, str) or not group:
            raise ValueError(f"via-point group name must be a non-empty string, got {group!r}")
        n = self.n_dof
        pts = as_finite_array(points, f"via-points of group '{group}'")
        if pts.size == 0:
            self.clear_via_points(group)
            return
        if pts.ndim == 1 and n == 1:
            pts = pts[:, None]
        if pts.ndim != 2 or pts.shape[1] != n:
            raise ValueError(
                f"via-points of group '{group}' must have shape (L, {n}), got {pts.shape}"
            )
        ph = None
        if phases is not None:
            ph = as_finite_array(phases, f"phases of group '{group}'", ndim=1)
            if ph.shape[0] != pts.shape[0]:
                raise ValueError(
                    f"group '{group}': {ph.shape[0]} phases for {pts.shape[0]} via-points"
                )
            if np.any(ph < 0) or np.any(ph > 1) or np.any(np.diff(ph) < 0):
                raise ValueError(
                    f"phases of group '{group}' must be non-decreasing and within [0, 1]"
                )
        self._pending_groups[group] = (pts, ph)

    def clear_via_points(self, group: str) -> None:
        """Remove the via-point group ``group`` at the next step."""
        self._require("via_points")
        self._require_started()
        if group not in self._active_groups and group not in self._pending_groups:
            raise KeyError(f"no via-point group named '{group}'")
        if group in self._active_groups:
            self._pending_groups[group] = None
        else:
            del self._pending_groups[group]

    @property
    def via_point_groups(self) -> tuple[str, ...]:
        """Names of the active via-point groups."""
        return tuple(sorted(self._active_groups))

    def step(self, dt: float) -> State:
        """Advance the execution by ``dt`` seconds, applying pending changes first.

        Returns
        -------
        State
            The state at ``t + dt``.
        """
        self._require_started()
        dt = positive_scalar(dt, "dt")
        changes = self._take_changes()
        self._state = self._step(dt, changes)
        return self._state

    def reverse(self, duration: float | None = None) -> State:
        """Start executing the adapted path backwards, from the current state to its start.

        Parameters
        ----------
        duration : float, optional
            Duration of the reverse motion (default: the forward duration).
        """
        self._require("reverse")
        self._require_started()
        duration = self._duration if duration is None else positive_scalar(duration, "duration")
        self._state = self._reverse(duration)
        return self._state

    def rollout(
        self,
        y0: ArrayLike,
        goal: ArrayLike,
        duration: float,
        dt: float,
        stopping: StoppingRule | None = None,
    ) -> Trajectory:
        """Run one execution with a constant goal until the stopping rule holds.

        Parameters
        ----------
        y0, goal : array_like, shape (n,)
            Start and goal.
        duration : float
            Commanded duration ``T_f`` [s].
        dt : float
            Control period [s].
        stopping : StoppingRule, optional
            Defaults to the variant's :attr:`stopping`.

        Returns
        -------
        Trajectory
        """
        dt = positive_scalar(dt, "dt")
        rule = self.stopping if stopping is None else stopping
        state = self.start(y0, goal, duration)
        states = [state]
        g = self.goal
        while not rule.done(state, g, duration):
            h = dt
            if rule.fixed_duration:
                h = min(dt, duration - state.t)
            state = self.step(h)
            states.append(state)
        return Trajectory.from_states(states)

    # --------------------------------------------------------------- hooks
    @abstractmethod
    def _fit(self, demo: Demo) -> None:
        """Learn from ``demo`` (validated)."""

    @abstractmethod
    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        """Initialise an execution; return the initial state."""

    @abstractmethod
    def _step(self, dt: float, changes: Changes) -> State:
        """Apply ``changes``, advance by ``dt`` and return the new state."""

    def _reverse(self, duration: float) -> State:  # pragma: no cover - capability-guarded
        raise UnsupportedFeature(self.name, "reverse")

    # ------------------------------------------------------------ internal
    def _take_changes(self) -> Changes:
        goal = self._pending_goal
        if goal is None and not self._pending_groups:
            return Changes()
        removed: list[str] = []
        added: dict[str, tuple[FloatArray, FloatArray | None]] = {}
        for name, spec in self._pending_groups.items():
            if name in self._active_groups:
                removed.append(name)
                self._active_groups.discard(name)
            if spec is not None:
                added[name] = spec
                self._active_groups.add(name)
        self._pending_goal = None
        self._pending_groups = {}
        if goal is not None:
            self._goal = goal
        return Changes(goal=goal, removed=tuple(removed), added=added)


def store_params(obj: Variant, params: Mapping[str, Any]) -> None:
    """Record constructor keywords on ``obj`` for :meth:`Variant.get_params`."""
    obj._params = {k: v for k, v in params.items() if k not in ("self", "__class__")}  # type: ignore[attr-defined]
