"""The data a variant consumes and produces: demos, states, trajectories, stop rules, changes."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Final, Generic, TypeVar, overload

import numpy as np
from numpy.typing import ArrayLike

from .core.inputs import FloatArray, as_finite_array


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


def _immutable(arr: FloatArray) -> FloatArray:
    """A read-only copy of ``arr`` that no one can make writeable again.

    Its memory is a ``bytes`` object: ``setflags(write=True)`` raises on it, and
    so does writing through ``.base`` (a read-only array over the same bytes).
    A read-only flag on an array that owns its memory would not do: the owner
    may set it back.
    """
    frozen: FloatArray = np.frombuffer(np.ascontiguousarray(arr).tobytes(), dtype=arr.dtype)
    return frozen.reshape(arr.shape)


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
        If any array is non-finite or complex, shapes disagree, fewer than 2
        samples are given or ``t`` is not strictly increasing.

    Notes
    -----
    The arrays are immutable (read-only, and they cannot be made writeable
    again): one demo is shared by every variant and metric that uses it
    (docs/plugins.md §2.1).
    """

    # The fields' types are what __post_init__ leaves (validated float arrays); the arguments
    # the constructor accepts are declared by the __init__ below.  A None dy/ddy (take finite
    # differences) is an argument only: __post_init__ replaces it by an array.
    t: FloatArray
    y: FloatArray
    dy: FloatArray = field(default=None)  # type: ignore[arg-type]  # None: see above
    ddy: FloatArray = field(default=None)  # type: ignore[arg-type]  # None: see above
    derivative: str = "central"

    if TYPE_CHECKING:
        # The signature of the __init__ the dataclass generates at run time (the same
        # parameters and defaults), with the argument types __post_init__ accepts.
        def __init__(
            self,
            t: ArrayLike,
            y: ArrayLike,
            dy: ArrayLike | None = None,
            ddy: ArrayLike | None = None,
            derivative: str = "central",
        ) -> None: ...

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
            object.__setattr__(self, name, _immutable(getattr(self, name)))

    def __reduce__(self) -> tuple[type[Demo], tuple[object, ...]]:
        """Pickle and copy through the constructor, so that the copy's arrays are immutable too."""
        return (type(self), (self.t, self.y, self.dy, self.ddy, self.derivative))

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


#: The arrays of a :class:`Demo` that :func:`private_copy` copies.
_DEMO_ARRAYS: Final = ("t", "y", "dy", "ddy")


def private_copy(demo: Demo) -> tuple[Demo, dict[str, tuple[FloatArray, FloatArray]]]:
    """A copy of ``demo`` for one fit, and per array ``(buffer, read-only view of it)``.

    The views are what the copy holds; their writeable buffers are the fit's own.
    Whatever a fit does to them (``setflags(write=True)``, a write through
    ``.base``) changes the buffer, which ``Variant.fit`` compares with the demo.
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


@dataclass(slots=True)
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
    docs/method.md §5.11) stop when ``t >= T_f + extra_time`` and ``||y - g|| <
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


@dataclass(slots=True)
class Changes:
    """Changes given between two steps, applied together by the next step.

    Read-only for the hooks that receive it: a step without pending changes
    hands every variant the one shared :data:`NO_CHANGES`.

    Attributes
    ----------
    goal : numpy.ndarray or None
        New goal, or None if unchanged.
    removed : tuple of str
        Active via-point groups to take out (removed or replaced groups).
    added : mapping
        Groups to add: name -> (points (L, n), phases (L,) or None).
    """

    goal: FloatArray | None = None
    removed: tuple[str, ...] = ()
    added: Mapping[str, tuple[FloatArray, FloatArray | None]] = field(default_factory=dict)

    def __bool__(self) -> bool:
        return self.goal is not None or bool(self.removed) or bool(self.added)


class _NoChanges(Changes):
    """The type of :data:`NO_CHANGES`: its attributes cannot be set; copies are itself."""

    __slots__ = ()

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"NO_CHANGES is shared by every variant: cannot set {name}")

    def __copy__(self) -> Changes:
        return NO_CHANGES

    def __deepcopy__(self, memo: dict[int, object]) -> Changes:
        return NO_CHANGES

    def __reduce__(self) -> str:
        return "NO_CHANGES"  # pickled by reference: the module's one instance


def _no_changes() -> Changes:
    none = object.__new__(_NoChanges)
    for name, value in (("goal", None), ("removed", ()), ("added", MappingProxyType({}))):
        object.__setattr__(none, name, value)
    return none


#: The changes of a step without pending ones, shared (read-only: neither its attributes
#: nor its mapping of added groups can be changed).
NO_CHANGES: Final = _no_changes()


T = TypeVar("T")


class per_instance(Generic[T]):  # noqa: N801 - used like ``property``
    """A variant attribute that its instances compute from their parameters.

    Read on the class (the registry's validation) it is the value the class declares,
    which should be the default instance's; read on an instance it is
    ``compute(instance)``, computed on the first read and kept (the parameters it reads are
    set by the constructor), e.g. the classical DMP's capabilities with ``measured_state``
    added when its ``phase_stopping`` gain is positive.  Use it as a decorator::

        @per_instance(frozenset({"online_goal"}))
        def capabilities(self) -> frozenset[str]:
            return type(self).capabilities | ...

    Reports and the engine read such an attribute from an instance built with the
    parameters the variant runs with (:func:`dmpbench.variants.configured`).

    Parameters
    ----------
    declared : object
        The class-level value.
    """

    def __init__(self, declared: T) -> None:
        self.declared = declared
        self._compute: Callable[[Any], T] | None = None
        self._name = ""

    def __call__(self, compute: Callable[[Any], T]) -> per_instance[T]:
        self._compute = compute
        self.__doc__ = compute.__doc__
        return self

    def __set_name__(self, owner: type, name: str) -> None:
        self._name = name

    @overload
    def __get__(self, obj: None, owner: type | None = None) -> T: ...
    @overload
    def __get__(self, obj: object, owner: type | None = None) -> T: ...
    def __get__(self, obj: object | None, owner: type | None = None) -> T:
        if obj is None or self._compute is None:
            return self.declared
        value = self._compute(obj)
        if self._name and hasattr(obj, "__dict__"):
            # computed from constructor parameters: once per instance, then the instance's
            # own attribute answers (a per-step read costs no call; functools.cached_property)
            obj.__dict__[self._name] = value
        return value


def rate_count(n_dof: int, capabilities: frozenset[str]) -> int:
    """Entries of a state's ``dy`` and ``ddy`` for ``n_dof`` coordinates of ``y``.

    ``n_dof``, but a unit quaternion (4 coordinates, ``"orientation"`` capability) has the 3
    rates of ``ω``: a pose ``[p, Q]`` (7) has the rates ``[ṗ, ω]`` (6) (docs/method-pose.md §3).
    """
    return n_dof - 1 if "orientation" in capabilities else n_dof
