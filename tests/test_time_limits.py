"""Issue #11: time limits that hold: per conformance check, and for cells that ignore signals.

Each test reproduces a hang with a plug-in file (as a user would load one with
``--plugin``) and a short limit.
"""

from __future__ import annotations

import textwrap
import time
from pathlib import Path

import pytest
from dmpbench.reports.cli import main
from dmpbench.variants import check_variant

GOAL_SLEEPY = '''
import time
import numpy as np
from dmpbench.variants import Changes, Demo, State, Variant, register


class GoalSleepy(Variant):
    """A point attractor whose set_goal never returns (a hang in a few checks only)."""

    name = "{name}"
    label = "GoalSleepy"
    capabilities = frozenset({{"online_goal"}})

    def _fit(self, demo: Demo) -> None:
        pass

    def _start(self, y0, goal, duration) -> State:
        self._t, self._y, self._dy, self._g = 0.0, y0.copy(), np.zeros_like(y0), goal
        self._w = 10.0 / duration
        return self._now()

    def _acc(self):
        return self._w**2 * (self._g - self._y) - 2 * self._w * self._dy

    def _now(self) -> State:
        s = min(self._t * self._w / 10.0, 1.0)
        return State(self._t, s, self._y.copy(), self._dy.copy(), self._acc())

    def set_goal(self, goal):
        time.sleep(3600)

    def _step(self, dt: float, changes: Changes) -> State:
        self._dy = self._dy + dt * self._acc()
        self._y = self._y + dt * self._dy
        self._t += dt
        return self._now()


register(GoalSleepy)
'''


def _plugin(tmp_path: Path, template: str, name: str) -> Path:
    path = tmp_path / f"{name}.py"
    path.write_text(textwrap.dedent(template).format(name=name))
    return path


def test_a_check_over_its_time_limit_fails_and_the_others_still_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plug = _plugin(tmp_path, GOAL_SLEEPY, "goal_sleepy")
    t0 = time.monotonic()
    code = main(["check", "goal_sleepy", "--plugin", str(plug), "--check-timeout", "0.3"])
    elapsed = time.monotonic() - t0
    out = capsys.readouterr().out
    assert code == 1
    assert elapsed < 30, elapsed
    lines = {ln.split()[1]: ln for ln in out.splitlines()[1:-1] if ln.startswith("  ")}
    timed_out = {n for n, ln in lines.items() if "timed out after 0.3 s" in ln}
    assert "capabilities.online_goal" in timed_out, out
    assert all(lines[n].lstrip().startswith("FAIL") for n in timed_out)
    # the checks that never call set_goal ran and passed after the ones that hung
    assert lines["interface.step"].lstrip().startswith("PASS"), out
    assert lines["behaviour.reverse_returns"].lstrip().startswith("SKIP"), out
    assert "did not finish within" not in out  # the variant's own limit was not needed


def test_check_variant_takes_a_per_check_limit() -> None:
    report = check_variant("dmp", check_timeout=60.0)
    assert report.passed
    with pytest.raises(ValueError, match="check_timeout"):
        check_variant("dmp", check_timeout=0.0)


def test_time_limits_nest() -> None:
    """An inner limit inside an outer one: each expires to its own call, none fires later."""
    import signal

    from dmpbench.watchdog import TimeLimitExceeded, call_with_time_limit

    def inner_then_outer() -> None:
        with pytest.raises(TimeLimitExceeded, match=r"after 0\.1 s"):
            call_with_time_limit(lambda: time.sleep(5), 0.1)  # the inner one expires
        call_with_time_limit(lambda: time.sleep(5), 30.0)  # the outer one stops this

    t0 = time.monotonic()
    with pytest.raises(TimeLimitExceeded, match=r"after 0\.4 s"):
        call_with_time_limit(inner_then_outer, 0.4)
    assert 0.35 < time.monotonic() - t0 < 2.0
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert call_with_time_limit(lambda: time.sleep(0.3) or 1, 5.0) == 1  # no stray alarm
