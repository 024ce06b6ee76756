"""Conformance checks for variants, in the spirit of scikit-learn's ``check_estimator``.

:func:`check_variant` runs a variant through the :class:`~variants.base.Variant`
contract on small synthetic demos (1-D and 2-D; a 7-D pose demo for variants
claiming ``orientation``) and returns a
:class:`CheckReport` listing every check by name with pass / fail / skip and
why.  It checks the *contract*, not the quality: a crude but honest baseline
(e.g. a straight minimum-jerk line that ignores the demo's shape) passes.

The checks, in order:

``interface.*``
    Class attributes (``name``, ``label``, ``capabilities``, ``stopping``),
    construction with defaults, ``fit`` returning ``self``, ``start`` returning
    a :class:`~variants.base.State` at ``t = 0`` and ``y = y0`` with shapes
    ``(n,)``, ``step(dt)`` advancing ``t`` by exactly ``dt``, ``rollout``
    returning a consistent :class:`~variants.base.Trajectory`.
``capabilities.*``
    Each optional call (``set_goal``, ``set_via_points``/``clear_via_points``,
    ``reverse``) raises :class:`~variants.base.UnsupportedFeature` when the
    capability is not declared, and works when it is.
``validation.*``
    NaN or wrongly shaped ``y0``/``goal``, ``duration <= 0``, ``dt <= 0``,
    bad online goals and via-points of the wrong dimension raise ``ValueError``.
``behaviour.*``
    Determinism (two fresh instances give identical rollouts), no state leaking
    between executions, results that converge as ``dt`` is halved, the goal
    reached (within :data:`GOAL_TOL` of the motion size, :data:`GOAL_TOL_FIXED`
    for fixed-duration variants), a changed goal reached, via-points met
    within :data:`VIA_TOL` and a reverse motion that returns to the start.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from .base import (
    CAPABILITIES,
    Demo,
    FloatArray,
    State,
    StoppingRule,
    Trajectory,
    UnsupportedFeature,
    Variant,
)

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

#: DoFs of a pose ``[x, y, z, q_w, q_x, q_y, q_z]``: variants claiming ``orientation`` are
#: checked on :func:`synthetic_pose_demo` instead of the 1-D and 2-D demos.
POSE_DOF = 7

#: Control period and commanded duration used by the checks [s].
DT = 0.01
DURATION = 1.0

Status = Literal["pass", "fail", "skip"]


# --------------------------------------------------------------------------- #
# report
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check.

    Attributes
    ----------
    name : str
        Check id, e.g. ``"behaviour.determinism"``.
    status : {"pass", "fail", "skip"}
        ``"skip"`` means not applicable (a capability the variant does not claim).
    message : str
        What was measured, or why it failed / does not apply.
    """

    name: str
    status: Status
    message: str = ""

    @property
    def passed(self) -> bool:
        """True unless the check failed."""
        return self.status != "fail"


class ConformanceError(AssertionError):
    """Raised by :meth:`CheckReport.raise_for_failures` when a check failed."""


@dataclass
class CheckReport:
    """All check results for one variant.

    Attributes
    ----------
    variant : str
        Variant name (or class name when it has none).
    capabilities : frozenset of str
        The capabilities it declares.
    results : list of CheckResult
        One per check, in the order they ran.
    """

    variant: str
    capabilities: frozenset[str] = frozenset()
    results: list[CheckResult] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """True when no check failed."""
        return all(r.passed for r in self.results)

    @property
    def failures(self) -> list[CheckResult]:
        """The failed checks."""
        return [r for r in self.results if r.status == "fail"]

    @property
    def failed_names(self) -> set[str]:
        """Names of the failed checks."""
        return {r.name for r in self.failures}

    def __getitem__(self, name: str) -> CheckResult:
        for r in self.results:
            if r.name == name:
                return r
        raise KeyError(f"no check named '{name}'")

    def __iter__(self) -> Iterator[CheckResult]:
        return iter(self.results)

    def format(self) -> str:
        """A human-readable table, one line per check, and a summary line."""
        caps = ", ".join(sorted(self.capabilities)) or "none"
        lines = [f"conformance of variant '{self.variant}' (capabilities: {caps})"]
        width = max((len(r.name) for r in self.results), default=10)
        for r in self.results:
            lines.append(f"  {r.status.upper():4}  {r.name:<{width}}  {r.message}")
        n = {s: sum(r.status == s for r in self.results) for s in ("pass", "fail", "skip")}
        verdict = "CONFORMS" if self.passed else "DOES NOT CONFORM"
        lines.append(
            f"{verdict}: {n['pass']} checks passed, {n['fail']} failed, {n['skip']} not applicable"
        )
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.format()

    def raise_for_failures(self) -> None:
        """Raise :class:`ConformanceError` listing the failed checks, if any."""
        if not self.passed:
            details = "; ".join(f"{r.name}: {r.message}" for r in self.failures)
            raise ConformanceError(f"variant '{self.variant}' fails {details}")


# --------------------------------------------------------------------------- #
# synthetic demos
# --------------------------------------------------------------------------- #
def synthetic_demo(n_dof: int, n_samples: int = 201, duration: float = 1.0) -> Demo:
    """A smooth point-to-point demo with a sideways bump and exact derivatives.

    ``y(t) = y0 + (g - y0) σ(τ) + b sin²(π τ)``, ``τ = t / T``,
    ``σ(τ) = 10τ³ - 15τ⁴ + 6τ⁵`` (minimum jerk), so the motion starts and
    ends with zero velocity.  ``n_dof`` is 1 or 2.
    """
    if n_dof not in (1, 2):
        raise ValueError(f"synthetic demos have 1 or 2 DoFs, got {n_dof!r}")
    t = np.linspace(0.0, duration, n_samples)
    tau = t / duration
    sig = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    dsig = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    ddsig = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    w = np.pi / duration
    y0 = np.array([0.0, 0.5])[:n_dof]
    g = np.array([1.0, -0.3])[:n_dof]
    b = np.array([0.3, 0.4])[:n_dof]
    y = y0 + np.outer(sig, g - y0) + np.outer(np.sin(w * t) ** 2, b)
    dy = np.outer(dsig, g - y0) + np.outer(w * np.sin(2 * w * t), b)
    ddy = np.outer(ddsig, g - y0) + np.outer(2 * w * w * np.cos(2 * w * t), b)
    return Demo(t, y, dy, ddy)


def _axis_angle(axis: ArrayLike, angle: ArrayLike) -> FloatArray:
    """Unit quaternions ``[cos(θ/2), sin(θ/2) k]`` (scalar first), shape ``(..., 4)``."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    half = 0.5 * np.asarray(angle, dtype=float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * k], axis=-1)


def _qmul(a: FloatArray, b: FloatArray) -> FloatArray:
    """Hamilton product ``a * b`` of scalar-first quaternions."""
    aw, av = a[..., :1], a[..., 1:]
    bw, bv = b[..., :1], b[..., 1:]
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    v = aw * bv + bw * av + np.cross(av, bv)
    return np.concatenate([w, v], axis=-1)


def synthetic_pose_demo(n_samples: int = 201, duration: float = 1.0) -> Demo:
    """A pose demo ``[x, y, z, q_w, q_x, q_y, q_z]`` for variants claiming ``orientation``.

    The position moves like :func:`synthetic_demo` in 3-D; the orientation
    rotates by ``θ(t) = 1.2 σ(τ)`` rad about a fixed axis ``k``:
    ``Q = [cos(θ/2), sin(θ/2) k]``, ``Q̇ = θ̇ dQ/dθ``,
    ``Q̈ = θ̈ dQ/dθ - θ̇² Q / 4`` (exact derivatives, zero velocity at both ends).
    """
    t = np.linspace(0.0, duration, n_samples)
    tau = t / duration
    sig = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    dsig = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    ddsig = (60 * tau - 180 * tau**2 + 120 * tau**3) / duration**2
    w = np.pi / duration
    p0, pg = np.array([0.0, 0.5, 0.2]), np.array([1.0, -0.3, 0.4])
    b = np.array([0.3, 0.4, -0.2])
    p = p0 + np.outer(sig, pg - p0) + np.outer(np.sin(w * t) ** 2, b)
    dp = np.outer(dsig, pg - p0) + np.outer(w * np.sin(2 * w * t), b)
    ddp = np.outer(ddsig, pg - p0) + np.outer(2 * w * w * np.cos(2 * w * t), b)
    k = np.array([1.0, 2.0, 2.0]) / 3.0
    theta, dtheta, ddtheta = 1.2 * sig, 1.2 * dsig, 1.2 * ddsig
    q = _axis_angle(k, theta)
    dq_dtheta = 0.5 * np.column_stack([-np.sin(theta / 2), np.outer(np.cos(theta / 2), k)])
    dq = dtheta[:, None] * dq_dtheta
    ddq = ddtheta[:, None] * dq_dtheta - 0.25 * (dtheta**2)[:, None] * q
    return Demo(t, np.hstack([p, q]), np.hstack([dp, dq]), np.hstack([ddp, ddq]))


@dataclass(frozen=True)
class _Task:
    """One execution request on a synthetic demo: a new start and a new goal."""

    demo: Demo
    y0: FloatArray
    goal: FloatArray
    other_goal: FloatArray  # for goal changes and leak checks
    via: FloatArray  # (1, n) a via-point off the nominal path
    via_phases: tuple[float, ...] | None  # explicit phases, or None: the variant searches

    @property
    def n(self) -> int:
        return self.demo.n_dof

    @property
    def scale(self) -> float:
        """Motion size ``||g - y0||``."""
        return float(np.linalg.norm(self.goal - self.y0))


def _pose(p: ArrayLike, q: FloatArray) -> FloatArray:
    return np.concatenate([np.asarray(p, dtype=float), q / np.linalg.norm(q)])


def _task(n_dof: int) -> _Task:
    """The execution request on the 1-D, 2-D or pose (7) demo."""
    if n_dof == POSE_DOF:
        demo = synthetic_pose_demo()
        q0, qd = demo.y0[3:], demo.goal[3:]
        y0 = _pose(demo.y0[:3] + 0.1, _qmul(_axis_angle([0, 0, 1], 0.3), q0))
        goal = _pose(demo.goal[:3] + [0.5, 0.3, -0.2], _qmul(_axis_angle([1, 0, 0], 0.4), qd))
        other = _pose(demo.goal[:3] + [-0.2, 0.4, 0.1], _qmul(_axis_angle([0, 1, 0], -0.3), qd))
        mid = 0.5 * (y0 + goal)
        scale = float(np.linalg.norm(goal - y0))
        return _Task(demo, y0, goal, other, _pose(mid[:3] + 0.2 * scale, mid[3:])[None, :], None)
    demo = synthetic_demo(n_dof)
    y0 = demo.y0 + np.array([0.1, 0.1])[:n_dof]
    goal = demo.goal + np.array([0.5, 0.3])[:n_dof]
    other = demo.goal + np.array([-0.2, 0.4])[:n_dof]
    scale = float(np.linalg.norm(goal - y0))
    if n_dof == 1:
        # any in-range 1-D value is passed trivially: overshoot the goal at phase 0.6
        return _Task(demo, y0, goal, other, (goal + 0.25 * (goal - y0))[None, :], (0.6,))
    return _Task(demo, y0, goal, other, (0.5 * (y0 + goal) + 0.2 * scale)[None, :], None)


# --------------------------------------------------------------------------- #
# machinery
# --------------------------------------------------------------------------- #
class CheckFailed(Exception):
    """A check found a contract violation (the message says which)."""


class CheckSkipped(Exception):
    """A check does not apply to this variant (the message says why)."""


CheckFn = Callable[["_Context"], str]
_CHECKS: list[tuple[str, CheckFn]] = []


def _check(name: str) -> Callable[[CheckFn], CheckFn]:
    def deco(fn: CheckFn) -> CheckFn:
        _CHECKS.append((name, fn))
        return fn

    return deco


def check_names() -> list[str]:
    """Names of all checks, in the order :func:`check_variant` runs them."""
    return [name for name, _ in _CHECKS]


@dataclass
class _Context:
    cls: type[Variant]
    params: Mapping[str, Any]
    tasks: dict[int, _Task]

    def new(self, n_dof: int) -> Variant:
        """A fresh instance fitted on the ``n_dof`` demo."""
        v = self.cls(**self.params)
        out = v.fit(self.tasks[n_dof].demo)
        if out is not v:
            raise CheckFailed("fit() did not return self")
        return v

    @property
    def capabilities(self) -> frozenset[str]:
        return frozenset(self.cls.capabilities)

    @property
    def main(self) -> _Task:
        """The task with the most DoFs (used by single-task checks)."""
        return self.tasks[max(self.tasks)]

    def claims(self, feature: str) -> bool:
        return feature in self.cls.capabilities


def _max_steps(v: Variant, duration: float, dt: float) -> int:
    rule = v.stopping
    factor = 1.0 if rule.fixed_duration else rule.max_factor
    return math.ceil(factor * duration / dt) + 10


def _execute(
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
    for k in range(_max_steps(v, duration, dt)):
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
        f"execution did not stop within {_max_steps(v, duration, dt)} steps "
        f"(t = {state.t!r}; expected at most ~{duration * rule.max_factor:g} s)"
    )


def _path_distance(y: FloatArray, p: FloatArray) -> float:
    """Distance from ``p`` to the polyline through the samples ``y (M, n)``.

    Segments, not samples: at the check's ``dt`` a sample can be half a step
    (about 1 % of the motion) from the point the path actually passes.
    """
    a, ab = y[:-1], np.diff(y, axis=0)
    den = np.einsum("ij,ij->i", ab, ab)
    u = np.einsum("ij,ij->i", p - a, ab) / np.where(den > 0, den, 1.0)
    closest = a + np.clip(u, 0.0, 1.0)[:, None] * ab
    return float(np.linalg.norm(closest - p, axis=1).min())


def _max_diff(a: Trajectory, b: Trajectory) -> float:
    if a.y.shape != b.y.shape:
        return math.inf
    return float(max(np.abs(a.t - b.t).max(), np.abs(a.y - b.y).max(), np.abs(a.dy - b.dy).max()))


def _raises(exc_type: type[BaseException], fn: Callable[[], Any]) -> BaseException | None:
    """Call ``fn``; return the exception if it raised ``exc_type``, else None."""
    try:
        fn()
    except exc_type as exc:
        return exc
    return None


def _expect_value_error(what: str, fn: Callable[[], Any]) -> None:
    try:
        fn()
    except ValueError:
        return
    except Exception as exc:
        raise CheckFailed(f"{what} raised {type(exc).__name__} instead of ValueError") from exc
    raise CheckFailed(f"{what} was accepted silently (expected ValueError)")


def _shape_ok(x: Any, shape: tuple[int, ...]) -> bool:
    return isinstance(x, np.ndarray) and x.shape == shape and bool(np.all(np.isfinite(x)))


def _check_state(st: Any, n: int, what: str) -> State:
    if not isinstance(st, State):
        raise CheckFailed(f"{what} returned {type(st).__name__}, not State")
    for attr in ("y", "dy", "ddy"):
        if not _shape_ok(getattr(st, attr), (n,)):
            val = getattr(st, attr)
            raise CheckFailed(
                f"{what}: State.{attr} must be a finite array of shape ({n},), "
                f"got {getattr(val, 'shape', type(val).__name__)}"
            )
    if not (math.isfinite(st.t) and math.isfinite(st.s)):
        raise CheckFailed(f"{what}: State.t and State.s must be finite")
    return st


# --------------------------------------------------------------------------- #
# interface
# --------------------------------------------------------------------------- #
@_check("interface.attributes")
def _attributes(ctx: _Context) -> str:
    cls = ctx.cls
    if not isinstance(cls.name, str) or not cls.name:
        raise CheckFailed(f"'name' must be a non-empty str, got {cls.name!r}")
    if not isinstance(cls.label, str) or not cls.label:
        raise CheckFailed(f"'label' must be a non-empty str, got {cls.label!r}")
    caps = cls.capabilities
    if not isinstance(caps, frozenset) or not all(isinstance(c, str) for c in caps):
        raise CheckFailed(f"'capabilities' must be a frozenset of str, got {caps!r}")
    unknown = set(caps) - CAPABILITIES
    if unknown:
        raise CheckFailed(f"unknown capabilities {sorted(unknown)}; allowed {sorted(CAPABILITIES)}")
    if not isinstance(cls.stopping, StoppingRule):
        raise CheckFailed(f"'stopping' must be a StoppingRule, got {cls.stopping!r}")
    return f"name={cls.name!r}, label={cls.label!r}"


@_check("interface.constructor")
def _constructor(ctx: _Context) -> str:
    try:
        v = ctx.cls(**ctx.params)
    except Exception as exc:
        raise CheckFailed(
            f"constructing with {dict(ctx.params) or 'defaults'} raised {type(exc).__name__}: {exc}"
        ) from exc
    params = v.get_params()
    if not isinstance(params, dict):
        raise CheckFailed(f"get_params() must return a dict, got {type(params).__name__}")
    repr(v)
    return f"{len(params)} hyper-parameters"


@_check("interface.fit")
def _fit(ctx: _Context) -> str:
    for n in ctx.tasks:
        v = ctx.cls(**ctx.params)
        out = v.fit(ctx.tasks[n].demo)
        if out is not v:
            raise CheckFailed(f"fit() returned {out!r}, not self")
        if v.n_dof != n:
            raise CheckFailed(f"n_dof is {v.n_dof} after fitting a {n}-DoF demo")
    return f"returns self (demos with {' and '.join(str(n) for n in ctx.tasks)} DoFs)"


@_check("interface.start")
def _start(ctx: _Context) -> str:
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        st = _check_state(v.start(task.y0, task.goal, DURATION), n, "start()")
        if st.t != 0.0:
            raise CheckFailed(f"start() state has t = {st.t!r}, expected 0")
        err = float(np.abs(st.y - task.y0).max())
        if err > 1e-9 * task.scale:
            raise CheckFailed(f"start() state is {err:.3g} away from y0")
    return "State at t = 0, y = y0, shapes (n,)"


@_check("interface.step")
def _step(ctx: _Context) -> str:
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        st = v.start(task.y0, task.goal, DURATION)
        t = st.t
        for dt in (DT, 0.003, 0.0071):
            st = _check_state(v.step(dt), n, f"step({dt})")
            if not math.isclose(st.t, t + dt, rel_tol=1e-12, abs_tol=1e-12):
                raise CheckFailed(f"step({dt}) moved t from {t!r} to {st.t!r}")
            t = st.t
    return "t advances by dt, shapes (n,)"


@_check("interface.rollout")
def _rollout(ctx: _Context) -> str:
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        v.start(task.y0, task.goal, DURATION)
        if not v.step(DT).t > 0:  # rollout() would never stop
            raise CheckFailed("not run: step() does not advance t")
        tr = v.rollout(task.y0, task.goal, DURATION, DT)
        if not isinstance(tr, Trajectory):
            raise CheckFailed(f"rollout() returned {type(tr).__name__}, not Trajectory")
        m = len(tr.t)
        if m < 2:
            raise CheckFailed(f"rollout() has {m} sample(s)")
        for attr, shape in (("t", (m,)), ("s", (m,)), ("y", (m, n)), ("dy", (m, n))):
            if not _shape_ok(getattr(tr, attr), shape):
                raise CheckFailed(f"Trajectory.{attr} must be finite with shape {shape}")
        if not _shape_ok(tr.ddy, (m, n)):
            raise CheckFailed(f"Trajectory.ddy must be finite with shape {(m, n)}")
        if tr.t[0] != 0.0 or np.any(np.diff(tr.t) <= 0):
            raise CheckFailed("Trajectory.t must start at 0 and increase strictly")
        last = State(float(tr.t[-1]), float(tr.s[-1]), tr.y[-1], tr.dy[-1], tr.ddy[-1])
        if not v.stopping.done(last, task.goal, DURATION):
            raise CheckFailed(f"rollout() stopped at t = {tr.t[-1]:.4g} before its stopping rule")
    return f"Trajectory with consistent shapes ({m} samples for {n} DoFs)"


# --------------------------------------------------------------------------- #
# capabilities
# --------------------------------------------------------------------------- #
def _started(ctx: _Context) -> tuple[Variant, _Task]:
    task = ctx.main
    v = ctx.new(task.n)
    v.start(task.y0, task.goal, DURATION)
    v.step(DT)
    return v, task


def _capability_check(
    ctx: _Context, feature: str, calls: list[tuple[str, Callable[[Variant, _Task], Any]]]
) -> str:
    """Unsupported: every call raises UnsupportedFeature.  Supported: none raises."""
    if not ctx.claims(feature):
        for what, call in calls:
            v, task = _started(ctx)
            exc = _raises(Exception, lambda v=v, task=task, call=call: call(v, task))
            if not isinstance(exc, UnsupportedFeature):
                got = "nothing" if exc is None else type(exc).__name__
                raise CheckFailed(
                    f"'{feature}' is not declared but {what} raised {got}, "
                    "expected UnsupportedFeature"
                )
        return f"not declared: {', '.join(w for w, _ in calls)} -> UnsupportedFeature"
    v, task = _started(ctx)
    if not v.supports(feature):
        raise CheckFailed(f"supports('{feature}') is False although declared")
    for what, call in calls:
        try:
            call(v, task)
            _check_state(v.step(DT), task.n, f"step() after {what}")
        except Exception as exc:
            raise CheckFailed(
                f"'{feature}' is declared but {what} raised {type(exc).__name__}: {exc}"
            ) from exc
    return f"declared: {', '.join(w for w, _ in calls)} accepted"


@_check("capabilities.online_goal")
def _cap_goal(ctx: _Context) -> str:
    return _capability_check(
        ctx, "online_goal", [("set_goal()", lambda v, t: v.set_goal(t.other_goal))]
    )


@_check("capabilities.via_points")
def _cap_via(ctx: _Context) -> str:
    return _capability_check(
        ctx,
        "via_points",
        [
            ("set_via_points()", lambda v, t: v.set_via_points("check", t.via)),
            ("clear_via_points()", lambda v, t: v.clear_via_points("check")),
        ],
    )


@_check("capabilities.reverse")
def _cap_reverse(ctx: _Context) -> str:
    return _capability_check(ctx, "reverse", [("reverse()", lambda v, t: v.reverse())])


# --------------------------------------------------------------------------- #
# input validation
# --------------------------------------------------------------------------- #
def _bad(task: _Task, which: str) -> FloatArray:
    nan = task.y0.copy()
    nan[0] = np.nan
    return {"nan": nan, "shape": np.append(task.y0, 0.0)}[which]


@_check("validation.start_inputs")
def _val_start(ctx: _Context) -> str:
    task = ctx.main
    v = ctx.new(task.n)
    y0, g = task.y0, task.goal
    cases = [
        ("start() with NaN y0", lambda: v.start(_bad(task, "nan"), g, DURATION)),
        ("start() with NaN goal", lambda: v.start(y0, _bad(task, "nan"), DURATION)),
        ("start() with y0 of n + 1 DoFs", lambda: v.start(_bad(task, "shape"), g, DURATION)),
        ("start() with goal of n + 1 DoFs", lambda: v.start(y0, _bad(task, "shape"), DURATION)),
        ("start() with duration 0", lambda: v.start(y0, g, 0.0)),
        ("start() with duration -1", lambda: v.start(y0, g, -1.0)),
        ("start() with duration NaN", lambda: v.start(y0, g, math.nan)),
    ]
    for what, fn in cases:
        _expect_value_error(what, fn)
    return f"{len(cases)} bad start() calls raise ValueError"


@_check("validation.dt")
def _val_dt(ctx: _Context) -> str:
    task = ctx.main
    v = ctx.new(task.n)
    v.start(task.y0, task.goal, DURATION)
    _expect_value_error("step(0)", lambda: v.step(0.0))
    _expect_value_error("step(-0.01)", lambda: v.step(-0.01))
    _expect_value_error("step(NaN)", lambda: v.step(math.nan))
    _expect_value_error("rollout() with dt 0", lambda: v.rollout(task.y0, task.goal, 1.0, 0.0))
    return "dt <= 0 and NaN raise ValueError"


@_check("validation.online_goal")
def _val_goal(ctx: _Context) -> str:
    if not ctx.claims("online_goal"):
        raise CheckSkipped("variant does not claim 'online_goal'")
    v, task = _started(ctx)
    _expect_value_error("set_goal() with NaN", lambda: v.set_goal(_bad(task, "nan")))
    _expect_value_error("set_goal() with n + 1 DoFs", lambda: v.set_goal(_bad(task, "shape")))
    return "NaN and wrongly shaped goals raise ValueError"


@_check("validation.via_points")
def _val_via(ctx: _Context) -> str:
    if not ctx.claims("via_points"):
        raise CheckSkipped("variant does not claim 'via_points'")
    v, task = _started(ctx)
    pt = task.via
    _expect_value_error(
        f"set_via_points() with {task.n + 1}-D points for {task.n} DoFs",
        lambda: v.set_via_points("bad", np.hstack([pt, pt[:, :1]])),
    )
    nan = pt.copy()
    nan[0, 0] = np.nan
    _expect_value_error("set_via_points() with NaN", lambda: v.set_via_points("bad", nan))
    _expect_value_error(
        "set_via_points() with phase 1.5", lambda: v.set_via_points("bad", pt, [1.5])
    )
    return "wrong dimension, NaN and out-of-range phases raise ValueError"


# --------------------------------------------------------------------------- #
# behaviour
# --------------------------------------------------------------------------- #
@_check("behaviour.determinism")
def _determinism(ctx: _Context) -> str:
    worst = 0.0
    for n, task in ctx.tasks.items():
        a = _execute(ctx.new(n), task.y0, task.goal)
        b = _execute(ctx.new(n), task.y0, task.goal)
        d = _max_diff(a, b)
        if d > IDENTICAL_TOL * task.scale:
            raise CheckFailed(f"two fresh instances differ by {d:.3g} ({n}-D)")
        worst = max(worst, d)
    return f"fresh instances agree (max diff {worst:.1e})"


def _disturb(ctx: _Context, task: _Task) -> Callable[[Variant, State, int], None]:
    """Events that exercise every declared capability during an execution."""

    def events(v: Variant, state: State, k: int) -> None:
        if k == 20 and ctx.claims("online_goal"):
            v.set_goal(task.other_goal)
        if k == 30 and ctx.claims("via_points"):
            v.set_via_points("leak", task.via)

    return events


@_check("behaviour.no_state_leak")
def _no_leak(ctx: _Context) -> str:
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        first = _execute(v, task.y0, task.goal)
        _execute(v, task.goal, task.other_goal, dt=0.007, duration=0.6)
        _execute(v, task.y0, task.goal, events=_disturb(ctx, task))
        v.start(task.y0, task.other_goal, DURATION)
        v.step(DT)
        if ctx.claims("online_goal"):
            v.set_goal(task.goal)  # pending, never applied: must not survive start()
        again = _execute(v, task.y0, task.goal)
        d = _max_diff(first, again)
        if d > IDENTICAL_TOL * task.scale:
            raise CheckFailed(
                f"the same rollout differs by {d:.3g} after other executions ({n}-D): "
                "start() must reset all execution state"
            )
    return "repeated rollouts are identical after other executions"


@_check("behaviour.dt_convergence")
def _dt_convergence(ctx: _Context) -> str:
    worst = 0.0
    for n, task in ctx.tasks.items():
        coarse = _execute(ctx.new(n), task.y0, task.goal, dt=DT)
        fine = _execute(ctx.new(n), task.y0, task.goal, dt=DT / 2)
        t_end = min(coarse.t[-1], fine.t[-1], DURATION)
        keep = coarse.t <= t_end + 1e-12
        yf = np.column_stack([np.interp(coarse.t[keep], fine.t, fine.y[:, k]) for k in range(n)])
        d = float(np.abs(coarse.y[keep] - yf).max()) / task.scale
        if d > DT_TOL:
            raise CheckFailed(
                f"rollouts with dt={DT} and dt={DT / 2} differ by {d:.1%} of the motion "
                f"({n}-D, tol {DT_TOL:.0%}): the integration must use dt"
            )
        worst = max(worst, d)
    return f"dt vs dt/2 differ by {worst:.2%} of the motion (tol {DT_TOL:.0%})"


def _goal_tol(v: Variant) -> float:
    return GOAL_TOL_FIXED if v.stopping.fixed_duration else GOAL_TOL


@_check("behaviour.goal_reached")
def _goal_reached(ctx: _Context) -> str:
    worst = 0.0
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        tr = _execute(v, task.y0, task.goal)
        err = float(np.linalg.norm(tr.y[-1] - task.goal)) / task.scale
        tol = _goal_tol(v)
        if err > tol:
            raise CheckFailed(
                f"ends {err:.2%} of the motion away from the goal ({n}-D, tol {tol:.0%})"
            )
        worst = max(worst, err)
    tol = GOAL_TOL_FIXED if ctx.cls.stopping.fixed_duration else GOAL_TOL
    return f"final error {worst:.2%} of the motion (tol {tol:.0%})"


@_check("behaviour.goal_change_reached")
def _goal_change(ctx: _Context) -> str:
    if not ctx.claims("online_goal"):
        raise CheckSkipped("variant does not claim 'online_goal'")
    worst = 0.0
    for n, task in ctx.tasks.items():
        v = ctx.new(n)

        def events(v: Variant, state: State, k: int, task: _Task = task) -> None:
            if k == int(0.4 * DURATION / DT):
                v.set_goal(task.other_goal)

        tr = _execute(v, task.y0, task.goal, events=events)
        err = float(np.linalg.norm(tr.y[-1] - task.other_goal)) / task.scale
        tol = _goal_tol(v)
        if err > tol:
            raise CheckFailed(
                f"after a goal change at 40% of the motion it ends {err:.2%} away from the "
                f"new goal ({n}-D, tol {tol:.0%})"
            )
        worst = max(worst, err)
    return f"new goal reached within {worst:.2%} of the motion"


@_check("behaviour.via_points_met")
def _via_met(ctx: _Context) -> str:
    if not ctx.claims("via_points"):
        raise CheckSkipped("variant does not claim 'via_points'")
    results = []
    # 2-D / pose: a point off the demo path, phase searched by the variant; 1-D: an
    # overshoot beyond the goal at an explicit phase (see _task).
    for n, task in ctx.tasks.items():
        pt, phases = task.via, task.via_phases

        def events(v: Variant, state: State, k: int, pt=pt, phases=phases) -> None:
            if k == 0:
                v.set_via_points("check", pt, phases)

        v = ctx.new(n)
        tr = _execute(v, task.y0, task.goal, events=events)
        d = _path_distance(tr.y, pt[0]) / task.scale
        if d > VIA_TOL:
            raise CheckFailed(
                f"path passes {d:.2%} of the motion from the via-point ({n}-D, tol {VIA_TOL:.0%})"
            )
        err = float(np.linalg.norm(tr.y[-1] - task.goal)) / task.scale
        if err > _goal_tol(v):
            raise CheckFailed(f"with a via-point it ends {err:.2%} away from the goal ({n}-D)")
        results.append(d)
    return f"closest approach {max(results):.2%} of the motion (tol {VIA_TOL:.0%})"


@_check("behaviour.reverse_returns")
def _reverse_returns(ctx: _Context) -> str:
    if not ctx.claims("reverse"):
        raise CheckSkipped("variant does not claim 'reverse'")
    task = ctx.main
    v = ctx.new(task.n)
    _execute(v, task.y0, task.goal)
    v.reverse()
    steps = _max_steps(v, DURATION, DT)
    ys = np.array([v.step(DT).y for _ in range(steps)])
    err = float(np.linalg.norm(ys[-1] - task.y0)) / task.scale
    tol = _goal_tol(v)
    if err > tol:
        raise CheckFailed(
            f"reverse motion ends {err:.2%} of the motion away from y0 (tol {tol:.0%})"
        )
    return f"returns to y0 within {err:.2%} of the motion"


# --------------------------------------------------------------------------- #
# entry point
# --------------------------------------------------------------------------- #
def check_variant(
    cls_or_name: type[Variant] | str, params: Mapping[str, Any] | None = None
) -> CheckReport:
    """Run the conformance checks on a variant.

    Parameters
    ----------
    cls_or_name : type or str
        A :class:`~variants.base.Variant` subclass, or a registered name
        (plug-ins included).
    params : mapping, optional
        Constructor keywords (default: the variant's defaults).

    Returns
    -------
    CheckReport
        Every check with pass / fail / skip and why; ``report.passed`` is the
        verdict and :meth:`CheckReport.raise_for_failures` turns it into an
        exception (for use in a plug-in's own test suite).

    Raises
    ------
    TypeError
        If ``cls_or_name`` is neither a Variant subclass nor a name.
    ValueError
        If the name is not registered.

    Examples
    --------
    >>> from dmpbench.variants import check_variant
    >>> check_variant("dmp").passed
    True
    """
    if isinstance(cls_or_name, str):
        from .registry import get

        cls = get(cls_or_name)
    elif isinstance(cls_or_name, type) and issubclass(cls_or_name, Variant):
        cls = cls_or_name
    else:
        raise TypeError(
            f"check_variant() expects a Variant subclass or a name, got {cls_or_name!r}"
        )
    caps = cls.capabilities if isinstance(cls.capabilities, frozenset) else frozenset()
    report = CheckReport(cls.name or cls.__name__, caps)
    dofs = (POSE_DOF,) if "orientation" in caps else (1, 2)
    ctx = _Context(cls, dict(params or {}), {n: _task(n) for n in dofs})
    for name, fn in _CHECKS:
        try:
            result = CheckResult(name, "pass", fn(ctx))
        except CheckSkipped as exc:
            result = CheckResult(name, "skip", str(exc))
        except CheckFailed as exc:
            result = CheckResult(name, "fail", str(exc))
        except Exception as exc:
            result = CheckResult(name, "fail", f"unexpected {type(exc).__name__}: {exc}")
        report.results.append(result)
    return report
