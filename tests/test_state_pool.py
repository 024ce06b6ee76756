"""A state handed out by a step never changes later, though unheld states are reused."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.data import NO_CHANGES
from dmpbench.variants.state_pool import StatePool
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants

DT = 0.002
NAMES = ["dmp", "dmp_rot", "dmp_bio_plus", "vmp", "dmp_pp"]


def _running(name: str) -> variants.Variant:
    demo = demos.load("comp_scalings")
    v = variants.create(name, n_kernels=30).fit(demo)
    v.start(demo.y0, demo.goal + np.array([-0.2, 0.3, 0.0]), 2.0)
    if v.supports("via_points"):
        v.set_via_points("obstacle", demo.y[[300, 400]])
    return v


def _snapshot(state: variants.State) -> tuple[float, float, list, list, list]:
    return state.t, state.s, state.y.tolist(), state.dy.tolist(), state.ddy.tolist()


def test_a_pool_reuses_a_state_that_nothing_holds() -> None:
    pool = StatePool(3)
    first = id(pool.take(0.0, 0.0))
    second = id(pool.take(1.0, 0.1))
    assert id(pool.take(2.0, 0.2)) == first  # two calls ago, and held by nothing
    assert id(pool.take(3.0, 0.3)) == second
    held = pool.take(4.0, 0.4)
    pool.take(5.0, 0.5)
    assert pool.take(6.0, 0.6) is not held
    assert (held.t, held.s) == (4.0, 0.4)


@pytest.mark.parametrize("keep", ["state", "y", "dy", "ddy", "slice", "rows view"])
def test_a_pool_never_reuses_what_is_held(keep: str) -> None:
    pool = StatePool(2)
    state = pool.take(0.0, 0.0)
    pool.rows[:] = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]
    kept = {
        "state": state,
        "y": state.y,
        "dy": state.dy,
        "ddy": state.ddy,
        "slice": state.ddy[1:],
        "rows view": state.y.base[:, :1],
    }[keep]
    del state
    for k in range(1, 6):
        pool.take(float(k), 0.0)
        pool.rows[:] = -1.0
    expected = {
        "y": [1.0, 2.0],
        "dy": [3.0, 4.0],
        "ddy": [5.0, 6.0],
        "slice": [6.0],
        "rows view": [[1.0], [3.0], [5.0]],
    }
    if keep == "state":
        assert kept.t == 0.0 and kept.y.tolist() == [1.0, 2.0]
    else:
        assert kept.tolist() == expected[keep]


def test_a_state_whose_array_was_replaced_is_not_reused() -> None:
    pool = StatePool(1)
    state = pool.take(0.0, 0.0)
    pool.take(1.0, 0.0)
    replaced = np.array([7.0])
    state.y = replaced
    del state
    again = pool.take(2.0, 0.0)
    pool.rows[:] = 0.0
    assert again.y is not replaced and replaced.tolist() == [7.0]


@pytest.mark.parametrize("name", NAMES)
def test_held_states_keep_their_values_and_match_a_run_that_holds_all(name: str) -> None:
    held_all = _running(name)
    every = [held_all.step(DT) for _ in range(60)]
    reused = _running(name)
    kept = {}
    for k in range(60):
        state = reused.step(DT)
        if k % 7 == 0:
            kept[k] = (state, _snapshot(state))
    for k, (state, snap) in kept.items():
        assert _snapshot(state) == snap
        assert snap == _snapshot(every[k])  # bit for bit the same steps
    assert _snapshot(reused.state) == _snapshot(every[-1])


@settings(max_examples=25, deadline=None)
@given(st.lists(st.sampled_from(["drop", "state", "y", "dy", "slice"]), min_size=1, max_size=40))
def test_whatever_is_kept_of_a_state_never_changes(actions: list[str]) -> None:
    v = _running("dmp")
    kept = []
    for action in actions:
        state = v.step(DT)
        part = {"state": state, "y": state.y, "dy": state.dy, "slice": state.ddy[:2]}.get(action)
        if part is not None:
            kept.append((part, copy.deepcopy(part)))
        del state, part
    for part, snap in kept:
        if isinstance(part, variants.State):
            assert _snapshot(part) == _snapshot(snap)
        else:
            assert part.tolist() == snap.tolist()


@pytest.mark.parametrize("name", ["dmp", "vmp", "dmp_pp"])
def test_a_copied_variant_steps_as_the_original(name: str) -> None:
    v = _running(name)
    for _ in range(5):
        v.step(DT)
    clones = [copy.deepcopy(v), pickle.loads(pickle.dumps(v))]
    ours = [_snapshot(v.step(DT)) for _ in range(5)]
    for clone in clones:
        assert [_snapshot(clone.step(DT)) for _ in range(5)] == ours


def test_the_shared_empty_changes_cannot_be_changed() -> None:
    assert not NO_CHANGES
    with pytest.raises(AttributeError, match="NO_CHANGES"):
        NO_CHANGES.goal = np.zeros(2)  # type: ignore[misc]
    with pytest.raises(TypeError):
        NO_CHANGES.added["g"] = (np.zeros((1, 2)), None)  # type: ignore[index]


def test_without_trusted_reference_counts_every_step_gets_a_new_state(monkeypatch) -> None:
    from dmpbench.variants import state_pool

    made: list[int] = []
    real = state_pool._entry

    def counting(n: int):  # type: ignore[no-untyped-def]
        made.append(n)
        return real(n)

    monkeypatch.setattr(state_pool, "_entry", counting)
    for reuse, expected in ((True, 0), (False, 6)):
        monkeypatch.setattr(state_pool, "REUSE", reuse)
        pool = state_pool.StatePool(2)
        made.clear()
        for _ in range(6):
            pool.take(0.0, 0.0)  # dropped at once: reusable when counts are trusted
        assert len(made) == expected


def test_no_changes_copies_and_pickles_as_itself() -> None:
    import copy
    import pickle

    assert copy.copy(NO_CHANGES) is NO_CHANGES and copy.deepcopy(NO_CHANGES) is NO_CHANGES
    assert pickle.loads(pickle.dumps(NO_CHANGES)) is NO_CHANGES
    assert not hasattr(NO_CHANGES, "__dict__")  # slotted: no attribute can be added either
