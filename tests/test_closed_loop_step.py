"""Closed-loop steps: a measured state is checked, used where declared, else ignored."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import check_variant
from dmpbench.variants.checks.tasks import synthetic_demo
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants

DT = 0.01


def _run(v, held_from=None, held_for=0, offset=0.0):
    """Step ``v`` for 1.5 s, measuring its own state (off by ``offset`` on DoF 0 while held)."""
    demo = synthetic_demo(2)
    state = v.fit(demo).start(demo.y0, demo.goal, 1.0)
    out = [state]
    for k in range(150):
        y = state.y.copy()
        if held_from is not None and held_from <= k < held_from + held_for:
            y[0] -= offset
        state = v.step(DT, y)
        out.append(state)
    return out


def _open_loop(v):
    demo = synthetic_demo(2)
    state = v.fit(demo).start(demo.y0, demo.goal, 1.0)
    out = [state]
    for _ in range(150):
        state = v.step(DT)
        out.append(state)
    return out


def test_a_variant_without_the_capability_ignores_the_measurement():
    a = _open_loop(variants.create("dmp"))
    b = _run(variants.create("dmp"), held_from=20, held_for=40, offset=0.3)
    assert not variants.create("dmp").supports("measured_state")
    assert all(np.array_equal(x.y, y.y) and x.t == y.t for x, y in zip(a, b, strict=True))


def test_phase_stopping_with_no_tracking_error_is_the_open_loop_dmp():
    a = _open_loop(variants.create("dmp"))
    b = _run(variants.create("dmp", phase_stopping=1e5))
    assert all(np.array_equal(x.y, y.y) and x.s == y.s for x, y in zip(a, b, strict=True))


def test_phase_stopping_slows_the_phase_while_the_robot_is_held():
    v = variants.create("dmp", phase_stopping=1e5)
    assert v.supports("measured_state") and not variants.get("dmp").capabilities >= {
        "measured_state"
    }
    states = _run(v, held_from=20, held_for=40, offset=0.05)
    # a 5 cm error divides the rate by 1 + 1e5 * 0.0025 = 251: the phase nearly stops
    assert states[60].s - states[20].s < 0.05 * (states[60].t - states[20].t)
    assert states[60].t == pytest.approx(0.6)


@settings(max_examples=25, deadline=None)
@given(gain=st.floats(0.0, 1e6), err=st.floats(0.0, 0.1))
def test_phase_stopping_advances_the_phase_by_dt_over_one_plus_gain_error_squared(gain, err):
    demo = synthetic_demo(1)
    v = variants.create("dmp", phase_stopping=gain).fit(demo)
    state = v.start(demo.y0, demo.goal, 2.0)
    after = v.step(DT, state.y + err)
    expected = DT / (1.0 + gain * err**2) / 2.0 if gain > 0 else DT / 2.0
    assert after.s == pytest.approx(expected, rel=1e-12)
    assert after.t == DT


@pytest.mark.parametrize(
    "bad",
    [
        {"y_measured": [np.nan, 0.0]},
        {"y_measured": [0.0, 0.0, 0.0]},
        {"dy_measured": [0.0, 0.0]},
        {"y_measured": [0.0, 0.0], "dy_measured": [np.inf, 0.0]},
    ],
)
def test_bad_measurements_raise_value_error_naming_them(bad):
    demo = synthetic_demo(2)
    v = variants.create("dmp").fit(demo)
    v.start(demo.y0, demo.goal, 1.0)
    with pytest.raises(ValueError, match="measured"):
        v.step(DT, **bad)


@pytest.mark.parametrize("gain", [-1.0, float("nan")])
def test_a_negative_or_nan_phase_stopping_gain_is_refused(gain):
    with pytest.raises(ValueError, match="phase_stopping"):
        variants.create("dmp", phase_stopping=gain)


def test_dmp_pp_feeds_the_measurement_to_its_state_constraints():
    a = _run(variants.create("dmp_pp", adapt_to_state=True))
    b = _run(variants.create("dmp_pp", adapt_to_state=True), held_from=20, held_for=10, offset=0.1)
    assert variants.create("dmp_pp", adapt_to_state=True).supports("measured_state")
    assert not variants.create("dmp_pp").supports("measured_state")
    assert np.abs(a[25].y - b[25].y).max() > 1e-4  # the constraints followed the measurement


@pytest.mark.parametrize(
    ("name", "params"),
    [
        ("dmp", {"phase_stopping": 1e5}),
        ("dmp_pp", {"adapt_to_state": True}),
        ("dmp", {}),
    ],
)
def test_the_closed_loop_checks_pass_for_both_kinds(name, params):
    report = check_variant(name, params)
    assert report.passed, report.format()
    uses = variants.create(name, **params).supports("measured_state")
    assert report["closed_loop.used"].status == ("pass" if uses else "skip")
    assert report["closed_loop.ignored"].status == ("skip" if uses else "pass")
    assert report["validation.measured_state"].status == "pass"


@pytest.mark.parametrize(
    ("name", "params", "module"),
    [
        ("pydmps_dmp", {"phase_stopping": 1e5}, "pydmps"),
        ("mp_dmp", {"p_gain": 1.0}, "movement_primitives"),
        ("pydmps_dmp", {}, "pydmps"),
        ("mp_dmp", {}, "movement_primitives"),
    ],
)
def test_the_peer_adapters_pass_the_closed_loop_checks(name, params, module):
    pytest.importorskip(module)
    report = check_variant(name, params)
    assert report.passed, report.format()
    uses = bool(params)
    assert variants.create(name, **params).supports("measured_state") is uses
    assert report["closed_loop.used" if uses else "closed_loop.ignored"].status == "pass"
