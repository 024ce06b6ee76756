"""The compiled variants' regular step: one pooled call, the same numbers, every check kept."""

from __future__ import annotations

import copy
import pickle

import numba
import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.classical.dmp import ForcingTermDMP
from dmpbench.variants.compiled.entry_points import NativeCall
from dmpbench.variants.compiled.forcing_step import forcing_step
from dmpbench.variants.compiled.layout import rows_view
from dmpbench.variants.compiled.vmp_step import vmp_cycle, vmp_solve
from dmpbench.variants.state_pool import AddressedPooledStep, PooledStep
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants

DT = 0.002
NAMES = ["dmp", "dmp_rot", "dmp_bio_plus", "vmp"]


@numba.njit(cache=False)
def _compiled_view(buffer: np.ndarray, start: int, rows: int, cols: int) -> np.ndarray:
    return rows_view(buffer, start, rows, cols)


def _running(name: str, **kw: float) -> variants.Variant:
    demo = demos.load("comp_scalings")
    v = variants.create(name, n_kernels=30, **kw).fit(demo)
    v.start(demo.y0, demo.goal + np.array([-0.2, 0.3, 0.0]), 2.0)
    if v.supports("via_points"):
        v.set_via_points("obstacle", demo.y[[300, 400]])
    return v


def _values(state: variants.State) -> tuple[float, float, list, list, list]:
    return state.t, state.s, state.y.tolist(), state.dy.tolist(), state.ddy.tolist()


def _through_hooks(v: variants.Variant) -> None:
    """Every step of ``v`` through ``_step`` (the path of a variant without a regular step)."""
    v._regular = None


@pytest.mark.parametrize("name", NAMES)
def test_the_regular_step_is_one_pooled_call_that_bypasses_the_hook(name: str) -> None:
    v = _running(name)
    v.step(DT)  # applies the pending via-points (vmp) through the checked path
    assert isinstance(v._regular, PooledStep) and v._regular.limit == v.max_step

    def refused(*args: object) -> None:
        raise AssertionError("the regular step called _step")

    v._step = refused  # type: ignore[method-assign]
    state = v.step(DT)
    assert v.state is state and state.t == pytest.approx(2 * DT, rel=1e-15)


@pytest.mark.parametrize("name", NAMES)
def test_regular_steps_give_the_numbers_of_the_hook_bit_for_bit(name: str) -> None:
    fast, hooked = _running(name), _running(name)
    _through_hooks(hooked)
    for k in range(400):
        dt = 0.013 if k % 37 == 0 else DT  # sub-stepped steps too
        if k == 150:
            for v in (fast, hooked):
                v.set_goal(v.goal + 0.05)
        assert _values(fast.step(dt)) == _values(hooked.step(dt))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dt", [float("nan"), -DT, 0.0, 1e9, 0, np.array([DT, DT])])
def test_a_bad_dt_takes_the_checked_path(name: str, dt: object) -> None:
    v = _running(name)
    v.step(DT)
    before = _values(v.state)
    with pytest.raises((ValueError, TypeError), match="dt"):
        v.step(dt)  # type: ignore[arg-type]
    assert _values(v.state) == before


def test_phase_stopping_leaves_the_regular_step_for_the_rest_of_the_execution() -> None:
    v, hooked = _running("dmp", phase_stopping=50.0), _running("dmp", phase_stopping=50.0)
    _through_hooks(hooked)
    assert isinstance(v, ForcingTermDMP) and v._regular is not None
    for k in range(60):
        if 10 <= k < 20:  # a robot held back: the clock slows
            states = [w.step(DT, y_measured=w.state.y + 0.01) for w in (v, hooked)]
        else:
            states = [w.step(DT) for w in (v, hooked)]
        assert _values(states[0]) == _values(states[1])
    assert v._regular is None
    assert v.step(DT).t == pytest.approx(61 * DT, rel=1e-14)  # the execution's own time


def test_a_measurement_equal_to_the_command_keeps_the_regular_step() -> None:
    v = _running("dmp", phase_stopping=50.0)
    v.step(DT, y_measured=v.state.y)
    assert v._regular is not None


def test_a_native_call_pickles_by_name_and_copies_as_itself() -> None:
    _running("dmp")  # loads and resolves the machine code
    native = NativeCall(forcing_step)
    native.resolve()
    assert copy.deepcopy(native) is native
    again = pickle.loads(pickle.dumps(native))
    assert again.function is forcing_step and again.call is native.call


def test_the_per_step_entry_points_keep_the_gil_and_the_others_release_it() -> None:
    assert forcing_step.targetoptions["nogil"] is False
    assert vmp_cycle.targetoptions["nogil"] is False
    assert vmp_solve.targetoptions["nogil"] is True


def test_every_variant_class_steps_through_its_own_copy_of_the_shared_step() -> None:
    import inspect

    from dmpbench.variants.interface import Variant

    shared = Variant.__dict__["step"]
    classes = [type(_running(name)) for name in NAMES]
    codes = {id(cls.step.__code__) for cls in classes}
    assert len(codes) == len(classes) and id(shared.__code__) not in codes
    for cls in classes:
        own = cls.__dict__["step"]
        assert own is not shared and own.__wrapped__ is shared
        assert own.__code__ == shared.__code__  # equal code, its own object
        assert (own.__doc__, own.__name__, own.__qualname__, own.__module__) == (
            shared.__doc__,
            shared.__name__,
            shared.__qualname__,
            shared.__module__,
        )
        assert inspect.signature(own) == inspect.signature(shared)
        assert own.__defaults__ == shared.__defaults__ and own.__globals__ is shared.__globals__


def test_a_class_that_defines_step_keeps_it_and_its_subclasses_inherit_it() -> None:
    from dmpbench.variants.interface import State, Variant

    class Own(Variant):
        def step(self, dt, y_measured=None, dy_measured=None) -> State:  # type: ignore[override]
            return super().step(dt, y_measured, dy_measured)

    class Child(Own):
        pass

    assert Child.step is Own.__dict__["step"] and "step" not in Child.__dict__


def test_the_copied_step_raises_the_shared_steps_errors() -> None:
    v = _running("dmp")
    with pytest.raises(RuntimeError, match="start"):
        type(v)().step(DT)  # not started
    with pytest.raises(ValueError, match="exceeds the longest step"):
        v.step(1e9)


def test_a_copy_of_a_non_function_is_refused() -> None:
    from dmpbench.variants.state_pool import per_class_copy

    with pytest.raises(TypeError, match="Python function"):
        per_class_copy(len)


def _kept_views(v: variants.Variant) -> list[np.ndarray]:
    """The views of the packed vector a running variant keeps between steps: VMP's state,
    rows and phase state (the classical rows, ``_z``, are made from ``_e`` on each use)."""
    return [v._x, v._w, v._phase.x] if v.name == "vmp" else []


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("duplicate", [copy.deepcopy, lambda v: pickle.loads(pickle.dumps(v))])
def test_a_copied_execution_steps_on_its_own_packed_vector(name: str, duplicate) -> None:
    v = _running(name)
    v.step(DT)
    twin = duplicate(v)
    assert twin._e is not v._e and not np.shares_memory(twin._e, v._e)
    # the copy's regular step is its own and advances the copy's vector
    assert twin._steps is not v._steps and twin._regular is twin._steps
    steps = twin._steps
    if isinstance(steps, AddressedPooledStep):  # VMP's step takes the vector's address
        assert steps.vector is twin._e and steps.a == twin._e.ctypes.data
    else:
        assert steps.a is twin._e
    for view in _kept_views(twin):  # and what the shell writes through is a view of it
        assert np.shares_memory(view, twin._e) and not np.shares_memory(view, v._e)
    for k in range(60):
        if k == 20:
            for w in (v, twin):
                w.set_goal(w.goal + 0.05)
        assert _values(twin.step(DT)) == _values(v.step(DT))


@settings(max_examples=40, deadline=None)
@given(
    size=st.integers(1, 40),
    start=st.integers(0, 10),
    rows=st.integers(1, 5),
    cols=st.integers(1, 5),
)
def test_a_compiled_rows_view_is_the_reshaped_slice(size: int, start: int, rows: int, cols: int):
    buffer = np.arange(float(start + rows * cols + size))
    expected = rows_view(buffer, start, rows, cols)
    view = _compiled_view(buffer, start, rows, cols)
    assert view.flags.c_contiguous and np.shares_memory(view, buffer)
    assert view.tolist() == expected.tolist()
    view[rows - 1, cols - 1] = -1.0  # writes reach the buffer
    assert buffer[start + rows * cols - 1] == -1.0
