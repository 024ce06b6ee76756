"""The interface, capability and input-validation checks of the conformance suite."""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np

from ..core.inputs import FloatArray
from ..data import State, StoppingRule, Trajectory
from ..interface import CAPABILITIES, UnsupportedFeature, Variant
from .support import (
    DT,
    DURATION,
    CheckContext,
    CheckFailed,
    CheckSkipped,
    Registry,
    check_state,
    exception_of,
    execute,
    expect_value_error,
    registrar,
    shape_ok,
)
from .tasks import Task

#: The checks of this module, in the order they run.
CHECKS: Registry = []
_check = registrar(CHECKS)


# --------------------------------------------------------------------------- #
# interface
# --------------------------------------------------------------------------- #
@_check("interface.attributes")
def _attributes(ctx: CheckContext) -> str:
    cls, label = ctx.cls, ctx.label
    if not isinstance(cls.name, str) or not cls.name:
        raise CheckFailed(f"'name' must be a non-empty str, got {cls.name!r}")
    if not isinstance(label, str) or not label:
        raise CheckFailed(f"'label' must be a non-empty str, got {label!r}")
    caps = ctx.declared.capabilities
    if not isinstance(caps, frozenset) or not all(isinstance(c, str) for c in caps):
        raise CheckFailed(f"'capabilities' must be a frozenset of str, got {caps!r}")
    unknown = set(caps) - CAPABILITIES
    if unknown:
        raise CheckFailed(f"unknown capabilities {sorted(unknown)}; allowed {sorted(CAPABILITIES)}")
    if not isinstance(ctx.stopping, StoppingRule):
        raise CheckFailed(f"'stopping' must be a StoppingRule, got {ctx.stopping!r}")
    return f"name={cls.name!r}, label={label!r}"


@_check("interface.constructor")
def _constructor(ctx: CheckContext) -> str:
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
def _fit(ctx: CheckContext) -> str:
    for n in ctx.tasks:
        v = ctx.cls(**ctx.params)
        out = v.fit(ctx.tasks[n].demo)
        if out is not v:
            raise CheckFailed(f"fit() returned {out!r}, not self")
        if v.n_dof != n:
            raise CheckFailed(f"n_dof is {v.n_dof} after fitting a {n}-DoF demo")
    return f"returns self (demos with {' and '.join(str(n) for n in ctx.tasks)} DoFs)"


@_check("interface.start")
def _start(ctx: CheckContext) -> str:
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        st = check_state(v.start(task.y0, task.goal, DURATION), n, "start()", ctx.rates(n))
        if st.t != 0.0:
            raise CheckFailed(f"start() state has t = {st.t!r}, expected 0")
        err = float(np.abs(st.y - task.y0).max())
        if err > 1e-9 * task.scale:
            raise CheckFailed(f"start() state is {err:.3g} away from y0")
    return "State at t = 0, y = y0, shapes (n,)"


@_check("interface.step")
def _step(ctx: CheckContext) -> str:
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        st = v.start(task.y0, task.goal, DURATION)
        t = st.t
        for dt in (DT, 0.003, 0.0071):
            st = check_state(v.step(dt), n, f"step({dt})", ctx.rates(n))
            if not math.isclose(st.t, t + dt, rel_tol=1e-12, abs_tol=1e-12):
                raise CheckFailed(f"step({dt}) moved t from {t!r} to {st.t!r}")
            t = st.t
    return "t advances by dt, shapes (n,)"


@_check("interface.rollout")
def _rollout(ctx: CheckContext) -> str:
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        v.start(task.y0, task.goal, DURATION)
        if not v.step(DT).t > 0:  # rollout() would never stop
            raise CheckFailed("not run: step() does not advance t")
        tr = v.rollout(task.y0, task.goal, DURATION, DT)
        if not isinstance(tr, Trajectory):
            raise CheckFailed(f"rollout() returned {type(tr).__name__}, not Trajectory")
        m, r = len(tr.t), ctx.rates(n)
        if m < 2:
            raise CheckFailed(f"rollout() has {m} sample(s)")
        shapes = {"t": (m,), "s": (m,), "y": (m, n), "dy": (m, r), "ddy": (m, r)}
        for attr, shape in shapes.items():
            if not shape_ok(getattr(tr, attr), shape):
                raise CheckFailed(f"Trajectory.{attr} must be finite with shape {shape}")
        if tr.t[0] != 0.0 or np.any(np.diff(tr.t) <= 0):
            raise CheckFailed("Trajectory.t must start at 0 and increase strictly")
        last = State(float(tr.t[-1]), float(tr.s[-1]), tr.y[-1], tr.dy[-1], tr.ddy[-1])
        if not v.stopping.done(last, task.goal, DURATION):
            raise CheckFailed(f"rollout() stopped at t = {tr.t[-1]:.4g} before its stopping rule")
    return f"Trajectory with consistent shapes ({m} samples for {n} DoFs)"


@_check("interface.inputs_read_only")
def _inputs_read_only(ctx: CheckContext) -> str:
    for task in ctx.tasks.values():
        v = ctx.cls(**ctx.params)
        try:
            v.fit(task.demo)
        except RuntimeError as exc:
            if "changed its input demo" in str(exc):
                raise CheckFailed(str(exc)) from exc
            raise
        y0, goal = task.y0.copy(), task.goal.copy()
        v.start(y0, goal, DURATION)
        v.step(DT)
        if not (np.array_equal(y0, task.y0) and np.array_equal(goal, task.goal)):
            raise CheckFailed("start() changed the y0 or goal array it was given")
    return "fit() leaves its demo as it was; start() leaves y0 and goal"


#: Round-off allowed on the phase range (relative).
PHASE_TOL = 1e-9


def phase_bound(t: float, duration: float) -> float:
    """The largest phase of a forward execution at time ``t``: ``max(1, t / T_f)``.

    In [0, 1] until the commanded duration; after it a linear phase
    ``s = t/T_f`` runs on and the canonical system of DMP++/VMP overshoots 1
    by less than that (docs/plugins.md §2.1, docs/method.md §5.2).
    """
    return max(1.0, t / duration)


@_check("interface.phase_range")
def _phase_range(ctx: CheckContext) -> str:
    worst = 0.0
    for n, task in ctx.tasks.items():
        tr = execute(ctx.new(n), task.y0, task.goal)
        for t, s in zip(tr.t.tolist(), tr.s.tolist(), strict=True):
            hi = phase_bound(t, DURATION)
            if not (-PHASE_TOL <= s <= hi * (1 + PHASE_TOL)):
                raise CheckFailed(
                    f"State.s = {s!r} at t = {t:.4g} s is outside [0, {hi:.4g}] = "
                    f"[0, max(1, t/T_f)] ({n}-D, T_f = {DURATION:g} s)"
                )
        worst = max(worst, float(tr.s.max()))
    return f"s within [0, max(1, t/T_f)] (largest {worst:.4g})"


# --------------------------------------------------------------------------- #
# capabilities
# --------------------------------------------------------------------------- #
def _started(ctx: CheckContext) -> tuple[Variant, Task]:
    task = ctx.main
    v = ctx.new(task.n)
    v.start(task.y0, task.goal, DURATION)
    v.step(DT)
    return v, task


def _capability_check(
    ctx: CheckContext, feature: str, calls: list[tuple[str, Callable[[Variant, Task], Any]]]
) -> str:
    """Unsupported: every call raises UnsupportedFeature.  Supported: none raises."""
    if not ctx.claims(feature):
        for what, call in calls:
            v, task = _started(ctx)
            exc = exception_of(Exception, partial(call, v, task))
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
            check_state(v.step(DT), task.n, f"step() after {what}", ctx.rates(task.n))
        except Exception as exc:
            raise CheckFailed(
                f"'{feature}' is declared but {what} raised {type(exc).__name__}: {exc}"
            ) from exc
    return f"declared: {', '.join(w for w, _ in calls)} accepted"


@_check("capabilities.online_goal")
def _cap_goal(ctx: CheckContext) -> str:
    return _capability_check(
        ctx, "online_goal", [("set_goal()", lambda v, t: v.set_goal(t.other_goal))]
    )


@_check("capabilities.via_points")
def _cap_via(ctx: CheckContext) -> str:
    return _capability_check(
        ctx,
        "via_points",
        [
            ("set_via_points()", lambda v, t: v.set_via_points("check", t.via)),
            ("clear_via_points()", lambda v, t: v.clear_via_points("check")),
        ],
    )


@_check("capabilities.reverse")
def _cap_reverse(ctx: CheckContext) -> str:
    return _capability_check(ctx, "reverse", [("reverse()", lambda v, t: v.reverse())])


# --------------------------------------------------------------------------- #
# input validation
# --------------------------------------------------------------------------- #
def _bad(task: Task, which: str) -> FloatArray:
    nan = task.y0.copy()
    nan[0] = np.nan
    return {"nan": nan, "shape": np.append(task.y0, 0.0)}[which]


@_check("validation.start_inputs")
def _val_start(ctx: CheckContext) -> str:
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
        expect_value_error(what, fn)
    return f"{len(cases)} bad start() calls raise ValueError"


@_check("validation.dt")
def _val_dt(ctx: CheckContext) -> str:
    task = ctx.main
    v = ctx.new(task.n)
    v.start(task.y0, task.goal, DURATION)
    expect_value_error("step(0)", lambda: v.step(0.0))
    expect_value_error("step(-0.01)", lambda: v.step(-0.01))
    expect_value_error("step(NaN)", lambda: v.step(math.nan))
    too_long = 2 * v.max_step
    expect_value_error(f"step({too_long:g}) beyond max_step", lambda: v.step(too_long))
    expect_value_error("rollout() with dt 0", lambda: v.rollout(task.y0, task.goal, 1.0, 0.0))
    return "dt <= 0, NaN and dt > max_step raise ValueError"


@_check("validation.online_goal")
def _val_goal(ctx: CheckContext) -> str:
    if not ctx.claims("online_goal"):
        raise CheckSkipped("variant does not claim 'online_goal'")
    v, task = _started(ctx)
    expect_value_error("set_goal() with NaN", lambda: v.set_goal(_bad(task, "nan")))
    expect_value_error("set_goal() with n + 1 DoFs", lambda: v.set_goal(_bad(task, "shape")))
    return "NaN and wrongly shaped goals raise ValueError"


@_check("validation.via_points")
def _val_via(ctx: CheckContext) -> str:
    if not ctx.claims("via_points"):
        raise CheckSkipped("variant does not claim 'via_points'")
    v, task = _started(ctx)
    pt = task.via
    expect_value_error(
        f"set_via_points() with {task.n + 1}-D points for {task.n} DoFs",
        lambda: v.set_via_points("bad", np.hstack([pt, pt[:, :1]])),
    )
    nan = pt.copy()
    nan[0, 0] = np.nan
    expect_value_error("set_via_points() with NaN", lambda: v.set_via_points("bad", nan))
    expect_value_error(
        "set_via_points() with phase 1.5", lambda: v.set_via_points("bad", pt, [1.5])
    )
    return "wrong dimension, NaN and out-of-range phases raise ValueError"
