"""The machinery of the conformance checks: tolerances, the check registry, execution helpers."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.inputs import FloatArray
from ..data import State, StoppingRule, Trajectory
from ..interface import Variant, rate_count
from .tasks import Task

#: Final-position error allowed for converging variants, relative to ``||g - y0||``.
GOAL_TOL = 1e-2
#: The same for fixed-duration variants (no convergence tail: they end *near* the goal).
GOAL_TOL_FIXED = 5e-2
#: Closest approach of the path to a via-point, relative to ``||g - y0||``.
VIA_TOL = 1e-2
#: Largest difference between rollouts with ``dt`` and ``dt/2``, relative to ``||g - y0||``.
DT_TOL = 5e-2
#: Identical means equal up to this, relative to ``||g - y0||`` (round-off only).
IDENTICAL_TOL = 1e-12

#: Control period and commanded duration used by the checks [s].
DT = 0.01
DURATION = 1.0


class CheckFailed(Exception):
    """A check found a contract violation (the message says which)."""


class CheckSkipped(Exception):
    """A check does not apply to this variant (the message says why)."""


CheckFn = Callable[["CheckContext"], str]
Registry = list[tuple[str, CheckFn]]


def registrar(registry: Registry) -> Callable[[str], Callable[[CheckFn], CheckFn]]:
    """A decorator factory ``check(name)`` that appends ``(name, fn)`` to ``registry``."""

    def check(name: str) -> Callable[[CheckFn], CheckFn]:
        def deco(fn: CheckFn) -> CheckFn:
            registry.append((name, fn))
            return fn

        return deco

    return check


@dataclass
class CheckContext:
    """What the checks share: the class, its parameters, the tasks and a probe instance.

    ``probe`` is ``cls(**params)`` (None if that raised: ``interface.constructor`` says
    why); ``label``, ``capabilities`` and ``stopping`` are read from it, so that a
    variant whose instances compute them from their parameters (:class:`per_instance`)
    is checked with the values it runs with, else from the class.
    """

    cls: type[Variant]
    params: Mapping[str, Any]
    tasks: dict[int, Task]
    probe: Variant | None = None

    @classmethod
    def build(
        cls, variant: type[Variant], params: Mapping[str, Any], tasks: dict[int, Task]
    ) -> CheckContext:
        """The context of ``variant`` with ``params``, its probe instance built if it can be."""
        try:
            probe: Variant | None = variant(**params)
        except Exception:  # interface.constructor reports it
            probe = None
        return cls(variant, params, tasks, probe)

    @property
    def declared(self) -> Variant | type[Variant]:
        """The probe instance, or the class when it could not be built."""
        return self.cls if self.probe is None else self.probe

    @property
    def label(self) -> Any:
        return self.declared.label

    @property
    def stopping(self) -> Any:
        return self.declared.stopping

    def new(self, n_dof: int) -> Variant:
        """A fresh instance fitted on the ``n_dof`` demo."""
        v = self.cls(**self.params)
        out = v.fit(self.tasks[n_dof].demo)
        if out is not v:
            raise CheckFailed("fit() did not return self")
        return v

    @property
    def capabilities(self) -> frozenset[str]:
        caps = self.declared.capabilities
        return frozenset(caps) if isinstance(caps, frozenset) else frozenset()

    @property
    def main(self) -> Task:
        """The task with the most DoFs (used by single-task checks)."""
        return self.tasks[max(self.tasks)]

    def rates(self, n_dof: int) -> int:
        """Entries of ``dy`` and ``ddy`` for ``n_dof`` coordinates (:func:`rate_count`)."""
        return rate_count(n_dof, self.capabilities)

    def claims(self, feature: str) -> bool:
        return feature in self.capabilities


def max_steps(v: Variant, duration: float, dt: float) -> int:
    """Step budget of an execution of ``duration`` at ``dt`` under ``v``'s stopping rule."""
    rule = v.stopping
    factor = 1.0 if rule.fixed_duration else rule.max_factor
    return math.ceil(factor * duration / dt) + 10


def execute(
    v: Variant,
    y0: FloatArray,
    goal: FloatArray,
    dt: float = DT,
    duration: float = DURATION,
    events: Callable[[Variant, State, int], None] | None = None,
) -> Trajectory:
    """Start and step ``v`` until its stopping rule holds, like :meth:`Variant.rollout`.

    ``events(v, state, k)`` is called before step ``k`` (to change goals or
    via-points).  Bounded: a variant whose time does not advance fails
    instead of looping forever.
    """
    rule: StoppingRule = v.stopping
    state = v.start(y0, goal, duration)
    states = [state]
    for k in range(max_steps(v, duration, dt)):
        if rule.done(state, v.goal, duration):
            return Trajectory.from_states(states)
        if events is not None:
            events(v, state, k)
        h = min(dt, duration - state.t) if rule.fixed_duration else dt
        state = v.step(h)
        states.append(state)
    if rule.done(state, v.goal, duration):
        return Trajectory.from_states(states)
    raise CheckFailed(
        f"execution did not stop within {max_steps(v, duration, dt)} steps "
        f"(t = {state.t!r}; expected at most ~{duration * rule.max_factor:g} s)"
    )


def path_distance(y: FloatArray, p: FloatArray) -> float:
    """Distance from ``p`` to the polyline through the samples ``y (M, n)``.

    Segments, not samples: at the check's ``dt`` a sample can be half a step
    (about 1 % of the motion) from the point the path actually passes.
    """
    a, ab = y[:-1], np.diff(y, axis=0)
    den = np.einsum("ij,ij->i", ab, ab)
    u = np.einsum("ij,ij->i", p - a, ab) / np.where(den > 0, den, 1.0)
    closest = a + np.clip(u, 0.0, 1.0)[:, None] * ab
    return float(np.linalg.norm(closest - p, axis=1).min())


def max_diff(a: Trajectory, b: Trajectory) -> float:
    """Largest difference of ``t``, ``y`` or ``dy`` of two trajectories (inf: other shapes)."""
    if a.y.shape != b.y.shape:
        return math.inf
    return float(max(np.abs(a.t - b.t).max(), np.abs(a.y - b.y).max(), np.abs(a.dy - b.dy).max()))


def exception_of(exc_type: type[BaseException], fn: Callable[[], Any]) -> BaseException | None:
    """Call ``fn``; return the exception if it raised ``exc_type``, else None."""
    try:
        fn()
    except exc_type as exc:
        return exc
    return None


def expect_value_error(what: str, fn: Callable[[], Any]) -> None:
    """Call ``fn``; a check failure naming ``what`` unless it raises :class:`ValueError`."""
    try:
        fn()
    except ValueError:
        return
    except Exception as exc:
        raise CheckFailed(f"{what} raised {type(exc).__name__} instead of ValueError") from exc
    raise CheckFailed(f"{what} was accepted silently (expected ValueError)")


def shape_ok(x: Any, shape: tuple[int, ...]) -> bool:
    """``x`` is a finite array of shape ``shape``."""
    return isinstance(x, np.ndarray) and x.shape == shape and bool(np.all(np.isfinite(x)))


def check_state(st: Any, n: int, what: str, rates: int | None = None) -> State:
    """``st`` is a finite :class:`State` with ``y`` (n,) and ``dy``, ``ddy`` (rates,)."""
    if not isinstance(st, State):
        raise CheckFailed(f"{what} returned {type(st).__name__}, not State")
    for attr in ("y", "dy", "ddy"):
        width = n if attr == "y" or rates is None else rates
        if not shape_ok(getattr(st, attr), (width,)):
            val = getattr(st, attr)
            raise CheckFailed(
                f"{what}: State.{attr} must be a finite array of shape ({width},), "
                f"got {getattr(val, 'shape', type(val).__name__)}"
            )
    if not (math.isfinite(st.t) and math.isfinite(st.s)):
        raise CheckFailed(f"{what}: State.t and State.s must be finite")
    return st
