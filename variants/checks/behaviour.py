"""The behaviour checks of the conformance suite: determinism, leaks, goals, via-points, reverse."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..basis import basis_path, with_basis
from ..data import State
from ..interface import Variant
from .support import (
    DT,
    DT_TOL,
    DURATION,
    GOAL_TOL,
    GOAL_TOL_FIXED,
    IDENTICAL_TOL,
    VIA_TOL,
    CheckContext,
    CheckFailed,
    CheckSkipped,
    Registry,
    execute,
    max_diff,
    max_steps,
    path_distance,
    registrar,
)
from .tasks import Task

#: The checks of this module, in the order they run.
CHECKS: Registry = []
_check = registrar(CHECKS)


# --------------------------------------------------------------------------- #
# behaviour
# --------------------------------------------------------------------------- #
@_check("behaviour.determinism")
def _determinism(ctx: CheckContext) -> str:
    worst = 0.0
    for n, task in ctx.tasks.items():
        a = execute(ctx.new(n), task.y0, task.goal)
        b = execute(ctx.new(n), task.y0, task.goal)
        d = max_diff(a, b)
        if d > IDENTICAL_TOL * task.scale:
            raise CheckFailed(f"two fresh instances differ by {d:.3g} ({n}-D)")
        worst = max(worst, d)
    return f"fresh instances agree (max diff {worst:.1e})"


def _disturb(ctx: CheckContext, task: Task) -> Callable[[Variant, State, int], None]:
    """Events that exercise every declared capability during an execution."""

    def events(v: Variant, state: State, k: int) -> None:
        if k == 20 and ctx.claims("online_goal"):
            v.set_goal(task.other_goal)
        if k == 30 and ctx.claims("via_points"):
            v.set_via_points("leak", task.via)

    return events


def _same(a: Any, b: Any) -> bool:
    """Equality of parameter values (mappings, sequences and arrays compared element-wise)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.array_equal(a, b))
    try:
        return bool(a == b)
    except Exception:
        return a is b


@_check("behaviour.params_round_trip")
def _params_round_trip(ctx: CheckContext) -> str:
    v = ctx.cls(**ctx.params)
    try:
        params = v.get_params()
    except Exception as exc:
        raise CheckFailed(f"get_params() raised {type(exc).__name__}: {exc}") from exc
    try:
        w = ctx.cls(**params)
    except Exception as exc:
        raise CheckFailed(
            f"rebuilding with type(v)(**v.get_params()) raised {type(exc).__name__}: {exc} "
            "(store each constructor argument as an attribute of the same name)"
        ) from exc
    again = w.get_params()
    changed = sorted(
        set(params) ^ set(again) | {k for k in params if not _same(params[k], again.get(k))}
    )
    if changed:
        raise CheckFailed(f"the rebuilt variant reports other parameters: {changed}")
    worst = 0.0
    for n, task in ctx.tasks.items():
        a = execute(
            ctx.cls(**ctx.params).fit(task.demo), task.y0, task.goal, events=_disturb(ctx, task)
        )
        b = execute(
            ctx.cls(**params).fit(task.demo), task.y0, task.goal, events=_disturb(ctx, task)
        )
        d = max_diff(a, b)
        if d > IDENTICAL_TOL * task.scale:
            c = execute(ctx.new(n), task.y0, task.goal, events=_disturb(ctx, task))
            if max_diff(a, c) > IDENTICAL_TOL * task.scale:
                raise CheckSkipped("not deterministic (behaviour.determinism): nothing to compare")
            raise CheckFailed(
                f"the variant rebuilt from get_params() differs by {d:.3g} ({n}-D): "
                "get_params() must return the constructor arguments"
            )
        worst = max(worst, d)
    return f"{len(params)} parameters rebuild an identical variant (max diff {worst:.1e})"


@_check("behaviour.basis_size")
def _basis_size(ctx: CheckContext) -> str:
    """``basis_parameter`` names a keyword that sets :attr:`basis_size` and the model."""
    name = ctx.cls.basis_parameter
    if name is None:
        raise CheckSkipped("declares no basis (basis_parameter = None)")
    try:
        first = basis_path(name)[0]
    except ValueError as exc:
        raise CheckFailed(str(exc)) from exc
    accepted = inspect.signature(ctx.cls.__init__).parameters
    if first not in accepted and not any(p.kind is p.VAR_KEYWORD for p in accepted.values()):
        raise CheckFailed(f"basis_parameter {name!r} names no keyword of {ctx.cls.__name__}()")
    v = ctx.cls(**ctx.params)
    n = v.basis_size
    if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
        raise CheckFailed(f"basis_size must be an int >= 1 for a variant with a basis, got {n!r}")
    other = n + 3
    w = ctx.cls(**with_basis(ctx.params, name, other, replace=True))
    if w.basis_size != other:
        raise CheckFailed(
            f"constructed with {name}={other}, basis_size reports {w.basis_size!r}: "
            "it must read the keyword basis_parameter names"
        )
    task = ctx.main
    a = execute(v.fit(task.demo), task.y0, task.goal)
    b = execute(w.fit(task.demo), task.y0, task.goal)
    d = max_diff(a, b)
    if not d > IDENTICAL_TOL * task.scale:
        raise CheckFailed(f"{name}={n} and {name}={other} give the same rollout: it is unused")
    return f"{name} = {n} by default; {other} reported and used (rollouts differ by {d:.2g})"


@_check("behaviour.no_state_leak")
def _no_leak(ctx: CheckContext) -> str:
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        first = execute(v, task.y0, task.goal)
        execute(v, task.goal, task.other_goal, dt=0.007, duration=0.6)
        execute(v, task.y0, task.goal, events=_disturb(ctx, task))
        v.start(task.y0, task.other_goal, DURATION)
        v.step(DT)
        if ctx.claims("online_goal"):
            v.set_goal(task.goal)  # pending, never applied: must not survive start()
        again = execute(v, task.y0, task.goal)
        d = max_diff(first, again)
        if d > IDENTICAL_TOL * task.scale:
            raise CheckFailed(
                f"the same rollout differs by {d:.3g} after other executions ({n}-D): "
                "start() must reset all execution state"
            )
    return "repeated rollouts are identical after other executions"


@_check("behaviour.dt_convergence")
def _dt_convergence(ctx: CheckContext) -> str:
    worst = 0.0
    for n, task in ctx.tasks.items():
        coarse = execute(ctx.new(n), task.y0, task.goal, dt=DT)
        fine = execute(ctx.new(n), task.y0, task.goal, dt=DT / 2)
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
def _goal_reached(ctx: CheckContext) -> str:
    worst = 0.0
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        tr = execute(v, task.y0, task.goal)
        err = float(np.linalg.norm(tr.y[-1] - task.goal)) / task.scale
        tol = _goal_tol(v)
        if err > tol:
            raise CheckFailed(
                f"ends {err:.2%} of the motion away from the goal ({n}-D, tol {tol:.0%})"
            )
        worst = max(worst, err)
    tol = GOAL_TOL_FIXED if ctx.stopping.fixed_duration else GOAL_TOL
    return f"final error {worst:.2%} of the motion (tol {tol:.0%})"


@_check("behaviour.goal_change_reached")
def _goal_change(ctx: CheckContext) -> str:
    if not ctx.claims("online_goal"):
        raise CheckSkipped("variant does not claim 'online_goal'")
    worst = 0.0
    for n, task in ctx.tasks.items():
        v = ctx.new(n)

        def events(v: Variant, state: State, k: int, task: Task = task) -> None:
            if k == int(0.4 * DURATION / DT):
                v.set_goal(task.other_goal)

        tr = execute(v, task.y0, task.goal, events=events)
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
def _via_met(ctx: CheckContext) -> str:
    if not ctx.claims("via_points"):
        raise CheckSkipped("variant does not claim 'via_points'")
    results = []
    # 2-D / pose: a point off the demo path, phase searched by the variant; 1-D: an
    # overshoot beyond the goal at an explicit phase (see task_for).
    for n, task in ctx.tasks.items():
        pt, phases = task.via, task.via_phases

        def events(v: Variant, state: State, k: int, pt=pt, phases=phases) -> None:
            if k == 0:
                v.set_via_points("check", pt, phases)

        v = ctx.new(n)
        tr = execute(v, task.y0, task.goal, events=events)
        d = path_distance(tr.y, pt[0]) / task.scale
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
def _reverse_returns(ctx: CheckContext) -> str:
    if not ctx.claims("reverse"):
        raise CheckSkipped("variant does not claim 'reverse'")
    task = ctx.main
    v = ctx.new(task.n)
    execute(v, task.y0, task.goal)
    v.reverse()
    steps = max_steps(v, DURATION, DT)
    ys = np.array([v.step(DT).y for _ in range(steps)])
    err = float(np.linalg.norm(ys[-1] - task.y0)) / task.scale
    tol = _goal_tol(v)
    if err > tol:
        raise CheckFailed(
            f"reverse motion ends {err:.2%} of the motion away from y0 (tol {tol:.0%})"
        )
    return f"returns to y0 within {err:.2%} of the motion"


# --------------------------------------------------------------------------- #
