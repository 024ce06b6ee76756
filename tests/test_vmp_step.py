"""VMP's compiled cycle (docs/method.md §6): the quintic's solve and evaluation, one call a step."""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.variants import Demo
from dmpbench.variants.compiled.vmp_step import (
    hermite,
    quintic_eval,
    quintic_table,
    vmp_cycle,
    vmp_solve,
)
from dmpbench.variants.vmp.primitive import monomial, poly_basis

from dmpbench import variants


@pytest.mark.parametrize(("s1", "s2"), [(0.0, 1.0), (0.3, 0.7), (0.995, 1.0), (0.2, 0.2 + 5e-3)])
def test_hermite_meets_both_ends(s1: float, s2: float) -> None:
    rng = np.random.default_rng(0)
    left, right = rng.normal(size=(3, 2)), rng.normal(size=(3, 2))
    b = np.empty((6, 2))
    hermite(s1, left, s2, right, b)
    q = np.empty((3, 2))
    gap = s2 - s1
    scale = np.array([1.0, gap, gap * gap])[:, None]  # phase-domain values: compare in sigma
    quintic_eval(s1, gap, b, s1, q)
    np.testing.assert_allclose(q * scale, left * scale, rtol=1e-12, atol=1e-12)
    quintic_eval(s1, gap, b, s2, q)
    np.testing.assert_allclose(q * scale, right * scale, rtol=1e-11, atol=1e-11)
    if gap >= 0.3:  # the monomial coefficients describe the same polynomial (ill-conditioned
        s = s1 + 0.37 * gap  # for short segments far from s = 0: docs/method.md §6)
        quintic_eval(s1, gap, b, s, q)
        np.testing.assert_allclose(poly_basis(s) @ monomial(s1, gap, b), q, rtol=1e-10)


def test_quintic_table_is_quintic_eval_at_each_phase() -> None:
    b = np.arange(12.0).reshape(6, 2) / 7.0
    s = np.array([0.1, 0.5, 0.9])
    out = np.empty((3, 3, 2))
    quintic_table(0.2, 0.6, b, s, out)
    for m, sm in enumerate(s):
        q = np.empty((3, 2))
        quintic_eval(0.2, 0.6, b, sm, q)
        np.testing.assert_array_equal(out[m], q)


def test_a_zero_length_segment_raises() -> None:
    with pytest.raises(ZeroDivisionError, match="zero length"):
        quintic_eval(1.0, 0.0, np.zeros((6, 1)), 1.0, np.empty((3, 1)))


def test_steps_do_not_compile(demo_vp: Demo) -> None:
    """fit/start make the first calls of every compiled function a step uses."""
    v = variants.create("vmp").fit(demo_vp)
    v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    funcs = (vmp_cycle, vmp_solve, hermite, quintic_eval, quintic_table)
    before = [dict(f.overloads) for f in funcs]
    v.set_via_points("o", [[0.4, 0.4], [0.6, 0.4]])
    v.step(0.004)
    v.set_goal([1.0, 0.1])
    v.set_via_points("t", [[0.9, 0.2]], [0.9])
    v.step(0.004)
    v.reference(np.linspace(0, 1, 3))
    v.step(0.3)
    assert [dict(f.overloads) for f in funcs] == before


def test_states_own_their_arrays(demo_vp: Demo) -> None:
    v = variants.create("vmp").fit(demo_vp)
    a = v.start([0.0, 0.0], [0.9, 0.0], 6.0)
    b = v.step(0.004)
    keep = b.y.copy()
    a.y[:] = 5.0
    c = v.step(0.004)
    np.testing.assert_array_equal(b.y, keep)
    assert not np.shares_memory(b.y, c.y)
    assert type(c.s) is float and c.s == v._phase.s
