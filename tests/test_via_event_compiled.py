"""The compiled via-point event path of DMP++ computes what its Python form computes, bit for bit.

The Python form is the backward search on a ``GMPPath`` (``search_phases``), the placement
rule on copies of ``W`` and ``P`` (``_placeable``) and the group's batch by ``rls_update``
(docs/method.md §5.10); the compiled one is ``variants/compiled/via_event.py``.
"""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest
from dmpbench.scenarios import demos
from dmpbench.variants.compiled.dmp_pp_cycle import CFG, KERN
from dmpbench.variants.compiled.late_goal import task_norm
from dmpbench.variants.compiled.via_event import UNDECIDED, _peak_after, add_searched_group
from dmpbench.variants.compiled.via_search import search_backward
from dmpbench.variants.core.phase_search import GMPPath, search_phases
from dmpbench.variants.core.rls import rls_update
from dmpbench.variants.dmp_pp.via_groups import ViaPointGroup, ViaPointsLeftOut
from hypothesis import given, settings
from hypothesis import strategies as st

from dmpbench import variants

DT = 0.002


def _running(scaling: str = "none", steps: int = 200):
    demo = demos.load("comp_scalings")
    v = variants.create("dmp_pp", n_kernels=30, scaling=scaling).fit(demo)
    v.start(demo.y0, demo.goal + np.array([-0.3, 0.4, 0.1]) * (scaling != "none"), 10.0)
    v.set_via_points("obstacle", demo.y[[300, 400, 500]])
    for _ in range(steps):
        v.step(DT)
    return v, demo


def _python_add(v, name: str, points: np.ndarray) -> None:
    """The group added as the Python form does it (search, placement rule, one batch)."""
    zw = v._to_weight_space(points)
    path = GMPPath(v.basis_, v.W, metric=v._scaling_T())
    phases = search_phases(path, zw, v._phase.s, v.n_search, backward=True)
    index = v._placeable(phases, zw)
    phases, zw = phases[index], zw[index]
    H = v.basis_.values(phases).T.copy()
    r = np.full(index.size, v.tol.via)
    if r.size:
        rls_update(v.W, v.P, H, zw, r)
    v._groups[name] = ViaPointGroup(phases.copy(), H, zw, r, index)


#: Running executions to search on, one per spatial scaling.
_SETUPS = {scaling: _running(scaling) for scaling in ("none", "rot", "classical")}


@pytest.mark.parametrize("scaling", ["none", "rot", "classical"])
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), spread=st.sampled_from([0.01, 0.1, 0.5]))
def test_the_search_finds_the_python_search_phases(scaling: str, seed: int, spread: float) -> None:
    v, demo = _SETUPS[scaling]
    rng = np.random.default_rng(seed)
    points = demo.y[[300, 400, 500, 700]] + rng.normal(0.0, spread, (4, 3))
    zw = v._to_weight_space(points)
    s = v._phase.s
    want = search_phases(GMPPath(v.basis_, v.W, metric=v._scaling_T()), zw, s, 60, backward=True)
    N, n = v.W.shape
    got = np.empty(4)
    T, Y = np.empty((N, 60)), np.empty((2 * n + 1, 60))
    rows = np.empty((4, N))
    search_backward(
        v.W, v._kern[KERN.centers], v._cfg, v._KsT, zw, min(max(s, 0.0), 1.0), True, T, Y, got, rows
    )
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(rows, v.basis_.values(got))  # the regressors of the phases


@pytest.mark.parametrize("scaling", ["none", "rot"])
def test_an_event_leaves_the_weights_points_and_warnings_of_the_python_form(scaling: str) -> None:
    """Groups moved by small and large offsets: some points left out, some groups refused."""
    v, demo = _running(scaling, steps=1)
    base = demo.y[[300, 400, 500]]
    rng = np.random.default_rng(3)
    outcomes = set()
    for k in range(150):
        points = base + rng.normal(0.0, 0.05 if k % 3 else 0.5, base.shape)
        compiled, python = copy.deepcopy(v), copy.deepcopy(v)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            compiled._remove_group("obstacle")
            compiled._cycle_update(None)
            compiled._add_group("obstacle", points, None)
        g = python._groups.pop("obstacle")
        rls_update(python.W, python.P, g.H, g.Z, -g.r)
        python._cycle_update(None)
        _python_add(python, "obstacle", points)
        np.testing.assert_array_equal(compiled.W, python.W)
        np.testing.assert_array_equal(compiled.P, python.P)
        got, want = compiled._groups["obstacle"], python._groups["obstacle"]
        for field in ("phases", "H", "Z", "r", "index"):
            np.testing.assert_array_equal(getattr(got, field), getattr(want, field))
        left_out = got.index.size < 3
        assert left_out == any(issubclass(w.category, ViaPointsLeftOut) for w in caught)
        outcomes.add(got.index.size)
        v.set_via_points("obstacle", points)
        v.step(DT)
    assert {0, 3} <= outcomes  # groups refused (or all points out) and groups placed whole


def test_a_peak_at_the_limit_is_left_undecided_and_changes_nothing() -> None:
    v, demo = _running()
    zw = v._to_weight_space(demo.y[[300, 400, 500]] + 0.01)
    table, scratch = v._event_arrays(3)
    W, P = v.W.copy(), v.P.copy()
    phases, inside, H = np.empty(3), np.empty(3), np.empty(90)
    args = (
        v._kern[KERN.centers],
        v._cfg,
        v._KsT,
        zw,
        table,
        scratch,
        phases,
        inside,
        H,
        v._phase.s,
        1,
    )
    sd = v._phase.sdot_d
    placed = add_searched_group(W, P, *args, v.tol.via, sd, 1e12)
    assert placed == 3
    # the prediction the Python form makes, at exactly that peak: undecided
    zk = zw[inside != 0.0]
    Wp, Pp = v.W.copy(), v.P.copy()
    rls_update(Wp, Pp, H[:90].reshape(30, 3), zk, np.full(3, v.tol.via))
    np.testing.assert_array_equal(W, Wp)
    rows = v._ddphi_grid[int(np.searchsorted(v._grid, v._phase.s)) :]
    peak = float(np.max(np.linalg.norm(rows @ Wp, axis=1))) * sd * sd
    W2, P2 = v.W.copy(), v.P.copy()
    assert add_searched_group(W2, P2, *args, v.tol.via, sd, peak) == UNDECIDED
    np.testing.assert_array_equal(W2, v.W)
    np.testing.assert_array_equal(P2, v.P)


def test_an_undecided_peak_is_decided_as_the_python_form_decides(monkeypatch) -> None:
    from dmpbench.variants.dmp_pp import via_placement

    v, demo = _running()
    points = demo.y[[300, 400, 500]] + 0.01
    v._remove_group("obstacle")
    python = copy.deepcopy(v)
    real = via_placement.add_searched_group

    def undecided(W, P, *rest):  # the search's phases written, W and P left as they are
        real(W.copy(), P.copy(), *rest)
        return UNDECIDED

    monkeypatch.setattr(via_placement, "add_searched_group", undecided)
    v._add_group("moved", points, None)
    _python_add(python, "moved", points)
    np.testing.assert_array_equal(v.W, python.W)
    np.testing.assert_array_equal(v.P, python.P)
    np.testing.assert_array_equal(v._groups["moved"].index, python._groups["moved"].index)
    assert v._groups["moved"].index.size == 3


def test_the_covariance_stays_exactly_symmetric_through_events() -> None:
    v, demo = _running(steps=1)
    for k in range(30):
        v.set_via_points("obstacle", demo.y[[300, 400, 500]] + 0.002 * k)
        v.step(DT)
    np.testing.assert_array_equal(v.P, v.P.T)


@pytest.mark.parametrize("n", [1, 2, 4])
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_search_of_other_dof_counts_finds_the_python_search_phases(n: int, seed: int) -> None:
    """The search sums each coordinate on its own for n != 3 (three side by side for n = 3)."""
    v, _ = _SETUPS["none"]
    rng = np.random.default_rng(seed)
    N = v.W.shape[0]
    W = rng.normal(0.0, 1.0, (N, n))
    points = rng.normal(0.0, 1.0, (3, n))
    KsT = np.eye(n) if seed % 2 else rng.normal(0.0, 1.0, (n, n))
    cfg = v._cfg.copy()
    cfg[CFG.identity] = float(seed % 2)
    metric = None if seed % 2 else KsT
    s = v._phase.s
    want = search_phases(GMPPath(v.basis_, W, metric=metric), points, s, 60, backward=True)
    got = np.empty(3)
    T, Y = np.empty((N, 60)), np.empty((2 * n + 1, 60))
    rows = np.empty((3, N))
    search_backward(W, v._kern[KERN.centers], cfg, KsT, points, s, True, T, Y, got, rows)
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("scaling", ["none", "rot"])
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), first=st.integers(0, 101))
def test_the_peak_is_the_largest_task_norm_of_the_columns_in_order(
    scaling: str, seed: int, first: int
) -> None:
    """The norms of all columns at once give task_norm's numbers, and their maximum."""
    v, _ = _SETUPS[scaling]
    rng = np.random.default_rng(seed)
    W = v.W + rng.normal(0.0, 0.1, v.W.shape)
    table, _ = v._event_arrays(3)
    N = W.shape[0]
    identity = v._identity_scaling
    want = 0.0
    for m in range(first, table.shape[1]):
        want = max(want, task_norm(_column(W, table[:N, m]), v._KsT, identity))
    assert _peak_after(W, table[:N], first, v._KsT, identity) == want


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.sampled_from([1, 2, 3, 4, 7]),
    first=st.integers(0, 12),
    identity=st.booleans(),
)
def test_the_peak_of_any_dof_count_is_the_largest_task_norm_in_order(
    seed: int, n: int, first: int, identity: bool
) -> None:
    """Every DoF count (the three-coordinate pass and the general one) gives task_norm's max."""
    rng = np.random.default_rng(seed)
    N, G = 30, 10
    W = rng.normal(0.0, 1.0, (N, n)) * np.exp(rng.uniform(-20.0, 5.0, (N, n)))
    table = rng.normal(0.0, 1.0, (N, G)) * np.exp(rng.uniform(-20.0, 5.0, (N, G)))
    KsT = rng.normal(0.0, 1.0, (n, n))
    want = 0.0
    for m in range(first, G):
        want = max(want, task_norm(_column(W, table[:, m]), KsT, identity))
    assert _peak_after(W, table, first, KsT, identity) == want


def _column(W: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """``W^T phi`` summed over the kernels in order (the compiled products' order)."""
    out = np.zeros(W.shape[1])
    for i in range(W.shape[0]):
        out += phi[i] * W[i]
    return out
