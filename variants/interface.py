"""The one interface every DMP variant implements: the :class:`Variant` base class.

It validates every public call once (inputs, capabilities, call order), runs
the deferred-change protocol (goal and via-point changes given between two
steps take effect together at the start of the next :meth:`Variant.step`) and
the stopping rules of :meth:`Variant.rollout`, and reads the hyper-parameters
back from the constructor signature (:meth:`Variant.get_params`).

A variant implements the hooks :meth:`Variant._fit`, :meth:`Variant._start`,
:meth:`Variant._step`, and (when it claims the capability) the reverse hook;
:meth:`Variant._normalize_point` and :meth:`Variant._normalize_via_points`
map inputs onto its coordinates (e.g. unit quaternions) before the checks.
The data types live in :mod:`dmpbench.variants.data` and the validation
helpers in :mod:`dmpbench.variants.core.inputs`; both are re-exported here.
"""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from functools import cache
from typing import Any, ClassVar, Final, Self

import numpy as np
from numpy.typing import ArrayLike

from .basis import basis_path, basis_value
from .core.inputs import (
    FloatArray,
    as_finite_array,
    as_vector,
    integer,
    positive_scalar,
    vector_shape,
)
from .data import (
    CONVERGE,
    FIXED_DURATION,
    Changes,
    Demo,
    State,
    StoppingRule,
    Trajectory,
    finite_differences,
    per_instance,
)

__all__ = [
    "CAPABILITIES",
    "CONVERGE",
    "FIXED_DURATION",
    "Changes",
    "Demo",
    "FloatArray",
    "State",
    "StoppingRule",
    "Trajectory",
    "UnsupportedFeature",
    "Variant",
    "as_finite_array",
    "as_vector",
    "finite_differences",
    "per_instance",
    "positive_scalar",
    "rate_count",
]

#: Capabilities a variant may declare.
CAPABILITIES: frozenset[str] = frozenset(
    {"online_goal", "via_points", "reverse", "orientation", "kinematic_limits", "measured_state"}
)

#: The longest step :meth:`Variant.step` takes, in commanded durations of the execution
#: (docs/plugins.md §2.1); a variant may bound it further (:meth:`Variant._step_limit`).
MAX_STEP_DURATIONS: Final = 10.0

#: The arrays of a :class:`Demo` that :meth:`Variant.fit` hands to the variant as its own copies.
_DEMO_ARRAYS: Final = ("t", "y", "dy", "ddy")


def rate_count(n_dof: int, capabilities: frozenset[str]) -> int:
    """Entries of a state's ``dy`` and ``ddy`` for ``n_dof`` coordinates of ``y``.

    ``n_dof``, except for a variant with the ``"orientation"`` capability: its unit
    quaternion (4 coordinates) has the 3 rates of the angular velocity ``ω``, so a pose
    ``[p, Q]`` (7) has the rates ``[ṗ, ω]`` (6) (docs/method-pose.md §3).
    """
    return n_dof - 1 if "orientation" in capabilities else n_dof


class UnsupportedFeature(NotImplementedError):
    """Raised when a variant is asked for a feature it does not declare."""

    def __init__(self, variant: str, feature: str) -> None:
        super().__init__(f"variant '{variant}' does not support '{feature}'")
        self.variant = variant
        self.feature = feature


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
    # label, capabilities and stopping are declared by the class; a variant whose instances
    # differ (capabilities that depend on a parameter, an orientation variant taking them from
    # the variant it runs) computes them per instance with :class:`per_instance`.
    label: str = ""
    capabilities: frozenset[str] = frozenset()
    #: Scenario features this variant needs (e.g. ``"kinematic_limits"`` for a
    #: limits controller, ``"orientation"`` for a pose variant): it is not
    #: applicable to scenarios that do not ask for them.
    requires: ClassVar[frozenset[str]] = frozenset()
    #: The rule :meth:`rollout` uses unless told otherwise.
    stopping: StoppingRule = CONVERGE
    #: The constructor keyword setting the number of basis functions per DoF
    #: (``"n_kernels"``; ``"keyword.key"`` for a key of a mapping keyword), None
    #: without a basis.  The scenarios set it to the grid's size; :attr:`basis_size`
    #: reads it back (docs/plugins.md §2.3, :mod:`dmpbench.variants.basis`).
    basis_parameter: ClassVar[str | None] = None

    def __new__(cls, *args: Any, **kwargs: Any) -> Self:
        """Refuse a non-integer for a constructor parameter annotated ``int``, before ``__init__``.

        One check for every variant (built-in or plug-in): ``n_kernels=2.5``,
        ``"25"`` or ``True`` raise ``TypeError`` naming the class and the
        parameter instead of becoming ``2``, ``25`` or ``1``; an integral float
        (``25.0``) is accepted.  ``copy`` and ``pickle`` call ``__new__`` with no
        arguments: nothing to check.
        """
        if args or kwargs:
            _check_integer_parameters(cls, args, kwargs)
        return super().__new__(cls)

    def __init__(self) -> None:
        self.demo_: Demo | None = None
        self._state: State | None = None
        self._goal: FloatArray | None = None
        self._y0: FloatArray | None = None
        self._duration: float = 0.0
        self._max_dt: float | None = None  # max_step, set by start()
        self._active_groups: set[str] = set()
        self._pending_goal: FloatArray | None = None
        self._pending_groups: dict[str, tuple[FloatArray, FloatArray | None] | None] = {}

    # ----------------------------------------------------------------- info
    def get_params(self) -> dict[str, Any]:
        """Hyper-parameters read back from the constructor signature (the scikit-learn way).

        Every parameter of ``type(self).__init__`` is read from the attribute of
        the same name, which the constructor sets to the argument unchanged (or
        to an equivalent canonical value, e.g. ``int(n_kernels)``).  A
        ``**kwargs`` parameter is read from the mapping stored under its name
        and merged in, so ``type(v)(**v.get_params())`` rebuilds ``v``.

        Returns
        -------
        dict
            Parameter name -> value, in signature order.

        Raises
        ------
        TypeError
            If the constructor takes ``*args`` (positional-only hyper-parameters
            cannot be rebuilt by keyword) or a parameter is not stored as an
            attribute of the same name (the message names the class and the
            parameter).
        """
        cls = type(self)
        out: dict[str, Any] = {}
        for p in _constructor_parameters(cls):
            if p.kind is inspect.Parameter.VAR_POSITIONAL:
                raise TypeError(f"{cls.__name__}.__init__ takes *{p.name}: use keyword parameters")
            try:
                value = getattr(self, p.name)
            except AttributeError:
                raise TypeError(
                    f"{cls.__name__}.get_params(): constructor parameter '{p.name}' is not "
                    f"stored as the attribute self.{p.name} (set it in __init__)"
                ) from None
            if p.kind is inspect.Parameter.VAR_KEYWORD:
                out.update(value)
            else:
                out[p.name] = value
        return out

    def __repr__(self) -> str:
        try:
            params = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        except TypeError:  # a constructor parameter not stored: get_params() says which
            params = "..."
        return f"{type(self).__name__}({params})"

    @property
    def basis_size(self) -> int | None:
        """Basis functions per DoF of this instance, None for a variant without a basis.

        The value of the constructor keyword :attr:`basis_parameter`, or its
        default when it was not given; a variant whose basis is set deeper (a
        pose variant's position variant, a reference generator's default)
        overrides this.
        """
        name = type(self).basis_parameter
        if name is None:
            return None
        value = basis_value(self.get_params(), name)
        if value is None:
            first = basis_path(name)[0]
            defaults = {
                p.name: p.default
                for p in _constructor_parameters(type(self))
                if p.default is not inspect.Parameter.empty
            }
            value = basis_value({first: defaults.get(first)}, name)
        return value

    @property
    def n_dof(self) -> int:
        """Number of DoFs of the fitted demo."""
        return self._require_fit().n_dof

    @property
    def n_rates(self) -> int:
        """Entries of ``State.dy`` and ``State.ddy``: :func:`rate_count` of :attr:`n_dof`."""
        return rate_count(self.n_dof, self.capabilities)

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

    @property
    def max_step(self) -> float:
        """The longest ``dt`` [s] :meth:`step` accepts in the running execution.

        :data:`MAX_STEP_DURATIONS` commanded durations, or less where the
        variant bounds its own step (:meth:`_step_limit`, e.g. a sub-stepping
        integrator: at most :data:`~dmpbench.variants.core.dynamics.MAX_SUBSTEPS`
        sub-steps); docs/plugins.md §2.1.
        """
        self._require_started()
        if self._max_dt is None:  # a subclass's start() that does not call Variant.start
            self._max_dt = min(MAX_STEP_DURATIONS * self._duration, self._step_limit())
        return self._max_dt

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

        The variant's hook is handed a private copy of ``demo`` (read-only
        arrays), so nothing it does can change the demo other variants are
        fitted on (a scenario's demo is shared within a process).

        Parameters
        ----------
        demo : Demo
            The demonstration.

        Returns
        -------
        Variant
            ``self``.

        Raises
        ------
        RuntimeError
            If the hook changed its copy of the demo (made an array writeable
            again, or wrote through its base): inputs are read-only
            (docs/plugins.md §2.1).  The message names the array.
        """
        if not isinstance(demo, Demo):
            raise TypeError(f"fit() expects a Demo, got {type(demo).__name__}")
        own, views = _private_copy(demo)
        self._fit(own)
        changed = [
            name
            for name, (buf, view) in views.items()
            if getattr(own, name) is not view or not np.array_equal(buf, getattr(demo, name))
        ]
        if changed:
            raise RuntimeError(
                f"{self.name or type(self).__name__}: fit() changed its input demo "
                f"({', '.join(f'Demo.{k}' for k in changed)}); a variant must not write to its "
                "inputs (docs/plugins.md §2.1)"
            )
        self.demo_ = demo
        # The execution of the previous fit is over: its goal, start and
        # via-point groups no longer exist (they may not even have its DoFs).
        self._state = None
        self._goal = self._y0 = None
        self._duration = 0.0
        self._active_groups = set()
        self._pending_goal = None
        self._pending_groups = {}
        return self

    def start(self, y0: ArrayLike, goal: ArrayLike, duration: float) -> State:
        """Begin one execution from ``y0`` towards ``goal`` lasting ``duration``.

        Returns
        -------
        State
            The initial state (t = 0).
        """
        n = self._require_fit().n_dof
        y0 = as_vector(self._normalize_point(as_finite_array(y0, "y0"), "y0", None), "y0", n)
        goal = as_finite_array(goal, "goal")
        goal = as_vector(self._normalize_point(goal, "goal", y0), "goal", n)
        duration = positive_scalar(duration, "duration")
        self._y0, self._goal, self._duration = y0, goal, duration
        self._active_groups = set()
        self._pending_goal = None
        self._pending_groups = {}
        self._state = self._start(y0.copy(), goal.copy(), duration)
        self._max_dt = min(MAX_STEP_DURATIONS * duration, self._step_limit())
        return self._state

    def set_goal(self, goal: ArrayLike) -> None:
        """Change the goal; takes effect at the next :meth:`step`."""
        self._require("online_goal")
        self._require_started()
        self._check_change_allowed("set_goal")
        assert self._y0 is not None
        given = as_finite_array(goal, "goal")
        goal = self._normalize_point(given, "goal", self._y0)
        if goal is not given:  # a subclass's mapping: check what it made of the goal
            goal = as_finite_array(goal, "goal")
        self._pending_goal = vector_shape(goal, "goal", self.n_dof)

    def set_via_points(
        self, group: str, points: ArrayLike, phases: ArrayLike | None = None
    ) -> None:
        """Set (replace) the via-point group ``group``; takes effect at the next step.

        Parameters
        ----------
        group : str
            Group name (e.g. ``"obstacle"``).
        points : array_like, shape (L, n)
            Via-points in traversal order.  An empty array removes the group (a
            no-op for a group that does not exist).
        phases : array_like, shape (L,), optional
            Phases of the points; searched against the reference when omitted.
        """
        self._require("via_points")
        self._require_started()
        self._check_change_allowed("set_via_points")
        if not isinstance(group, str) or not group:
            raise ValueError(f"via-point group name must be a non-empty string, got {group!r}")
        n = self.n_dof
        pts = as_finite_array(points, f"via-points of group '{group}'")
        if pts.size == 0:  # removes the group; a no-op for a group that does not exist
            if group in self._active_groups or group in self._pending_groups:
                self.clear_via_points(group)
            return
        pts = self._normalize_via_points(pts, group)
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
            self._check_via_phases(ph, group)
        self._pending_groups[group] = (pts, ph)

    def clear_via_points(self, group: str) -> None:
        """Remove the via-point group ``group`` at the next step."""
        self._require("via_points")
        self._require_started()
        self._check_change_allowed("clear_via_points")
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

    def step(
        self,
        dt: float,
        y_measured: ArrayLike | None = None,
        dy_measured: ArrayLike | None = None,
    ) -> State:
        """Advance the execution by ``dt`` seconds, applying pending changes first.

        Parameters
        ----------
        dt : float
            Control period of this step [s].
        y_measured : array_like, shape (n,), optional
            The robot's measured position at the start of the step (a closed-loop
            step, docs/plugins.md §2.2).  A variant declaring ``measured_state``
            uses it (phase stopping, current-state constraints); every other
            variant ignores it and steps exactly as without it.
        dy_measured : array_like, shape (n,), optional
            The measured velocity (only with ``y_measured``).

        Returns
        -------
        State
            The state at ``t + dt``.

        Raises
        ------
        ValueError
            If ``dt`` is not a finite number > 0, or exceeds :attr:`max_step`
            (docs/plugins.md §2.1); if a measured vector is not finite or not of
            shape ``(n,)``, or ``dy_measured`` is given without ``y_measured``.

        Notes
        -----
        The pending changes are applied all or nothing: if the hook raises,
        :attr:`goal` and :attr:`via_point_groups` still describe the motion in
        force and the changes stay pending.
        """
        self._require_started()
        dt = positive_scalar(dt, "dt")
        limit = self._max_dt if self._max_dt is not None else self.max_step
        if dt > limit:
            raise ValueError(
                f"{self.name}: dt = {dt!r} s exceeds the longest step {limit:.6g} s of "
                f"this execution (at most {MAX_STEP_DURATIONS:g} commanded durations, "
                f"T_f = {self._duration:g} s, and the variant's own bound; docs/plugins.md §2.1)"
            )
        if y_measured is not None or dy_measured is not None:
            measured = self._measured_input(y_measured, dy_measured)
            if "measured_state" in self.capabilities:
                self._measure(*measured)
        changes = self._peek_changes()
        self._state = self._step(dt, changes)
        if changes:
            self._commit_changes(changes)
        return self._state

    def _measured_input(
        self, y_measured: ArrayLike | None, dy_measured: ArrayLike | None
    ) -> tuple[FloatArray, FloatArray | None]:
        """The measured state of a closed-loop step, checked (finite, shape ``(n,)``)."""
        if y_measured is None:
            raise ValueError(f"{self.name}: dy_measured given without y_measured")
        y = as_vector(y_measured, "y_measured", self.n_dof)
        if dy_measured is None:
            return y, None
        return y, as_vector(dy_measured, "dy_measured", self.n_rates)

    def reverse(self, duration: float | None = None) -> State:
        """Start executing the adapted path backwards, from the current state to its start.

        Parameters
        ----------
        duration : float, optional
            Duration of the reverse motion (default: the forward duration).
        """
        self._require("reverse")
        self._require_started()
        if self._pending_goal is not None or self._pending_groups:
            raise RuntimeError(
                f"{self.name}: goal or via-point changes are pending; step() to apply them "
                "before reverse()"
            )
        duration = self._duration if duration is None else positive_scalar(duration, "duration")
        self._state = self._reverse(duration)
        # the longest step follows the reverse motion's own duration, as after start()
        self._max_dt = min(MAX_STEP_DURATIONS * duration, self._step_limit())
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

    def _measure(self, y: FloatArray, dy: FloatArray | None) -> None:  # noqa: B027
        """Take the measured state before the next :meth:`_step` (``measured_state`` only).

        Called by :meth:`step` with the checked measurement, only on a variant
        that declares ``measured_state``; ``dy`` is None when no velocity was
        measured.  Default: nothing (docs/plugins.md §2.2).
        """

    def _reverse(self, duration: float) -> State:  # pragma: no cover - capability-guarded
        raise UnsupportedFeature(self.name, "reverse")

    def _step_limit(self) -> float:
        """The variant's own bound on ``dt`` [s] in the execution just started (default: none).

        Called after :meth:`_start`.  A variant that integrates a step in
        sub-steps of at most ``h`` returns
        :func:`~dmpbench.variants.core.dynamics.substep_limit` ``(h)``, so that no
        step takes more than :data:`~dmpbench.variants.core.dynamics.MAX_SUBSTEPS`
        of them; :attr:`max_step` is the smaller of this and
        :data:`MAX_STEP_DURATIONS` commanded durations.
        """
        return math.inf

    def _normalize_point(
        self, value: FloatArray, name: str, start: FloatArray | None
    ) -> FloatArray:
        """Map a start or goal onto the variant's coordinates before the shape checks.

        Parameters
        ----------
        value : numpy.ndarray
            The finite input as given (``y0`` or a goal, any shape).
        name : str
            ``"y0"`` or ``"goal"``, for error messages.
        start : numpy.ndarray or None
            The execution's (normalised) start when ``value`` is a goal, None
            for the start itself.

        Returns
        -------
        numpy.ndarray
            The point; the base class then checks it has shape ``(n,)``.
            Default: unchanged.
        """
        return value

    def _normalize_via_points(self, points: FloatArray, group: str) -> FloatArray:
        """Map the (finite, non-empty) via-points of ``group`` onto the variant's coordinates.

        Called after :meth:`start` (``self._y0`` is the normalised start); the
        base class then checks the shape ``(L, n)``.  Default: unchanged.
        """
        return points

    def _check_change_allowed(self, request: str) -> None:  # noqa: B027 (optional hook)
        """Refuse a goal or via-point request at the call (default: every request is accepted).

        A variant that cannot apply a change in its current mode (e.g. while
        reversing) raises here, so that nothing is left pending that a later
        :meth:`step` would have to reject.
        """

    def _check_via_phases(self, phases: FloatArray, group: str) -> None:  # noqa: B027
        """Refuse given via-point phases the variant cannot meet (default: all of [0, 1])."""

    # ------------------------------------------------------------ internal
    def _peek_changes(self) -> Changes:
        """The pending changes as one :class:`Changes`, not yet committed."""
        goal = self._pending_goal
        if goal is None and not self._pending_groups:
            return Changes()
        removed: list[str] = []
        added: dict[str, tuple[FloatArray, FloatArray | None]] = {}
        for name, spec in self._pending_groups.items():
            if name in self._active_groups:
                removed.append(name)
            if spec is not None:
                added[name] = spec
        return Changes(goal=goal, removed=tuple(removed), added=added)

    def _commit_changes(self, changes: Changes) -> None:
        """Record ``changes`` as applied (after the hook succeeded)."""
        self._active_groups.difference_update(changes.removed)
        self._active_groups.update(changes.added)
        self._pending_goal = None
        self._pending_groups = {}
        if changes.goal is not None:
            self._goal = changes.goal


def _constructor_parameters(cls: type[Variant]) -> list[inspect.Parameter]:
    """The parameters of ``cls.__init__`` after ``self``."""
    init = cls.__init__
    if init is object.__init__:
        return []
    return list(inspect.signature(init).parameters.values())[1:]


#: Annotations of an integer parameter (``from __future__ import annotations`` makes them
#: strings), with whether ``None`` is allowed.
_INTEGER_ANNOTATIONS: Final = {
    int: False,
    "int": False,
    "int | None": True,
    "None | int": True,
    "Optional[int]": True,
}


@cache
def _integer_parameters(cls: type[Variant]) -> tuple[inspect.Signature, dict[str, bool]]:
    """``cls.__init__``'s signature and its ``int`` parameters (name -> None allowed)."""
    init = cls.__init__
    sig = inspect.signature(init)
    ints = {}
    for p in list(sig.parameters.values())[1:]:
        try:
            allow_none = _INTEGER_ANNOTATIONS.get(p.annotation)
        except TypeError:  # an unhashable annotation object: not one of ours
            allow_none = None
        if allow_none is not None:
            ints[p.name] = allow_none
    return sig, ints


def _check_integer_parameters(cls: type[Variant], args: tuple[Any, ...], kwargs: dict) -> None:
    """Raise ``TypeError`` naming the parameter if an ``int`` one is given a non-integer."""
    sig, ints = _integer_parameters(cls)
    if not ints:
        return
    try:
        bound = sig.bind_partial(None, *args, **kwargs).arguments
    except TypeError:
        return  # a wrong call: __init__ raises its own TypeError
    for name, allow_none in ints.items():
        if name in bound and not (allow_none and bound[name] is None):
            integer(bound[name], f"{cls.__name__}: parameter '{name}'")


def _private_copy(demo: Demo) -> tuple[Demo, dict[str, tuple[FloatArray, FloatArray]]]:
    """A copy of ``demo`` for one fit, and per array ``(buffer, read-only view of it)``.

    The views are what the copy holds; their writeable buffers are the fit's own.
    Whatever the hook does to them (``setflags(write=True)``, a write through
    ``.base``) changes the buffer, which :meth:`Variant.fit` compares with the demo.
    """
    own = object.__new__(Demo)
    views: dict[str, tuple[FloatArray, FloatArray]] = {}
    for name in _DEMO_ARRAYS:
        buf = np.array(getattr(demo, name))
        view = buf.view()
        view.setflags(write=False)
        views[name] = (buf, view)
        object.__setattr__(own, name, view)
    object.__setattr__(own, "derivative", demo.derivative)
    return own, views
