"""A sleepy variant plug-in and the ``dmpbench`` command line of the run-directory tests."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

from dmpbench.reports.cli import main

SCENARIOS = ["goal_at_start", "mirroring"]
VARIANTS = ["dmp"]

SLEEPY = '''
import os
import time
import numpy as np
from dmpbench.variants import Changes, Demo, State, Variant, register

RELEASE = {release!r}


class Sleepy(Variant):
    """Sleeps {fit_sleep} s in fit (less once RELEASE exists) and {step_sleep} s in every step."""

    name = "{name}"
    label = "Sleepy"

    def _fit(self, demo: Demo) -> None:
        if not RELEASE:
            time.sleep({fit_sleep})
            return
        end = time.monotonic() + {fit_sleep}
        while not os.path.exists(RELEASE) and time.monotonic() < end:
            time.sleep(0.02)

    def _start(self, y0, goal, duration) -> State:
        self._t, self._g = 0.0, goal
        z = np.zeros_like(y0)
        return State(0.0, 0.0, y0.copy(), z, z.copy())

    def _step(self, dt: float, changes: Changes) -> State:
        time.sleep({step_sleep})
        self._t += dt
        z = np.zeros_like(self._g)
        return State(self._t, min(self._t, 1.0), self._g.copy(), z, z.copy())


register(Sleepy)
'''


def sleepy_plugin(
    tmp_path: Path,
    name: str,
    fit_sleep: float = 0.0,
    step_sleep: float = 0.0,
    release: Path | None = None,
) -> Path:
    """A variant plug-in file whose fit sleeps ``fit_sleep`` s and each step ``step_sleep`` s.

    With ``release``, the fit ends as soon as that file exists (after ``fit_sleep`` s at
    the latest): the test decides when the run moves on, however slow the machine.
    """
    path = tmp_path / f"{name}.py"
    text = textwrap.dedent(SLEEPY).format(
        name=name, fit_sleep=fit_sleep, step_sleep=step_sleep, release=str(release or "")
    )
    path.write_text(text)
    return path


def cli_command(*argv: str) -> list[str]:
    code = "import sys; from dmpbench.reports.cli import main; sys.exit(main())"
    return [sys.executable, "-c", code, *argv]


def run_args(out: Path, *extra: str) -> list[str]:
    return [
        "run",
        "--scenario",
        *SCENARIOS,
        "--variant",
        *VARIANTS,
        "--out",
        str(out),
        "--quiet",
        *extra,
    ]


def run_main(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def files_of(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}
