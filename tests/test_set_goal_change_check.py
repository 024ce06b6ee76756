"""``set_goal``'s shortcut calls ``_check_change_allowed`` unless the hook needs no call.

The shortcut (a float64 vector of the right shape) skips the hook when it is the default
one or is marked :func:`~dmpbench.variants.requests.refuses_goals_only_without_plain_goal`
(DMP++, which clears ``_plain_goal`` when it starts reversing); any other hook, a
subclass's override of a marked one or a hook set on the instance, is called as before.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.dmp_pp.primitive import DMPPlusPlus

from dmpbench import variants


def _started(cls: type[DMPPlusPlus] = DMPPlusPlus) -> DMPPlusPlus:
    demo = demos.load("comp_scalings")
    v = cls(n_kernels=10).fit(demo)
    v.start(demo.y0, demo.goal, 0.5)
    return v


def test_dmp_pp_refuses_a_float_vector_goal_while_reversing_as_any_goal() -> None:
    v = _started()
    assert v._plain_goal and not v._asks_goal_check
    for _ in range(300):
        v.step(0.002)
    v.reverse()
    assert not v._plain_goal
    messages = []
    for goal in (np.array(v.goal), list(v.goal)):
        with pytest.raises(RuntimeError, match="not accepted while reversing") as err:
            v.set_goal(goal)
        messages.append(str(err.value))
    assert messages[0] == messages[1]
    assert v._pending_goal is None
    v.start(v.goal, v.goal + 0.1, 0.5)  # a new execution accepts goals again
    assert v._plain_goal
    v.set_goal(np.array(v.goal))
    assert v._pending_goal is not None


class _Refusing(DMPPlusPlus):
    def _check_change_allowed(self, request: str) -> None:
        raise RuntimeError(f"refused: {request}")


def test_an_override_of_a_marked_hook_is_called_by_the_shortcut() -> None:
    v = _started(_Refusing)
    assert v._plain_goal and v._asks_goal_check
    with pytest.raises(RuntimeError, match="refused: set_goal"):
        v.set_goal(np.array(v.goal))
    assert v._pending_goal is None


def test_a_hook_set_on_the_instance_is_called_after_the_next_start() -> None:
    calls: list[str] = []
    demo = demos.load("comp_scalings")
    v = variants.create("dmp", n_kernels=10).fit(demo)
    v._check_change_allowed = calls.append  # type: ignore[method-assign]
    v.start(demo.y0, demo.goal, 1.0)
    v.set_goal(np.array(demo.goal))
    assert calls == ["set_goal"]


def test_the_default_hook_is_not_called() -> None:
    demo = demos.load("comp_scalings")
    v = variants.create("dmp", n_kernels=10).fit(demo)
    v.start(demo.y0, demo.goal, 1.0)
    assert v._plain_goal and not v._asks_goal_check
