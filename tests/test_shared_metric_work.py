"""The metrics of one cell share their common views, computed once, without changing a value."""

from __future__ import annotations

import contextlib
import math

import dmpbench.metrics  # noqa: F401  (registers the built-in metrics)
import numpy as np
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.metrics import memo, registry
from dmpbench.metrics.alignment import resample_normalized, resample_normalized_many
from dmpbench.metrics.builtin import cell_view
from dmpbench.scenarios import scenario as sc
from hypothesis import given, settings
from hypothesis import strategies as st

#: Cells of different kinds: events and via-points, a 1-D case, a pose, a plant.
CELLS = [
    ("dynamic_via_points", "dmp_pp"),
    ("dynamic_via_points", "vmp"),
    ("mirroring", "dmp"),
    ("displaced_target_b", "dmp_bio_plus"),
    ("pose_box_displaced", "dmp_pp_pose"),
    ("perturbation_push_comp_scalings_moving_closed", "dmp_pp"),
]


def _same(a: list, b: list) -> bool:
    """Rows equal bit for bit (NaN equal to NaN)."""
    if len(a) != len(b):
        return False
    for (ma, va, na), (mb, vb, nb) in zip(a, b, strict=True):
        if ma != mb or na != nb:
            return False
        if isinstance(va, float) and isinstance(vb, float):
            if not (va == vb or (math.isnan(va) and math.isnan(vb))):
                return False
        elif va != vb:
            return False
    return True


@pytest.mark.parametrize(("scenario", "variant"), CELLS)
def test_shared_views_give_the_values_computed_one_metric_at_a_time(
    scenario: str, variant: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    cell = run_cell(sc.get(scenario), variant)
    assert cell.status == "ok", cell.note
    shared = registry.evaluate(cell)
    monkeypatch.setattr(registry, "evaluating", lambda _cell: contextlib.nullcontext())
    alone = registry.evaluate(cell)
    assert _same(shared, alone)


def test_shared_views_are_read_only_and_only_inside_the_evaluation() -> None:
    cell = run_cell(sc.get("mirroring"), "dmp")
    with memo.evaluating(cell):
        run = cell_view.cell_run(cell)
        assert cell_view.cell_run(cell) is run
        with pytest.raises(ValueError, match="read-only"):
            run.v[0, 0] = 1.0
        a = cell_view.aligned(cell, 300)
        assert cell_view.aligned(cell, 300) is a
        assert cell_view.aligned(cell, 500) is not a
        with pytest.raises(ValueError, match="read-only"):
            a.yd[:] = 0.0
        for name, field in vars(run).items():  # views of other arrays included
            if isinstance(field, np.ndarray) and field.size:
                with pytest.raises(ValueError, match="read-only"):
                    field.flat[0] = 0.0
                assert name
    assert cell_view.cell_run(cell) is not run  # no scope: computed afresh
    other = run_cell(sc.get("mirroring"), "dmp_pp")
    with memo.evaluating(cell):
        first = cell_view.cell_run(other)
        assert cell_view.cell_run(other) is not first  # another cell than the scope's


def test_a_raising_call_is_not_remembered() -> None:
    calls: list[int] = []

    @memo.memoized
    def fragile(cell: object) -> float:
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError("first call fails")
        return 2.0

    cell = object()
    with memo.evaluating(cell):
        with pytest.raises(RuntimeError):
            fragile(cell)
        assert fragile(cell) == 2.0
        assert fragile(cell) == 2.0
    assert len(calls) == 2


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(3, 60),
    dof=st.integers(1, 3),
    q=st.integers(2, 40),
    repeat=st.booleans(),
    seed=st.integers(0, 2**16),
)
def test_resampling_several_signals_equals_resampling_each(
    n: int, dof: int, q: int, repeat: bool, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.01, 0.1, n))
    if repeat:
        t[n // 2] = t[n // 2 - 1]  # a repeated stamp, dropped by both
    duration = float(t[-1] - t[0])
    signals = [(rng.normal(size=(n, dof)), k) for k in (0, 1, 2)]
    many = resample_normalized_many(t, signals, duration, q)
    for (x, order), got in zip(signals, many, strict=True):
        want = resample_normalized(t, x, duration, q, order=order)
        assert np.array_equal(got, want)


def test_resampling_several_signals_names_bad_input() -> None:
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ValueError, match="order must be >= 0"):
        resample_normalized_many(t, [(t, 0), (t, -1)], 1.0)
    with pytest.raises(ValueError, match="before t0"):
        resample_normalized_many(t, [(t, 0)], 2.0)
    with pytest.raises(ValueError, match="samples but t has"):
        resample_normalized_many(t, [(t[:5], 0)], 1.0)
