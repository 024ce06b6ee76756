"""The Variant interface: data types, validation and the deferred-change protocol."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import Demo, Trajectory, UnsupportedFeature
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants


def test_demo_computes_missing_derivatives_exactly_for_polynomials() -> None:
    t = np.linspace(0.0, 1.0, 201)
    demo = Demo(t, t**2)
    assert demo.y.shape == (201, 1)
    np.testing.assert_allclose(demo.dy[:, 0], 2 * t, atol=1e-10)
    np.testing.assert_allclose(demo.ddy[:, 0], 2.0, atol=1e-8)


def test_demo_forward_differences_have_trailing_zero() -> None:
    t = np.linspace(0.0, 1.0, 11)
    demo = Demo(t, 3 * t, derivative="forward")
    np.testing.assert_allclose(demo.dy[:-1, 0], 3.0)
    assert demo.dy[-1, 0] == 0.0


@pytest.mark.parametrize(
    ("t", "y", "message"),
    [
        ([0.0, 1.0, np.nan], [0.0, 1.0, 2.0], "Demo.t contains NaN"),
        ([0.0, 1.0, 2.0], [0.0, np.inf, 2.0], "Demo.y contains NaN"),
        ([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], "strictly increasing"),
        ([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], "strictly increasing"),
        ([0.0, 1.0, 2.0], [0.0, 1.0], "has 2 samples but Demo.t has 3"),
        ([[0.0, 1.0]], [0.0, 1.0], "Demo.t must have 1 dimension"),
        ([0.0], [0.0], "at least 2 samples"),
    ],
)
def test_demo_rejects_bad_input(t: list, y: list, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Demo(np.array(t), np.array(y))


def test_demo_rejects_derivative_shape_mismatch() -> None:
    with pytest.raises(ValueError, match=r"Demo\.dy must have the shape"):
        Demo([0.0, 1.0, 2.0], [0.0, 1.0, 2.0], dy=[[0.0, 1.0]] * 3)


def test_demo_arrays_are_read_only(demo_1d: Demo) -> None:
    with pytest.raises(ValueError):
        demo_1d.y[0, 0] = 1.0


@pytest.mark.parametrize("name", ["t", "y", "dy", "ddy"])
@pytest.mark.parametrize("copy", ["none", "pickle", "deepcopy"])
def test_demo_arrays_cannot_be_made_writeable_again(demo_1d: Demo, name: str, copy: str) -> None:
    import copy as copy_module
    import pickle

    demo = {
        "none": lambda d: d,
        "pickle": lambda d: pickle.loads(pickle.dumps(d)),
        "deepcopy": copy_module.deepcopy,
    }[copy](demo_1d)
    arr = getattr(demo, name)
    # Before: the arrays owned their memory (or viewed a writeable array), so either of
    # these re-enabled writing into the demo every variant of a process shares.
    with pytest.raises(ValueError, match="WRITEABLE"):
        arr.setflags(write=True)
    with pytest.raises(ValueError, match=r"WRITEABLE|read-only"):
        base = arr.base
        base.setflags(write=True)
    np.testing.assert_array_equal(arr, getattr(demo_1d, name))


@pytest.mark.parametrize("where", ["demo", "y0", "goal", "via-points"])
def test_complex_inputs_are_errors_not_warnings(demo_vp: Demo, where: str) -> None:
    import warnings

    # Before: numpy cast them to float with a ComplexWarning, dropping the imaginary part.
    z = np.array([0.0, 0.0]) + 1e-3j
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="must be real, got complex"):
            if where == "demo":
                Demo(demo_vp.t, demo_vp.y + 1e-3j)
            v = variants.create("dmp_pp").fit(demo_vp)
            v.start(z if where == "y0" else [0.0, 0.0], z if where == "goal" else [0.9, 0.0], 6.0)
            v.set_via_points("p", z[None, :] + 0.3)


def test_a_variant_cannot_change_the_arrays_it_is_started_with(demo_vp: Demo) -> None:
    from dmpbench.variants import Changes, State, Variant

    class Scribbler(Variant):
        name = "test_scribbler"
        capabilities = frozenset({"online_goal"})

        def _fit(self, demo: Demo) -> None: ...

        def _start(self, y0, goal, duration) -> State:
            y0 += 1.0
            goal += 1.0
            return State(0.0, 0.0, y0, y0 * 0, y0 * 0)

        def _step(self, dt: float, changes: Changes) -> State:
            if changes.goal is not None:
                changes.goal += 1.0
            return self.state

    y0, goal, other = np.zeros(2), np.ones(2), np.full(2, 2.0)
    v = Scribbler().fit(demo_vp)
    v.start(y0, goal, 1.0)
    v.set_goal(other)
    v.step(0.01)
    assert (y0.tolist(), goal.tolist(), other.tolist()) == ([0, 0], [1, 1], [2, 2])


def test_registry_lists_and_creates_builtin_variants() -> None:
    names = variants.available()
    assert {"dmp", "dmp_pp"} <= set(names)
    v = variants.create("dmp_pp", n_kernels=30)
    assert v.name == "dmp_pp" and v.label == "DMP++" and v.n_kernels == 30
    assert v.get_params()["n_kernels"] == 30


def test_unknown_variant_name_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match=r"unknown variant 'nope'; available: .*dmp_pp"):
        variants.create("nope")


@pytest.mark.parametrize("name", ["dmp", "dmp_pp"])
def test_execution_input_validation(name: str, demo_1d: Demo) -> None:
    v = variants.create(name).fit(demo_1d)
    with pytest.raises(ValueError, match="y0 contains NaN"):
        v.start([np.nan], [0.1], 1.0)
    with pytest.raises(ValueError, match=r"goal must have shape \(1,\)"):
        v.start([0.0], [0.1, 0.2], 1.0)
    with pytest.raises(ValueError, match="duration must be finite and > 0"):
        v.start([0.0], [0.1], 0.0)
    with pytest.raises(ValueError, match="duration must be finite and > 0"):
        v.start([0.0], [0.1], -2.0)
    v.start([0.0], [0.1], 1.0)
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        v.step(0.0)
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        v.step(float("nan"))
    with pytest.raises(ValueError, match="goal contains NaN"):
        v.set_goal([np.nan])


def test_step_before_start_and_fit_are_clear_errors(demo_1d: Demo) -> None:
    v = variants.create("dmp_pp")
    with pytest.raises(RuntimeError, match="call fit"):
        v.start([0.0], [1.0], 1.0)
    v.fit(demo_1d)
    with pytest.raises(RuntimeError, match="call start"):
        v.step(0.01)
    with pytest.raises(TypeError, match="expects a Demo"):
        v.fit(np.zeros((3, 1)))  # type: ignore[arg-type]


def test_via_points_validation(demo_vp: Demo) -> None:
    v = variants.create("dmp_pp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    with pytest.raises(ValueError, match=r"must have shape \(L, 2\), got \(2, 3\)"):
        v.set_via_points("box", np.zeros((2, 3)))
    with pytest.raises(ValueError, match="contains NaN"):
        v.set_via_points("box", [[np.nan, 0.0]])
    with pytest.raises(ValueError, match="2 phases for 1 via-points"):
        v.set_via_points("box", [[0.5, 0.5]], phases=[0.2, 0.3])
    with pytest.raises(ValueError, match="within \\[0, 1\\]"):
        v.set_via_points("box", [[0.5, 0.5]], phases=[1.5])
    with pytest.raises(KeyError, match="no via-point group named 'ghost'"):
        v.clear_via_points("ghost")


def test_unsupported_features_raise_with_names(demo_1d: Demo) -> None:
    v = variants.create("dmp").fit(demo_1d)
    v.start([0.0], [0.2], 1.0)
    with pytest.raises(UnsupportedFeature, match="variant 'dmp' does not support 'via_points'"):
        v.set_via_points("a", [[0.1]])
    with pytest.raises(UnsupportedFeature, match="'reverse'"):
        v.reverse()
    assert isinstance(UnsupportedFeature("x", "y"), NotImplementedError)


def test_changes_between_steps_are_order_independent(demo_vp: Demo) -> None:
    """set_goal and set_via_points given in either order give the same step."""
    results = []
    for order in (0, 1):
        v = variants.create("dmp_pp").fit(demo_vp)
        v.start([0.0, 0.0], [0.9, 0.0], 6.0)
        for _ in range(100):
            v.step(0.004)
        calls = [
            lambda v=v: v.set_goal([1.15, 0.1]),
            lambda v=v: v.set_via_points("target", [[1.15, 0.34], [1.15, 0.22]]),
        ]
        for c in calls[:: 1 if order == 0 else -1]:
            c()
        for _ in range(50):
            v.step(0.004)
        results.append(v.weights)
    np.testing.assert_array_equal(results[0], results[1])


def test_empty_via_point_array_removes_the_group(demo_vp: Demo) -> None:
    v = variants.create("dmp_pp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    v.set_via_points("obstacle", [[0.4, 0.4]])
    v.step(0.004)
    assert v.via_point_groups == ("obstacle",)
    v.set_via_points("obstacle", np.empty((0, 2)))
    v.step(0.004)
    assert v.via_point_groups == ()


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.001, 1.0), min_size=2, max_size=20))
def test_trajectory_from_states_keeps_order(dts: list[float]) -> None:
    t = np.cumsum([0.0, *dts])
    states = [
        variants.State(float(x), float(x), np.array([x]), np.zeros(1), np.zeros(1)) for x in t
    ]
    traj = Trajectory.from_states(states)
    np.testing.assert_array_equal(traj.t, t)
    assert traj.y.shape == (len(t), 1) and len(traj) == len(t)
