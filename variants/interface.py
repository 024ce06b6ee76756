"""The one interface every DMP variant implements: the :class:`Variant` base class.

It validates every public call once (inputs, capabilities, call order), runs the stopping
rules of :meth:`Variant.rollout` and reads the hyper-parameters back from the constructor
signature (:meth:`Variant.get_params`).  Its parts: :mod:`dmpbench.variants.hooks` (the
hooks a variant implements: ``_fit``, ``_start``, ``_step``, optionally ``_reverse``,
``_measure`` and the input mappings, with their defaults), :mod:`dmpbench.variants.requests`
(the deferred-change protocol: goal and via-point changes given between two steps take
effect together at the start of the next :meth:`Variant.step`),
:mod:`dmpbench.variants.parameters` (the reading of the constructor signature),
:mod:`dmpbench.variants.data` and :mod:`dmpbench.variants.core.inputs` (data types,
validation helpers).  The public names are re-exported here.
"""

from __future__ import annotations

from typing import Any, ClassVar, Final, Self

import numpy as np
from numpy.typing import ArrayLike

from .core.inputs import FloatArray, as_finite_array, as_vector, positive_scalar
from .data import (
    CONVERGE,
    FIXED_DURATION,
    NO_CHANGES,
    Changes,
    Demo,
    State,
    StoppingRule,
    Trajectory,
    finite_differences,
    per_instance,
    private_copy,
    rate_count,
)
from .hooks import UnsupportedFeature, VariantWarning
from .parameters import check_integer_parameters, constructor_params, default_basis_size
from .requests import ChangeRequests
from .state_pool import RegularStep, copied_from, per_class_copy

__all__ = [
    "CAPABILITIES",
    "CONVERGE",
    "FIXED_DURATION",
    "NO_CHANGES",
    "Changes",
    "Demo",
    "FloatArray",
    "State",
    "StoppingRule",
    "Trajectory",
    "UnsupportedFeature",
    "Variant",
    "VariantWarning",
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
#: The warnings registry, made now: the first warning raised from here would add it, and a new
#: global un-specializes every global load of the steps for 53 calls (docs/performance.md §4).
__warningregistry__: dict[Any, Any] = {}


class Variant(ChangeRequests):
    """Base class of every DMP variant.

    Subclasses set the class attributes ``name`` (registry id), ``label`` (display name)
    and ``capabilities``, take their hyper-parameters as constructor keywords and implement
    the underscore hooks (:class:`~dmpbench.variants.hooks.VariantHooks`).  The goal and
    via-point requests and their protocol are :class:`~dmpbench.variants.requests.ChangeRequests`'.
    """

    # label, capabilities and stopping are declared by the class; a variant whose instances differ
    # (capabilities depending on a parameter) computes them per instance with :class:`per_instance`.
    label: str = ""
    capabilities: frozenset[str] = frozenset()
    #: Scenario features this variant needs (``"kinematic_limits"`` for a limits controller,
    #: ``"orientation"`` for a pose variant): not applicable to scenarios that do not ask for them.
    requires: ClassVar[frozenset[str]] = frozenset()
    #: The rule :meth:`rollout` uses unless told otherwise.
    stopping: StoppingRule = CONVERGE
    #: The constructor keyword setting the number of basis functions per DoF (``"n_kernels"``;
    #: ``"keyword.key"`` for a key of a mapping keyword), None without a basis.  The scenarios
    #: set it to the grid's size; :attr:`basis_size` reads it back (docs/plugins.md §2.3).
    basis_parameter: ClassVar[str | None] = None

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """A subclass inheriting :meth:`step` gets its own copy (``state_pool.per_class_copy``):
        a code object's attribute loads specialize for one class (docs/performance.md §4)."""
        super().__init_subclass__(**kwargs)
        shared = Variant.__dict__["step"]
        if "step" not in cls.__dict__ and copied_from(cls.step) is shared:
            cls.step = per_class_copy(shared)  # type: ignore[method-assign]

    def __new__(cls, *args: Any, **kwargs: Any) -> Self:
        """Refuse a non-integer for a constructor parameter annotated ``int``, before ``__init__``.

        One check for every variant (built-in or plug-in): ``n_kernels=2.5``,
        ``"25"`` or ``True`` raise ``TypeError`` naming the class and the
        parameter instead of becoming ``2``, ``25`` or ``1``; an integral float
        (``25.0``) is accepted.  ``copy`` and ``pickle`` call ``__new__`` with no
        arguments: nothing to check.
        """
        if args or kwargs:
            check_integer_parameters(cls, args, kwargs)
        return super().__new__(cls)

    def __init__(self) -> None:
        self.demo_: Demo | None = None
        self._state: State | None = None
        self._goal: FloatArray | None = None
        self._y0: FloatArray | None = None
        self._duration: float = 0.0
        self._max_dt: float | None = None  # max_step, set by start()
        self._regular: RegularStep | None = None  # the regular step, if _start makes one
        self._forget_changes()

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
        return constructor_params(self)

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
        return default_basis_size(type(self), name, self.get_params())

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

    def _require_fit(self) -> Demo:
        if self.demo_ is None:
            raise RuntimeError(f"{self.name}: call fit(demo) first")
        return self.demo_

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
        own, views = private_copy(demo)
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
        # The previous fit's execution is over: its goal, start, groups (maybe other DoFs).
        self._state = self._max_dt = self._goal = self._y0 = self._regular = None
        self._duration = 0.0
        self._forget_changes()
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
        self._forget_changes()
        self._regular = None
        self._state = self._start(y0.copy(), goal.copy(), duration)
        self._limit_steps(duration)
        return self._state

    def _limit_steps(self, duration: float) -> None:
        """Set :attr:`max_step` for an execution of ``duration``, for the regular step too."""
        self._max_dt = min(MAX_STEP_DURATIONS * duration, self._step_limit())
        if self._regular is not None:
            self._regular.limit = self._max_dt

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
        if (
            type(dt) is float
            and y_measured is None
            and dy_measured is None
            and not self._pending_groups
        ):  # no measurement, no via-point change pending
            run, goal = self._regular, self._pending_goal  # goal: a moved goal, or None
            state: State | None  # one local for both paths (a second one costs every step)
            if run is not None and dt > 0.0 and dt <= run.limit:  # not NaN
                if goal is None:
                    self._state = state = run.step(self, dt)  # the variant's compiled regular step
                    return state
                state = run.moved(self, dt, goal)  # None: the variant's moved goals take _step
                if state is not None:
                    self._state, self._pending_goal, self._goal = state, None, goal
                    return state
            limit = self._max_dt
            if limit is not None and 0.0 < dt <= limit:
                self._state = state = self._step(
                    dt, NO_CHANGES if goal is None else Changes(goal=goal)
                )
                if goal is not None:
                    self._pending_goal, self._goal = None, goal
                return state
        return self._checked_step(dt, y_measured, dy_measured)

    def _checked_step(
        self, dt: float, y_measured: ArrayLike | None, dy_measured: ArrayLike | None
    ) -> State:
        """:meth:`step` with every check made and the pending changes applied."""
        state = self._event_step(dt) if y_measured is None and dy_measured is None else None
        if state is not None:  # a via-point change made by the regular step's event
            return state
        self._require_started()
        dt = positive_scalar(dt, "dt")
        limit = self._max_dt if self._max_dt is not None else self.max_step
        if dt > limit:
            raise ValueError(
                f"{self.name}: dt = {dt!r} s exceeds the longest step {limit:.6g} s of "
                f"this execution (at most {MAX_STEP_DURATIONS:g} commanded durations, "
                f"T_f = {self._duration:g} s, and the variant's own bound; docs/plugins.md §2.1)"
            )
        if y_measured is not None or dy_measured is not None:  # checked: finite, shape (n,)
            if y_measured is None:
                raise ValueError(f"{self.name}: dy_measured given without y_measured")
            y, n = as_vector(y_measured, "y_measured", self.n_dof), self.n_rates
            dy = dy_measured if dy_measured is None else as_vector(dy_measured, "dy_measured", n)
            if "measured_state" in self.capabilities:
                self._measure(y, dy)
        changes = self._peek_changes()
        self._state = self._step(dt, changes)
        if changes is not NO_CHANGES:
            self._commit_changes(changes)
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
        if self._pending_goal is not None or self._pending_groups:
            raise RuntimeError(
                f"{self.name}: goal or via-point changes are pending; step() to apply them "
                "before reverse()"
            )
        duration = self._duration if duration is None else positive_scalar(duration, "duration")
        self._state = self._reverse(duration)
        self._limit_steps(duration)  # the reverse motion's own duration, as after start()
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
            h = min(dt, duration - state.t) if rule.fixed_duration else dt
            state = self.step(h)
            states.append(state)
        return Trajectory.from_states(states)
