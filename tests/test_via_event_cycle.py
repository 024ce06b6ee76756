"""DMP++'s via-point event cycle in one compiled call gives the interpreted path's numbers.

The event (a group without phases set or moved, docs/performance.md §4.2) runs as one
compiled call (``compiled/via_cycle.py``) when the interpreted path's hooks are the
family's own; a subclass that overrides one of them takes ``_step``'s five calls.  Both
must give the same weights, covariances, states, phases, points in use and warnings, bit
for bit, and the compiled entry point must refuse arrays it cannot use.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.compiled.via_cycle import packed_group_size, via_event_cycle
from dmpbench.variants.dmp_pp.primitive import DMPPlusPlus
from dmpbench.variants.dmp_pp.via_groups import PackedGroup
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants

_DEMO = demos.load("comp_scalings")
_Y = _DEMO.y.shape[0]


class _Interpreted(DMPPlusPlus):
    """DMP++ with its own ``_add_group`` (the same one): every event takes ``_step``."""

    def _add_group(self, name, points, phases):  # type: ignore[no-untyped-def]
        super()._add_group(name, points, phases)


def _pair(scaling: str) -> list[DMPPlusPlus]:
    out = []
    for cls in (DMPPlusPlus, _Interpreted):
        v = cls(n_kernels=30, scaling=scaling).fit(_DEMO)
        shift = np.array([-0.3, 0.4, 0.1]) * (scaling != "none")
        v.start(_DEMO.y0, _DEMO.goal + shift, 10.0)
        v.set_via_points("target", _DEMO.y[[int(0.8 * _Y), int(0.9 * _Y)]])
        v.step(0.002)
        out.append(v)
    return out


def _run(v: DMPPlusPlus, events: list[tuple[str, np.ndarray, bool]], dt: float) -> list:
    """Per step: the state's bytes, W, P, phases, indices and the warnings."""
    record = []
    for name, points, fortran in events:
        v.set_via_points(name, np.asfortranarray(points) if fortran else points)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            st = v.step(dt)
        record.append(
            (
                st.t,
                st.s,
                st.y.tobytes(),
                st.dy.tobytes(),
                st.ddy.tobytes(),
                v.W.tobytes(),
                v.P.tobytes(),
                {k: p.tobytes() for k, p in v.via_point_phases.items()},
                {k: p.tolist() for k, p in v.via_point_indices.items()},
                [(str(w.message), w.category) for w in caught],
            )
        )
        record.append(v.step(dt).y.tobytes())  # a regular step after the event
    return record


_EVENT = st.tuples(
    st.sampled_from(["obstacle", "target"]),
    st.lists(st.integers(int(0.05 * _Y), _Y - 1), min_size=1, max_size=4),
    st.floats(0.0, 0.3),
    st.booleans(),
)


@settings(max_examples=12, deadline=None)
@given(
    scaling=st.sampled_from(["none", "rot", "classical"]),
    events=st.lists(_EVENT, min_size=1, max_size=6),
    seed=st.integers(0, 2**16),
    dt=st.sampled_from([0.002, 0.011]),
)
def test_the_compiled_event_gives_the_interpreted_numbers(scaling, events, seed, dt) -> None:
    rng = np.random.default_rng(seed)
    given_events = [
        (name, _DEMO.y[sorted(idx)] + rng.normal(0.0, spread + 1e-9, (len(idx), 3)), fortran)
        for name, idx, spread, fortran in events
    ]
    fast, interpreted = _pair(scaling)
    assert fast._regular.event is not None and interpreted._regular.event is None
    assert _run(fast, given_events, dt) == _run(interpreted, given_events, dt)


def test_a_placed_group_is_kept_packed_and_read_like_a_group() -> None:
    fast, interpreted = _pair("none")
    points = _DEMO.y[[300, 400, 500]]
    for v in (fast, interpreted):
        v.set_via_points("obstacle", points)
        v.step(0.002)
    packed, plain = fast._groups["obstacle"], interpreted._groups["obstacle"]
    assert isinstance(packed, PackedGroup)
    for field in ("phases", "H", "Z", "r", "index"):
        np.testing.assert_array_equal(getattr(packed, field), getattr(plain, field))
    s = fast.state.s
    a, b = packed.future(s, 1.5, fast.basis_), plain.future(s, 1.5, fast.basis_)
    for field in ("phases", "H", "Z", "r", "index"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_a_late_goal_move_after_an_event_re_times_both_alike() -> None:
    """A re-timing maps the packed group's points onto the remainder as a plain group's."""
    fast, interpreted = _pair("none")
    for v in (fast, interpreted):
        v.set_via_points("obstacle", _DEMO.y[[600, 700, 800]])
        for _ in range(3000):
            v.step(0.002)
        v.set_goal(_DEMO.goal + 0.3)
        v.step(0.002)
    assert fast._retimed and interpreted._retimed
    np.testing.assert_array_equal(fast.W, interpreted.W)
    assert fast.via_point_indices.keys() == interpreted.via_point_indices.keys()
    for k in fast.via_point_phases:
        np.testing.assert_array_equal(fast.via_point_phases[k], interpreted.via_point_phases[k])


def _entry_arguments(v: DMPPlusPlus, points: np.ndarray, size: int | None = None) -> tuple:
    table, scratch = v._event_arrays(3)
    L = points.shape[0]
    group = np.empty(packed_group_size(L, 3, 30) if size is None else size)
    return (
        v.W.copy(),
        v.P.copy(),
        v._kern.copy(),
        v._vec.copy(),
        v._cfg.copy(),
        v._phase.x.copy(),
        np.zeros(0),
        points,
        group,
        table,
        scratch,
        np.empty((3, 3)),
        False,
        1,
        1e-9,
        1e9,
        False,
        0.002,
    )


def test_the_entry_point_refuses_points_of_another_width() -> None:
    v, _ = _pair("none")
    with pytest.raises(ValueError, match="another number of coordinates"):
        via_event_cycle(*_entry_arguments(v, np.zeros((2, 2))))


def test_the_entry_point_refuses_a_packed_group_of_the_wrong_size() -> None:
    v, _ = _pair("none")
    points = _DEMO.y[[300, 400]]
    with pytest.raises(ValueError, match="packed group has the wrong number of entries"):
        via_event_cycle(*_entry_arguments(v, points, packed_group_size(2, 3, 30) - 1))


def test_points_not_c_contiguous_take_the_interpreted_event() -> None:
    """The compiled call takes C-contiguous float64 points only; others go to ``_step``."""
    v, _ = _pair("none")
    v.set_via_points("g", np.asfortranarray(_DEMO.y[[300, 400, 500]]))
    v.step(0.002)
    assert not isinstance(v._groups["g"], PackedGroup)
    v.set_via_points("g", _DEMO.y[[300, 400, 500]])
    v.step(0.002)
    assert isinstance(v._groups["g"], PackedGroup)


def test_a_left_out_point_is_warned_of_at_the_same_line_as_by_the_interpreted_event() -> None:
    lines = []
    for compiled in (True, False):
        v = DMPPlusPlus(n_kernels=30).fit(_DEMO)
        v.start(_DEMO.y0, _DEMO.goal, 10.0)
        if not compiled:
            v._regular.event = None
        v.set_via_points("g", [[-5.0, -5.0, -5.0], _DEMO.y[400]])  # the first: behind
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            v.step(0.002)
        assert [str(w.message).split(":")[1] for w in caught] == [" via-point group 'g'"]
        lines.append((caught[0].filename, caught[0].lineno))
        assert v.via_point_indices["g"].tolist() == [1]
    assert lines[0] == lines[1] and lines[0][0].endswith("interface.py")


#: Methods of the interpreted event a subclass may replace, and whether an event calls them.
_HOOKS = ["_peek_changes", "_commit_changes", "_remove_group", "_cycle_update"]
_HOOKS += ["_to_weight_space", "_add_group", "_searched_group", "_search_and_place"]
_HOOKS += ["_event_arrays", "_advance"]


@pytest.mark.parametrize("hook", _HOOKS)
def test_a_subclass_that_replaces_an_event_hook_takes_it(hook: str) -> None:
    """A replaced method of the interpreted event is called on every event (which then
    takes the interpreted path), with the interpreted numbers."""
    calls = []

    def counting(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(hook)
        return getattr(DMPPlusPlus, hook)(self, *args, **kwargs)

    Counting = type("Counting", (DMPPlusPlus,), {hook: counting})
    runs = []
    for cls in (Counting, DMPPlusPlus):
        v = cls(n_kernels=30).fit(_DEMO)
        v.start(_DEMO.y0, _DEMO.goal, 10.0)
        v.set_via_points("g", _DEMO.y[[300, 400]])
        v.step(0.002)
        before = len(calls)
        v.set_via_points("g", _DEMO.y[[310, 410]])
        v.step(0.002)
        if cls is Counting:
            assert len(calls) > before, f"{hook} was not called on the event"
        runs.append((v.W.copy(), v.P.copy(), v.via_point_phases["g"]))
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_created_variant_runs_the_compiled_event() -> None:
    v = variants.create("dmp_pp", n_kernels=30).fit(_DEMO)
    v.start(_DEMO.y0, _DEMO.goal, 10.0)
    v.set_via_points("g", _DEMO.y[[300, 400]])
    v.step(0.002)
    assert isinstance(v._groups["g"], PackedGroup)
    assert v.via_point_groups == ("g",) and v._pending_groups == {}
