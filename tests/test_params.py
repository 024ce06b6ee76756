"""Hyper-parameters round-trip: ``type(v)(**v.get_params())`` rebuilds every variant exactly."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest
from dmpbench.variants import PAPER_TOLERANCES, Tolerances, Variant
from dmpbench.variants.checks.suite import synthetic_demo, synthetic_pose_demo
from dmpbench.variants.kinematic_limits.variants import KinematicLimits
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dmpbench import variants

LIMITS = {
    "position": (-0.5, 1.8),
    "velocity": (-3.0, 3.0),
    "acceleration": (-40.0, 40.0),
    "slack": (0.02, 0.05, 0.2),
}

#: Non-default settings per variant, including nested objects (Tolerances, KinematicLimits).
NON_DEFAULT: dict[str, dict[str, Any]] = {
    "dmp": {"n_kernels": 20, "stiffness": 350.0, "damping": 30.0, "gating": "exponential"},
    "dmp_rot": {"kernel_width": 1.2},
    "dmp_bio_plus": {"kernels": "gaussian", "gating": "exponential"},
    "dmp_pp": {"tolerances": PAPER_TOLERANCES, "scaling": "classical", "n_search": 40},
    "vmp": {"continuity": False, "n_search": 30},
    "mpc_dmp_pp": {"limits": LIMITS, "reference_params": {"tolerances": "paper"}},
    "mpc_classical": {"limits": KinematicLimits.from_spec(LIMITS, 1), "horizon": 8},
    "dmp_pp_pose": {"orientation_params": {"stiffness": 250.0}, "n_kernels": 20},
    "dmp_pose": {"stiffness": 300.0},
}


def _demo(v: Variant):
    return synthetic_pose_demo() if "orientation" in v.capabilities else synthetic_demo(1)


def _run(v: Variant) -> list[np.ndarray]:
    """One execution with a goal change and (when claimed) via-points, every state stacked."""
    demo = _demo(v)
    v.fit(demo)
    y0, goal = demo.y0, demo.goal
    if "orientation" not in v.capabilities:
        y0, goal = y0 + 0.1, goal + 0.3
    states = [v.start(y0, goal, 1.0)]
    for k in range(60):
        if k == 10 and v.supports("online_goal"):
            v.set_goal(goal + (0.05 if goal.size == 1 else np.r_[0.05, 0, 0, 0, 0, 0, 0]))
        if k == 15 and v.supports("via_points"):
            v.set_via_points("p", 0.5 * (y0 + goal)[None, :])
        states.append(v.step(0.01))
    return [np.array([getattr(s, a) for s in states]) for a in ("t", "s", "y", "dy", "ddy")]


def _assert_identical(a: Variant, b: Variant) -> None:
    for x, y in zip(_run(a), _run(b), strict=True):
        np.testing.assert_array_equal(x, y)


def _jsonable(obj: Any) -> Any:
    """What a run's ``meta.json`` holds: JSON types, dataclasses as field dicts, inf as text."""
    from dmpbench.engine.serial import jsonable

    return json.loads(json.dumps(jsonable(obj)))


@pytest.mark.parametrize("name", variants.available())
def test_every_builtin_variant_rebuilds_from_its_params(name: str) -> None:
    cls = variants.get(name)
    for params in ({}, NON_DEFAULT.get(name, {})):
        v = cls(**params)
        rebuilt = cls(**v.get_params())
        assert rebuilt.get_params().keys() == v.get_params().keys()
        assert repr(rebuilt) == repr(v)
        _assert_identical(v, rebuilt)


@pytest.mark.parametrize("name", sorted(NON_DEFAULT))
def test_params_recorded_as_json_rebuild_the_variant(name: str) -> None:
    """The runner stores ``get_params()`` in meta.json; those values rebuild the cell."""
    cls = variants.get(name)
    v = cls(**NON_DEFAULT[name])
    _assert_identical(v, cls(**_jsonable(v.get_params())))


def test_get_params_reads_the_signature_and_names_what_is_missing() -> None:
    class Hidden(variants.DMPPlusPlus):
        name = "test_hidden"

        def __init__(self, ratio: float = 0.5) -> None:
            super().__init__()
            self._ratio = ratio

    with pytest.raises(TypeError, match=r"Hidden.*'ratio'.*self\.ratio"):
        Hidden().get_params()
    assert "Hidden(...)" == repr(Hidden())


def test_keyword_arguments_are_merged_into_the_params() -> None:
    v = variants.create("mpc_classical", limits=LIMITS, horizon=8, q_pos=0.5)
    params = v.get_params()
    assert params["horizon"] == 8 and params["q_pos"] == 0.5 and "mpc_settings" not in params
    p = variants.create("dmp_pp_pose", n_kernels=20).get_params()
    assert p == {"orientation_params": None, "n_kernels": 20}


def test_tolerances_and_limits_round_trip_through_dicts() -> None:
    assert Tolerances.from_dict(PAPER_TOLERANCES.to_dict()) == PAPER_TOLERANCES
    assert Tolerances.from_dict(json.loads(json.dumps(PAPER_TOLERANCES.to_dict()))) == (
        PAPER_TOLERANCES
    )
    lim = KinematicLimits.from_spec({"velocity": (-1.0, [0.5, 2.0]), "slack": (0, 0.1, 0)}, 2)
    for data in (lim.to_dict(), _jsonable(lim)):  # inf as float or as "inf"
        back = KinematicLimits.from_spec(data, 2)
        for k in ("lower", "upper", "slack"):
            np.testing.assert_array_equal(getattr(back, k), getattr(lim, k))
    with pytest.raises(ValueError, match="shape"):
        KinematicLimits.from_dict(lim.to_dict(), 3)
    with pytest.raises(ValueError, match="unknown Tolerances keys"):
        Tolerances.from_dict({**PAPER_TOLERANCES.to_dict(), "jerk": 1.0})


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    name=st.sampled_from(["dmp", "dmp_rot", "dmp_bio_plus", "dmp_pp", "vmp"]),
    n_kernels=st.integers(5, 30),
    width=st.floats(0.8, 2.0),
    stiffness=st.floats(50.0, 600.0),
    damping=st.one_of(st.none(), st.floats(5.0, 60.0)),
)
def test_random_hyper_parameters_round_trip(
    name: str, n_kernels: int, width: float, stiffness: float, damping: float | None
) -> None:
    params: dict[str, Any] = {"n_kernels": n_kernels, "kernel_width": width}
    if name != "vmp":
        params.update(stiffness=stiffness, damping=damping)
    v = variants.create(name, **params)
    got = v.get_params()
    for k, val in params.items():
        assert got[k] == val or (val is None and got[k] is None)
    rebuilt = type(v)(**got)
    assert rebuilt.get_params() == got
    _assert_identical(v, rebuilt)
    assert all(not isinstance(x, float) or math.isfinite(x) for x in got.values())


# --------------------------------------------------------------------------- #
# integer parameters
# --------------------------------------------------------------------------- #
def _integer_parameters(name: str) -> list[str]:
    import inspect

    cls = variants.get(name)
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    return [p.name for p in params if p.annotation in (int, "int")]


INTEGER_PARAMETERS = [(n, p) for n in variants.available() for p in _integer_parameters(n)] + [
    ("mpc_dmp_pp", p)
    for p in ("n_kernels", "horizon", "max_via", "max_iter")  # MPC settings
]
NOT_INTEGERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).filter(lambda x: not float(x).is_integer()),
    st.integers(2, 60).map(str),
    st.booleans(),
    st.just(None),
    st.just(25 + 0j),
)


def test_every_builtin_counts_its_kernels_with_an_integer_parameter() -> None:
    counts = ("n_kernels", "n_weights_per_dim", "n_bfs")
    checked = {n for n, p in INTEGER_PARAMETERS if p in counts}
    assert checked >= {"dmp", "dmp_rot", "dmp_bio_plus", "dmp_pp", "vmp", "mp_dmp", "pydmps_dmp"}
    assert "mpc_dmp_pp" in checked


@pytest.mark.parametrize(("name", "param"), INTEGER_PARAMETERS, ids=lambda x: str(x))
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(value=NOT_INTEGERS)
def test_integer_parameters_refuse_non_integers_naming_them(name: str, param: str, value) -> None:
    # Before: n_kernels=2.5 became 2 and "25" became 25, silently (True became 1).
    with pytest.raises(TypeError, match=rf"'{param}' must be an integer, got "):
        variants.create(name, **{param: value})


@pytest.mark.parametrize("value", [25, 25.0, np.int64(25)], ids=repr)
def test_integer_parameters_take_integral_numbers(value) -> None:
    for name in ("dmp", "dmp_pp", "vmp"):
        v = variants.create(name, n_kernels=value)
        assert v.n_kernels == 25 and type(v.get_params()["n_kernels"]) is int
    assert variants.create("mpc_dmp_pp", n_kernels=value).settings.n_kernels == 25


def test_the_integer_check_applies_to_plugin_variants_too() -> None:
    from dmpbench.variants import Changes, Demo, State

    class Counted(Variant):
        name = "test_counted"

        def __init__(self, count: int = 3, scale: float = 1.0) -> None:
            super().__init__()
            self.count, self.scale = count, scale

        def _fit(self, demo: Demo) -> None: ...
        def _start(self, y0, goal, duration) -> State: ...  # type: ignore[empty-body]
        def _step(self, dt: float, changes: Changes) -> State: ...  # type: ignore[empty-body]

    with pytest.raises(TypeError, match=r"Counted: parameter 'count' must be an integer"):
        Counted(count=2.5)
    with pytest.raises(TypeError, match=r"'count' must be an integer, got True"):
        Counted(True)
    assert Counted(4, scale=2).count == 4
