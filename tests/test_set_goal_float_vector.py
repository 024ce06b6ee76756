"""A float64 goal vector of the right shape is checked as any other goal.

``set_goal`` takes a shorter way for a plain float64 array of shape ``(n,)``; what
it keeps pending (a private copy, bit for bit) and the errors it raises are those
of the generic conversion, which a list of the same values goes through.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import Demo
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants

_VALUES = st.floats(allow_nan=True, allow_infinity=True, width=64) | st.sampled_from(
    [1e308, -1e308, 0.0, -0.0]
)


def _started(demo: Demo, name: str = "dmp") -> variants.Variant:
    v = variants.create(name, n_kernels=10).fit(demo)
    v.start([0.0, 0.0], [0.9, 0.0], 2.0)
    return v


def _outcome(v: variants.Variant, goal: object) -> tuple[str, bytes | str]:
    v._pending_goal = None
    try:
        v.set_goal(goal)  # type: ignore[arg-type]
    except (ValueError, RuntimeError) as exc:
        return type(exc).__name__, str(exc)
    pending = v._pending_goal
    assert pending is not None and pending.dtype == np.float64 and pending.flags.owndata
    return "pending", pending.tobytes()


@settings(max_examples=200, deadline=None)
@given(st.lists(_VALUES, min_size=2, max_size=2))
def test_a_float_vector_is_kept_as_a_list_of_its_values_is(demo_vp: Demo, values) -> None:
    v = _started(demo_vp)
    vector = np.array(values, dtype=np.float64)
    assert _outcome(v, vector) == _outcome(v, list(values))


def test_the_pending_goal_is_a_private_copy(demo_vp: Demo) -> None:
    v = _started(demo_vp)
    goal = np.array([0.5, 0.1])
    v.set_goal(goal)
    goal[0] = 7.0
    np.testing.assert_array_equal(v._pending_goal, [0.5, 0.1])
    v.step(0.002)
    np.testing.assert_array_equal(v.goal, [0.5, 0.1])


@pytest.mark.parametrize(
    "goal",
    [np.zeros(3), np.zeros((2, 1)), np.zeros(2, dtype=np.float32), np.zeros(2, dtype=complex)],
)
def test_other_arrays_raise_as_before(demo_vp: Demo, goal: np.ndarray) -> None:
    v = _started(demo_vp)
    if goal.dtype == np.float32:
        assert _outcome(v, goal) == _outcome(v, goal.astype(np.float64))
        return
    with pytest.raises(ValueError, match="goal must"):
        v.set_goal(goal)


def test_a_float_vector_is_refused_while_reversing(demo_vp: Demo) -> None:
    v = _started(demo_vp, "dmp_pp")
    for _ in range(50):
        v.step(0.01)
    v.reverse(1.0)
    assert _outcome(v, np.array([0.5, 0.1])) == _outcome(v, [0.5, 0.1])
    assert _outcome(v, np.array([0.5, 0.1]))[0] == "RuntimeError"


def test_a_float_vector_before_start_raises_as_before(demo_vp: Demo) -> None:
    v = variants.create("dmp", n_kernels=10).fit(demo_vp)
    with pytest.raises(RuntimeError, match="call start"):
        v.set_goal(np.array([0.5, 0.1]))


def test_a_mapped_goal_takes_the_generic_path(demo_vp: Demo) -> None:
    """A class with its own ``_normalize_point`` (the pose variants) maps every goal."""
    from dmpbench.variants.hooks import VariantHooks

    assert _started(demo_vp)._plain_goal
    pose = [name for name in variants.available() if "pose" in name]
    keep = VariantHooks._normalize_point
    assert pose and all(variants.get(name)._normalize_point is not keep for name in pose)


def test_a_goal_mapping_added_later_is_applied_to_arrays_too(demo_vp: Demo) -> None:
    """A ``_normalize_point`` set on an instance before ``start``: arrays are mapped like lists."""
    v = variants.create("dmp").fit(demo_vp)
    v._normalize_point = lambda value, name, start: value + 1.0  # type: ignore[method-assign]
    v.start(demo_vp.y0, demo_vp.goal, 1.0)
    goal = demo_vp.goal + 0.1
    v.set_goal(goal.tolist())
    from_list = v.step(0.002)
    w = variants.create("dmp").fit(demo_vp)
    w._normalize_point = lambda value, name, start: value + 1.0  # type: ignore[method-assign]
    w.start(demo_vp.y0, demo_vp.goal, 1.0)
    w.set_goal(goal.copy())
    np.testing.assert_array_equal(w.step(0.002).y, from_list.y)
    assert w.goal is not None
    np.testing.assert_array_equal(w.goal, goal + 1.0)
