"""The plug-in's own test: the dmpbench conformance suite plus a behaviour check."""

import numpy as np
from dmpbench.variants import Demo, check_variant
from dmpbench_linear import LinearInterpolation


def test_conforms_to_the_variant_contract():
    check_variant(LinearInterpolation).raise_for_failures()


def test_follows_a_straight_line_and_rests_at_the_goal():
    demo = Demo(np.linspace(0, 1, 11), np.linspace(0, 1, 11))
    tr = LinearInterpolation().fit(demo).rollout([0.0], [2.0], 1.0, 0.01)
    assert np.all(np.diff(tr.y[:, 0]) >= 0)
    np.testing.assert_allclose(tr.y[-1], [2.0])
    np.testing.assert_allclose(tr.y[50], [1.0], atol=1e-9)  # σ(1/2) = 1/2
