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


@pytest.mark.parametrize("name", ["dmp", "dmp_rot", "dmp_bio_plus", "vmp", "dmp_pp"])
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


@pytest.mark.parametrize("name", ["dmp", "dmp_rot", "dmp_bio_plus"])
def test_the_compiled_clock_is_the_python_clock(name: str) -> None:
    """The phase clock moved into compiled code: ``t += dt; s = t / tau``, the same bits.

    The rule the Python step used before (and the phase-stopping path still uses); the
    step sizes vary so that the sums round differently at every step.
    """
    demo = demos.load("comp_scalings")
    v = variants.create(name).fit(demo)
    tau = 1.7
    v.start(demo.y0, demo.goal, tau)
    rng = np.random.default_rng(1)
    t = 0.0
    for dt in rng.uniform(1e-4, 3e-3, 400).tolist():
        state = v.step(dt)
        t += dt
        assert state.t == t and state.s == t / tau


def test_a_decorated_step_of_a_subclass_is_inherited_by_its_subclasses() -> None:
    """Only the per-class copies of ``Variant.step`` are replaced, never a wrapper of it."""
    import functools

    from dmpbench.variants import Variant

    calls = []

    def counted(step):
        @functools.wraps(step)
        def wrapper(self, *args, **kwargs):
            calls.append(type(self).__name__)
            return step(self, *args, **kwargs)

        return wrapper

    base = variants.get("dmp")

    class Decorated(base):  # type: ignore[misc, valid-type]
        step = counted(Variant.step)

    class Child(Decorated):
        pass

    demo = demos.load("comp_scalings")
    v = Child().fit(demo)
    v.start(demo.y0, demo.goal, 2.0)
    v.step(DT)
    assert calls == ["Child"]
