"""The paper suite's new-start scenarios (docs/method-scenarios.md §8).

Fig. 2's 3-D demo started away from its own start: ``new_start`` keeps the demo's goal,
``translated_start_goal`` moves start and goal by the same vector, which every variant must
reproduce exactly up to the translation (a scaling computed from the demo's start instead of
the executed one would scale it).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.metrics.builtin import shape_error
from dmpbench.scenarios import paper
from dmpbench.scenarios import scenario as registry

from dmpbench import variants

VARIANTS = ["dmp", "dmp_bio_plus", "dmp_pp", "dmp_rot", "vmp"]
#: The peers' DMPs (the ``peers`` extra): independent implementations, also translation-exact.
PEER_DMPS = ["mp_dmp", "pydmps_dmp"]


def test_new_start_scenarios_are_in_the_paper_suite_after_the_figures() -> None:
    names = paper.tagged(paper.PAPER)
    assert names[-2:] == ["new_start", "translated_start_goal"]
    demo = paper.NEW_START.load_demo()
    offset = np.asarray(paper.NEW_START_DELTA)
    np.testing.assert_allclose(paper.NEW_START.y0, demo.y0 + offset)
    np.testing.assert_allclose(paper.NEW_START.goal, demo.goal)
    np.testing.assert_allclose(paper.TRANSLATED.y0, demo.y0 + offset)
    np.testing.assert_allclose(paper.TRANSLATED.goal, demo.goal + offset)
    for sc in (paper.NEW_START, paper.TRANSLATED):
        assert "figure_panel" not in sc.extras  # beyond the figures: no figure redrawn


@pytest.mark.parametrize("variant", VARIANTS + PEER_DMPS)
def test_every_dmp_reproduces_the_translated_demo_exactly(variant: str) -> None:
    """Every DMP implementation, ours and the peers' (ProMP conditions on the new start instead)."""
    if variant in PEER_DMPS and variant not in variants.available():
        pytest.skip("the peers extra is not installed (pip install 'dmpbench[peers]')")
    sc = registry.get("translated_start_goal")
    demo = sc.load_demo()
    at_demo = dataclasses.replace(sc, name="demo_endpoints", y0=None, goal=tuple(demo.goal))
    offset = np.asarray(sc.extras["start_offset"])
    moved, ref = run_cell(sc, variant), run_cell(at_demo, variant)
    assert moved.status == ref.status == "ok", (moved.note, ref.note)
    np.testing.assert_array_equal(moved.trajectory.t, ref.trajectory.t)
    np.testing.assert_allclose(moved.trajectory.y - offset, ref.trajectory.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(moved.trajectory.dy, ref.trajectory.dy, rtol=0, atol=1e-10)


def test_dmp_pp_keeps_the_shape_from_a_new_start_better_than_the_classical_dmp() -> None:
    """From a new start the classical scaling distorts the 3-D shape; DMP++ keeps it.

    Measured: E_shape 0.032 m (DMP++) against 0.144 (DMP), 0.089 (DMP-rot), 0.072
    (DMP-bio+) and 0.041 (VMP); the bound asks for a quarter less than the best of the
    classical family.
    """
    errors = {v: shape_error(run_cell(paper.NEW_START, v))["norm"] for v in VARIANTS}
    assert errors["dmp_pp"] < 0.05
    assert errors["dmp_pp"] < 0.75 * min(errors["dmp"], errors["dmp_rot"], errors["dmp_bio_plus"])
    cell = run_cell(paper.NEW_START, "dmp_pp")
    np.testing.assert_allclose(cell.trajectory.y[0], paper.NEW_START.y0, atol=1e-12)
    assert np.linalg.norm(cell.trajectory.y[-1] - paper.NEW_START.goal) < 1e-3
