"""Plug-in test fixtures: a conforming variant's source, a fake installed distribution."""

from __future__ import annotations

import importlib
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import dmpbench.metrics.registry as mreg
import dmpbench.scenarios.scenario as sreg
import pytest

from dmpbench import plugins, variants

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "dmpbench-linear-baseline"

GOOD_VARIANT = '''
import numpy as np
from dmpbench.variants import Changes, Demo, State, Variant


class Hold(Variant):
    """Jumps to the goal: crude, but it keeps the contract."""

    name = "{name}"
    label = "Hold"

    def _fit(self, demo: Demo) -> None:
        pass

    def _start(self, y0, goal, duration) -> State:
        self._t, self._g = 0.0, goal
        z = np.zeros_like(y0)
        return State(0.0, 0.0, y0.copy(), z, z.copy())

    def _step(self, dt: float, changes: Changes) -> State:
        self._t += dt
        z = np.zeros_like(self._g)
        return State(self._t, min(self._t, 1.0), self._g.copy(), z, z.copy())
'''


def install_fake_distribution(
    site: Path,
    dist: str,
    entry_points: dict[str, dict[str, str]],
    modules: dict[str, str],
) -> None:
    """Write ``modules`` and a ``<dist>-0.1.dist-info`` that importlib.metadata reads."""
    for mod, source in modules.items():
        path = site / Path(*mod.split(".")).with_suffix(".py")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(source))
    info = site / f"{dist}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
    lines = []
    for group, eps in entry_points.items():
        lines.append(f"[{group}]")
        lines += [f"{name} = {target}" for name, target in eps.items()]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")


@pytest.fixture
def site(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    """A fresh directory on sys.path; registries and discovery restored afterwards."""
    site = tmp_path / "site"
    site.mkdir()
    monkeypatch.syspath_prepend(str(site))
    # setenv first so that monkeypatch restores the variable's absence afterwards: a bare
    # delenv of an unset variable records nothing, and load_plugin_file() sets it.
    monkeypatch.setenv(plugins.PLUGIN_FILES_ENV, "")
    monkeypatch.delenv(plugins.PLUGIN_FILES_ENV)
    before = (set(variants.available()), set(sreg.available()), set(mreg.available()))
    mods_before = set(sys.modules)
    importlib.invalidate_caches()
    plugins.reset()
    yield site
    for name in set(variants.available()) - before[0]:
        variants.unregister(name)
    for name in set(sreg.available()) - before[1]:
        sreg.unregister(name)
    for name in set(mreg.available()) - before[2]:
        mreg.unregister(name)
    for mod in set(sys.modules) - mods_before:
        if mod.startswith(("fakeplug", "dmpbench_plugin_", "dmpbench_linear")):
            del sys.modules[mod]
    plugins.reset()


def plugin_file(tmp_path: Path, name: str = "fileplug_hold") -> Path:
    path = tmp_path / "my_plugin.py"
    path.write_text(
        GOOD_VARIANT.format(name=name)
        + "\nfrom dmpbench import variants\nvariants.register(Hold)\n"
        + "from dmpbench.scenarios.scenario import Scenario, register\n"
        + "register(Scenario('fileplug_scenario', demo='vp', goal=(0.0, 0.0), dt=0.01))\n"
    )
    return path
