"""VMP's cycle keeps the bits of the quintic's re-solve at every step (docs/method.md §6).

The cycle leaves the quintic's ``(q, q', q'')`` at the phase it ended on in the scratch
rows ``left`` of ``w``, computed as :func:`quintic_eval` computes them, and the next
re-solve starts from them instead of evaluating them again; its kernel rows are
``gaussian_rows``', bit for bit; a copied VMP steps its own packed vector.
"""

from __future__ import annotations

import copy
import pickle
from collections.abc import Callable

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.compiled.basis import gaussian_rows
from dmpbench.variants.compiled.vmp_step import (
    NOWHERE,
    ROWS,
    STATE,
    kernel_rows,
    quintic_eval,
    recurrence_ratio,
)
from dmpbench.variants.core.kernels import GaussianBasis
from dmpbench.variants.vmp.primitive import VMP
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants

DT = 0.004
STEPS = 1600  # 6.4 s: past the end of the 6 s motion
VP = demos.load("vp")


def _x(basis: GaussianBasis) -> np.ndarray:
    """A VMP state vector ``x`` holding ``basis``'s parameters (no via-point list)."""
    centers, h, eps, trunc = basis.params
    N = centers.shape[0]
    x = np.zeros(STATE.centers + N)
    x[STATE.h], x[STATE.eps], x[STATE.trunc] = h, eps, trunc
    x[STATE.ratio] = recurrence_ratio(centers, float(h))
    x[STATE.s_min], x[STATE.s_max], x[STATE.n] = basis.s_min, basis.s_max, N
    x[STATE.centers :] = centers
    return x


@settings(max_examples=60, deadline=None)
@given(
    n_kernels=st.sampled_from([2, 5, 25, 30]),
    truncate=st.sampled_from([None, 1e-8]),
    s=st.floats(-3.0, 4.0, allow_nan=False),
)
def test_kernel_rows_are_gaussian_rows_bit_for_bit(
    n_kernels: int, truncate: float | None, s: float
) -> None:
    basis = GaussianBasis(n_kernels, 1.5, truncate=truncate)
    x = _x(basis)
    centers, h, eps, trunc = basis.params
    expected, rows = np.full((3, n_kernels), np.nan), np.full((3, n_kernels), np.nan)
    gaussian_rows(s, centers, h, eps, trunc, basis.s_min, basis.s_max, 2, expected)
    kernel_rows(x, s, rows)
    np.testing.assert_array_equal(rows, expected)


def _run(events: dict[int, tuple[str, object]], evaluate: bool, **options: object) -> np.ndarray:
    """States ``(y, dy, ddy)`` of a VMP run on the ``vp`` demo.

    ``evaluate`` marks the cycle's left-end values as stale before every step, so that
    each re-solve evaluates the quintic at its left end itself (the cycle before).
    """
    v = variants.create("vmp", **options).fit(VP)
    v.start(VP.y0, VP.goal, 6.0)
    out = []
    for k in range(STEPS):
        event = events.get(k)
        if event is not None:
            kind, value = event
            if kind == "goal":
                v.set_goal(value)
            else:
                v.set_via_points(kind, value)
        if evaluate:
            v._x[STATE.left_at] = NOWHERE
        try:
            state = v.step(DT)
        except ZeroDivisionError:  # continuity=False, two list entries at one phase (§6)
            out.append(np.full(3 * VP.y.shape[1], np.nan))
            break
        out.append(np.concatenate([state.y, state.dy, state.ddy]))
    return np.array(out)


@st.composite
def _events(draw: st.DrawFn) -> dict[int, tuple[str, object]]:
    """Two via-point groups set at random steps, and a goal moved once."""
    events: dict[int, tuple[str, object]] = {}
    for name in ("obstacle", "target"):
        k = draw(st.integers(1, 1200))
        rows = draw(st.lists(st.integers(20, VP.y.shape[0] - 20), min_size=1, max_size=3))
        events[k] = (name, VP.y[sorted(set(rows))] + draw(st.floats(-0.05, 0.05)))
    offset = np.array([draw(st.floats(-0.2, 0.2)) for _ in range(VP.y.shape[1])])
    events.setdefault(draw(st.integers(1, 1400)), ("goal", VP.goal + offset))
    return events


@settings(max_examples=25, deadline=None)
@given(events=_events(), continuity=st.booleans())
def test_the_cycle_s_left_end_is_the_evaluated_one_bit_for_bit(
    events: dict[int, tuple[str, object]], continuity: bool
) -> None:
    """Via-points passed and a goal moved: the same states as re-evaluating the left end
    (and the same step failing, for a segment of zero length without continuity)."""
    np.testing.assert_array_equal(
        _run(events, evaluate=False, continuity=continuity),
        _run(events, evaluate=True, continuity=continuity),
    )


def test_the_cycle_leaves_the_quintic_at_its_phase_in_the_left_rows() -> None:
    v = variants.create("vmp").fit(VP)
    v.start(VP.y0, VP.goal, 6.0)
    v.set_via_points("p", VP.y[[120]])
    for _ in range(300):
        v.step(DT)
    x, w = v._x, v._w
    assert x[STATE.left_at] == v._phase.s
    q = np.empty((3, w.shape[1]))
    quintic_eval(x[STATE.s1], x[STATE.gap], w[ROWS.b : ROWS.b + 6], v._phase.s, q)
    np.testing.assert_array_equal(w[ROWS.left : ROWS.left + 3], q)
    v.set_goal(VP.goal + 0.1)  # a new packed vector at the next step, its left end evaluated
    v.step(DT)
    assert v._x[STATE.left_at] == v._phase.s


@pytest.mark.parametrize(
    "duplicate", [copy.deepcopy, lambda v: pickle.loads(pickle.dumps(v))], ids=["copy", "pickle"]
)
def test_a_copy_steps_its_own_packed_vector(duplicate: Callable[[VMP], VMP]) -> None:
    v = variants.create("vmp").fit(VP)
    v.start(VP.y0, VP.goal, 6.0)
    v.set_via_points("p", VP.y[[70]])
    for _ in range(50):
        v.step(DT)
    e_before = v._e.copy()
    w = duplicate(v)
    assert isinstance(w, VMP) and not np.shares_memory(w._e, v._e)
    ys = [w.step(DT).y.copy() for _ in range(300)]
    np.testing.assert_array_equal(v._e, e_before)  # the original is untouched
    np.testing.assert_array_equal(ys, [v.step(DT).y.copy() for _ in range(300)])


@pytest.mark.parametrize(
    "duplicate", [copy.deepcopy, lambda v: pickle.loads(pickle.dumps(v))], ids=["copy", "pickle"]
)
def test_the_regular_step_s_address_is_always_its_own_vector_s(
    duplicate: Callable[[object], object],
) -> None:
    """The address the compiled step takes is the data of the vector the pool holds:
    after a re-pack, and for a copy of the pool alone (never the original's memory)."""
    v = variants.create("vmp").fit(VP)
    v.start(VP.y0, VP.goal, 6.0)
    steps = v._steps
    assert steps is not None and steps.vector is v._e and steps.a == v._e.ctypes.data
    v.set_via_points("p", VP.y[[70]])
    v.step(DT)  # the list is re-packed into a new vector
    assert steps.vector is v._e and steps.a == v._e.ctypes.data
    twin = duplicate(steps)
    assert not np.shares_memory(twin.vector, steps.vector)
    assert twin.a == twin.vector.ctypes.data


def test_states_held_by_the_caller_are_never_written_again() -> None:
    """A loop that keeps every state gets a new one per step, written through its address."""
    v = variants.create("vmp").fit(VP)
    v.start(VP.y0, VP.goal, 6.0)
    kept = [v.step(DT) for _ in range(20)]
    copies = [s.y.copy() for s in kept]
    for _ in range(20):
        v.step(DT)
    np.testing.assert_array_equal([s.y for s in kept], copies)
    assert len({id(s.y) for s in kept}) == len(kept)


def test_a_vector_the_step_cannot_write_or_size_is_refused() -> None:
    """The address is taken only of a writeable vector whose length its header describes."""
    v = variants.create("vmp").fit(VP)
    v.start(VP.y0, VP.goal, 6.0)
    steps = v._steps
    assert steps is not None
    frozen = v._e.copy()
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="writeable"):
        steps.hold(frozen)
    with pytest.raises(ValueError, match="entries, its header"):
        steps.hold(np.concatenate([v._e, [0.0]]))
    assert steps.vector is v._e and steps.a == v._e.ctypes.data  # unchanged by the refusals
