"""A plug-in subclass that overrides ``_step`` of a built-in variant is stepped through it.

The built-ins' regular step skips the hook for speed (one pooled compiled call,
docs/performance.md §4); a subclass's own ``_step`` (coupling terms, logging, clamping:
docs/plugins.md §2.2) must still run on every step.
"""

from __future__ import annotations

import numpy as np
import pytest
from dmpbench.scenarios import demos

from dmpbench import variants

DT = 0.002


@pytest.mark.parametrize("name", ["dmp", "dmp_rot", "dmp_bio_plus", "vmp"])
def test_an_overridden_step_hook_runs_on_every_step(name: str) -> None:
    base = variants.get(name)

    class Counting(base):  # type: ignore[misc, valid-type]
        calls = 0

        def _step(self, dt, changes):
            type(self).calls += 1
            return super()._step(dt, changes)

    demo = demos.load("comp_scalings")
    plain, counting = base().fit(demo), Counting().fit(demo)
    for v in (plain, counting):
        v.start(demo.y0, demo.goal, 2.0)
    for _ in range(5):
        a, b = plain.step(DT), counting.step(DT)
        np.testing.assert_array_equal(a.y, b.y)
        np.testing.assert_array_equal(a.ddy, b.ddy)
    assert Counting.calls == 5
