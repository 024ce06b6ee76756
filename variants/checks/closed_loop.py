"""The closed-loop checks of the conformance suite: a measured state is used or ignored.

A closed-loop step (:meth:`~dmpbench.variants.interface.Variant.step` with
``y_measured``) hands the variant the robot's measured state.  A variant that
does not declare ``measured_state`` must step exactly as without it; one that
declares it must be deterministic under the same measurements (docs/plugins.md §2.2).
"""

from __future__ import annotations

import math

import numpy as np

from ..data import Trajectory
from ..interface import Variant
from .support import (
    DT,
    DURATION,
    IDENTICAL_TOL,
    CheckContext,
    CheckFailed,
    CheckSkipped,
    Registry,
    expect_value_error,
    max_diff,
    max_steps,
    registrar,
)
from .tasks import Task

#: The checks of this module, in the order they run.
CHECKS: Registry = []
_check = registrar(CHECKS)

#: Steps during which the synthetic robot lags behind the command (a hold, then a release).
HELD_STEPS = range(10, 30)
#: How far the synthetic robot lags while held, in motion sizes (first DoF).
HELD_OFFSET = 0.05


def _measured(v: Variant, task: Task, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The synthetic robot's state before step ``k``: the command, off along DoF 0 while held."""
    state = v.state
    y = np.array(state.y, dtype=float)
    dy = np.array(state.dy, dtype=float)
    if k in HELD_STEPS:
        y[0] -= HELD_OFFSET * task.scale
        dy[0] = 0.0
    return y, dy


def _closed_loop(v: Variant, task: Task, measure: bool) -> Trajectory:
    """Step ``v`` to its stopping rule, handing it :func:`_measured` when ``measure``."""
    rule = v.stopping
    state = v.start(task.y0, task.goal, DURATION)
    states = [state]
    for k in range(max_steps(v, DURATION, DT)):
        if rule.done(state, v.goal, DURATION):
            return Trajectory.from_states(states)
        h = min(DT, DURATION - state.t) if rule.fixed_duration else DT
        state = v.step(h, *_measured(v, task, k)) if measure else v.step(h)
        if not (np.all(np.isfinite(state.y)) and np.all(np.isfinite(state.dy))):
            raise CheckFailed(f"non-finite state at t = {state.t:.3g} s of a closed-loop run")
        states.append(state)
    if rule.done(state, v.goal, DURATION):
        return Trajectory.from_states(states)
    raise CheckFailed(f"closed-loop execution did not stop within {len(states)} steps")


@_check("closed_loop.ignored")
def _ignored(ctx: CheckContext) -> str:
    """A variant that does not declare ``measured_state`` steps as if nothing was measured."""
    worst = 0.0
    for n, task in ctx.tasks.items():
        v = ctx.new(n)
        if v.supports("measured_state"):
            raise CheckSkipped("the variant declares measured_state (it uses the measurement)")
        a = _closed_loop(v, task, measure=False)
        b = _closed_loop(ctx.new(n), task, measure=True)
        d = max_diff(a, b)
        if d > IDENTICAL_TOL * task.scale:
            raise CheckFailed(
                f"a measured state changed the output by {d:.3g} ({n}-D) although the "
                "variant does not declare measured_state"
            )
        worst = max(worst, d)
    return "measured states are ignored: identical output with and without them"


@_check("closed_loop.used")
def _used(ctx: CheckContext) -> str:
    """A variant that declares ``measured_state`` uses the measurements, deterministically."""
    worst, moved = 0.0, 0.0
    for n, task in ctx.tasks.items():
        if not ctx.new(n).supports("measured_state"):
            raise CheckSkipped("the variant does not declare measured_state")
        a = _closed_loop(ctx.new(n), task, measure=True)
        b = _closed_loop(ctx.new(n), task, measure=True)
        d = max_diff(a, b)
        if d > IDENTICAL_TOL * task.scale:
            raise CheckFailed(f"two fresh instances given the same measurements differ by {d:.3g}")
        worst = max(worst, d)
        open_loop = _closed_loop(ctx.new(n), task, measure=False)
        moved = max(moved, max_diff(a, open_loop))
    if moved <= IDENTICAL_TOL * max(task.scale for task in ctx.tasks.values()):
        raise CheckFailed(
            "declares measured_state but the measurements change nothing: the closed-loop run "
            "equals the open-loop one (declare it only if the step uses them)"
        )
    how = "changed its length" if math.isinf(moved) else f"moved it by {moved:.3g}"
    return f"deterministic (max diff {worst:.1e}); the measurements {how}"


@_check("validation.measured_state")
def _val_measured(ctx: CheckContext) -> str:
    task = ctx.main
    v = ctx.new(task.n)
    v.start(task.y0, task.goal, DURATION)
    y = np.array(task.y0, dtype=float)
    bad = y.copy()
    bad[0] = math.nan
    expect_value_error("step() with a NaN y_measured", lambda: v.step(DT, bad))
    expect_value_error("step() with y_measured of n + 1", lambda: v.step(DT, np.append(y, 0.0)))
    expect_value_error("step() with dy_measured alone", lambda: v.step(DT, None, y))
    expect_value_error("step() with a NaN dy_measured", lambda: v.step(DT, y, bad))
    return "NaN or wrongly shaped measurements and dy without y raise ValueError"
