"""``set_via_points``'s shortcut for a float64 (L, n) array keeps what the checked path keeps.

The shortcut (docs/performance.md §4.2) skips the generic conversion for an array that needs
none; a list of the same numbers takes the checked path.  Both must leave the same pending
group, raise the same errors and keep a private copy.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios import demos
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dmpbench import variants

_DEMO = demos.load("comp_scalings")


def _started(name: str = "dmp_pp"):
    v = variants.create(name).fit(_DEMO)
    v.start(_DEMO.y0, _DEMO.goal, 10.0)
    return v


_V = _started()
_FINITE = st.floats(-1e6, 1e6, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(points=arrays(np.float64, st.tuples(st.integers(1, 6), st.just(3)), elements=_FINITE))
def test_an_array_and_a_list_of_the_same_points_leave_the_same_pending_group(points) -> None:
    _V.set_via_points("fast", points)
    _V.set_via_points("checked", points.tolist())
    fast, checked = _V._pending_groups.pop("fast"), _V._pending_groups.pop("checked")
    assert fast[1] is None and checked[1] is None
    assert fast[0].dtype == checked[0].dtype == np.float64
    np.testing.assert_array_equal(fast[0], checked[0])
    assert fast[0] is not points and not np.shares_memory(fast[0], points)


@pytest.mark.parametrize("layout", ["C", "F", "strided"])
def test_an_array_is_copied_in_the_memory_order_of_the_checked_path(layout: str) -> None:
    """The same layout as the checked path's ``np.array`` (later products may depend on it)."""
    base = _DEMO.y[[300, 400, 500, 600]]
    points = {"C": base, "F": np.asfortranarray(base), "strided": base[::2]}[layout]
    _V.set_via_points("fast", points)
    got = _V._pending_groups.pop("fast")[0]
    want = np.array(points)
    np.testing.assert_array_equal(got, want)
    assert got.flags.c_contiguous == want.flags.c_contiguous
    assert got.flags.f_contiguous == want.flags.f_contiguous
    assert not np.shares_memory(got, points)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_point_is_refused_with_the_checked_path_message(bad: float) -> None:
    points = _DEMO.y[[300, 400, 500]].copy()
    points[1, 2] = bad
    messages = []
    for given_points in (points, points.tolist()):
        with pytest.raises(ValueError) as err:
            _V.set_via_points("obstacle", given_points)
        messages.append(str(err.value))
    assert (
        messages[0]
        == messages[1]
        == "via-points of group 'obstacle' contains NaN or infinite values"
    )
    assert "obstacle" not in _V._pending_groups


@pytest.mark.parametrize(
    "points",
    [np.zeros((2, 2)), np.zeros((2, 3), dtype=np.float32), np.zeros(3), np.zeros((0, 3))],
    ids=["wrong-width", "float32", "one-dimensional", "empty"],
)
def test_arrays_the_shortcut_does_not_take_get_the_checked_path(points) -> None:
    v = _started()
    ndarray_error = list_error = None
    try:
        v.set_via_points("g", points)
    except ValueError as exc:
        ndarray_error = str(exc)
    try:
        v.set_via_points("h", points.tolist())
    except ValueError as exc:
        list_error = str(exc)
    assert (ndarray_error is None) == (list_error is None)
    if ndarray_error is not None:
        assert ndarray_error.replace("'g'", "'h'") == list_error
    else:
        assert v._pending_groups.get("g") is None or v._pending_groups["g"][0].dtype == np.float64


def test_the_shortcut_refuses_a_bad_group_name_as_the_checked_path_does() -> None:
    with pytest.raises(ValueError, match="non-empty string"):
        _V.set_via_points("", _DEMO.y[[300, 400]])


def test_a_variant_that_maps_its_via_points_is_not_shortcut() -> None:
    """The pose DMP++ maps its points (its own hook): the checked path, and its mapping."""
    from dmpbench.variants.hooks import VariantHooks

    pose = type("Mapped", (type(_V),), {"_normalize_via_points": lambda self, p, g: p * 2.0})
    v = pose().fit(_DEMO)
    v.start(_DEMO.y0, _DEMO.goal, 10.0)
    points = _DEMO.y[[300, 400]].copy()
    v.set_via_points("g", points)
    np.testing.assert_array_equal(v._pending_groups["g"][0], points * 2.0)
    assert VariantHooks._normalize_via_points is not pose._normalize_via_points
