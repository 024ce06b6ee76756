"""Plug-ins through the command line: the installed example, broken and misbehaving plug-ins.

Misbehaving: a plug-in that writes into its inputs, or raises an unexpected error.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import dmpbench.scenarios.scenario as sreg
import numpy as np
import pytest

from dmpbench import plugins
from tests._plugin_site import EXAMPLE, GOOD_VARIANT, install_fake_distribution, plugin_file
from tests._plugin_site import site as site  # the fixture, re-exported


# --------------------------------------------------------------------------- #
# the example package, installed, through the CLI
# --------------------------------------------------------------------------- #
def install_example(target: Path) -> Path:
    """``pip install`` a copy of the example package into ``target`` (no network, no build
    isolation); return the copy (its ``tests/`` are the plug-in author's own tests).

    pip builds the wheel with the environment's setuptools and installs the
    package and its ``dist-info`` (with the entry points the example's
    ``pyproject.toml`` declares) exactly as into a site-packages directory.  It
    builds from a copy so that no ``build/`` or ``*.egg-info`` lands in the repository.
    """
    source = target.parent / "example-source"
    shutil.copytree(EXAMPLE, source, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    cmd = [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps"]
    cmd += ["--no-build-isolation", "--no-index", "--target", str(target), str(source)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (target / "dmpbench_linear" / "variant.py").is_file()
    assert list(target.glob("dmpbench_linear_baseline-*.dist-info/entry_points.txt"))
    return source


def _cli(target: Path, cwd: Path) -> Callable[..., subprocess.CompletedProcess[str]]:
    env = {**os.environ, "PYTHONPATH": str(target), "MPLBACKEND": "Agg"}
    env.pop(plugins.PLUGIN_FILES_ENV, None)

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [
                sys.executable,
                "-c",
                "import sys; from dmpbench.reports.cli import main; sys.exit(main())",
            ]
            + list(args),
            capture_output=True,
            text=True,
            env=env,
            cwd=cwd,
            timeout=120,
        )

    return run


def test_installed_example_is_listed_checked_and_run(tmp_path: Path) -> None:
    target = tmp_path / "site-packages"
    target.mkdir()
    source = install_example(target)
    cli = _cli(target, tmp_path)

    # the plug-in author's own tests pass against the installed package (in a pytest run of
    # their own, not as a pytest-xdist worker of this suite)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_XDIST_")}
    env.update(PYTHONPATH=str(target), MPLBACKEND="Agg")
    own = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(source / "tests")],
        capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert own.returncode == 0, own.stdout + own.stderr
    assert "4 passed" in own.stdout  # conformance, behaviour, and its fit/step benchmarks

    listed = cli("list", "variants")
    assert listed.returncode == 0, listed.stderr
    line = next(ln for ln in listed.stdout.splitlines() if ln.split()[:1] == ["linear"])
    assert "Min-jerk line" in line and "online_goal" in line

    checked = cli("check", "linear")
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "CONFORMS" in checked.stdout and "FAIL" not in checked.stdout

    out = tmp_path / "results"
    ran = cli("run", "--scenario", "mirroring", "--variant", "linear", "dmp", "--out", str(out))
    assert ran.returncode == 0, ran.stderr
    with (out / "results.csv").open() as fh:
        rows = [r for r in csv.DictReader(fh) if r["variant"] == "linear"]
    assert rows and all(r["scenario"] == "mirroring" for r in rows)
    assert any(r["value"] not in ("", "NaN") for r in rows)

    # ... and it has its row in the report
    report = tmp_path / "report"
    made = cli("report", str(out), "--out", str(report))
    assert made.returncode == 0, made.stderr
    index = (report / "index.md").read_text()
    assert any(ln.startswith("| Min-jerk line |") for ln in index.splitlines())  # its label


def test_cli_plugin_option_and_broken_plugins(tmp_path: Path) -> None:
    target = tmp_path / "site-packages"
    target.mkdir()
    install_fake_distribution(
        target,
        "fakeplug",
        {"dmpbench.variants": {"broken": "fakeplug_boom:X"}},
        {"fakeplug_boom": "raise ImportError('needs a missing library')\n"},
    )
    cli = _cli(target, tmp_path)
    path = plugin_file(tmp_path, name="cli_hold")

    listed = cli("list", "variants", "--plugin", str(path))
    assert listed.returncode == 0, listed.stderr
    assert any(ln.split()[:1] == ["cli_hold"] for ln in listed.stdout.splitlines())
    assert "broken plug-ins:" in listed.stdout
    assert "'broken' (fakeplug_boom:X) failed: ImportError: needs a missing library" in (
        listed.stdout
    )
    assert "warning: plug-in dmpbench.variants: 'broken'" in listed.stderr

    checked = cli("check", "cli_hold", "--plugin", str(path), "--quiet")
    assert checked.returncode == 0, checked.stdout + checked.stderr

    leaky = tmp_path / "leaky.py"
    leaky.write_text(
        GOOD_VARIANT.format(name="unused")
        + textwrap.dedent(
            """
            class Leaky(Hold):
                name = "cli_leaky"

                def _start(self, y0, goal, duration):
                    st = super()._start(y0, goal, duration)
                    self._g = getattr(self, "_g_prev", goal)  # keeps the previous goal
                    self._g_prev = goal
                    return st

            from dmpbench import variants
            variants.register(Leaky)
            """
        )
    )
    failing = cli("check", "cli_leaky", "--plugin", str(leaky), "--quiet")
    assert failing.returncode == 1, failing.stdout + failing.stderr
    assert "FAIL  interface.step" not in failing.stdout
    assert "FAIL  behaviour.no_state_leak" in failing.stdout
    assert "DOES NOT CONFORM" in failing.stdout

    missing = cli("check", "dmp", "--plugin", str(tmp_path / "nope.py"))
    assert missing.returncode == 2 and "does not exist" in missing.stderr

    out = tmp_path / "results"
    ran = cli("run", "--plugin", str(path), "--scenario", "mirroring", "--variant", "cli_hold",
              "--out", str(out), "--jobs", "2", "--quiet")  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    assert "cli_hold" in (out / "results.csv").read_text()


# --------------------------------------------------------------------------- #
# inputs are read-only to variants
# --------------------------------------------------------------------------- #
#: A plug-in whose fit writes into its demo (``{write}`` is one in-place form): the good
#: variant above with that write in its ``_fit``, registered from its file.
CORRUPTING_VARIANT = (
    GOOD_VARIANT.replace(
        "    def _fit(self, demo: Demo) -> None:\n        pass",
        "    def _fit(self, demo: Demo) -> None:\n        {write}",
    )
    + "\nfrom dmpbench import variants\n\nvariants.register(Hold)\n"
)
assert "{write}" in CORRUPTING_VARIANT

IN_PLACE_WRITES = {
    "setflags": "demo.y.setflags(write=True); demo.y[0] += 0.1",
    "base": "demo.y.base[0] += 0.1",
}


@pytest.mark.parametrize("form", sorted(IN_PLACE_WRITES))
def test_a_plugin_writing_into_its_demo_changes_no_other_variant(
    site: Path, tmp_path: Path, form: str
) -> None:
    from dmpbench.engine.cell import run_cell
    from dmpbench.variants import check_variant

    path = tmp_path / "corrupter.py"
    path.write_text(
        CORRUPTING_VARIANT.format(name="fileplug_corrupter", write=IN_PLACE_WRITES[form])
    )
    plugins.load_plugin_file(path)
    scenario = sreg.get("mirroring")  # its demo is loaded once per process and shared
    before = run_cell(scenario, "dmp")
    bad = run_cell(scenario, "fileplug_corrupter")
    after = run_cell(scenario, "dmp")
    # Before: the plug-in ran ("ok") and the dmp cell after it moved (amplitude ratio
    # 0.9989 -> 2.4657 in the sweep); now its fit fails naming the array it wrote.
    assert bad.status == "failed" and "Demo.y" in bad.note, bad.note
    assert before.status == after.status == "ok"
    assert np.array_equal(before.trajectory.y, after.trajectory.y)
    assert np.array_equal(before.demo.y, scenario.load_demo().y)
    report = check_variant("fileplug_corrupter")
    assert "Demo.y" in report["interface.inputs_read_only"].message, report.format()


#: A plug-in whose ``_step`` reads an attribute its ``_start`` never sets: a bug, not a
#: contract violation, that every check stepping the variant runs into.
FORGETFUL_VARIANT = GOOD_VARIANT.format(name="cli_forgetful").replace(
    "self._t, self._g = 0.0, goal", "self._g = goal"
) + ("\nfrom dmpbench import variants\nvariants.register(Hold)\n")


def test_check_shows_where_an_unexpected_error_was_raised_once(tmp_path: Path) -> None:
    path = tmp_path / "forgetful.py"
    path.write_text(FORGETFUL_VARIANT)
    raising = next(
        i for i, ln in enumerate(FORGETFUL_VARIANT.splitlines(), 1) if "self._t += dt" in ln
    )
    cli = _cli(tmp_path, tmp_path)
    for quiet in ((), ("--quiet",)):
        checked = cli("check", "cli_forgetful", "--plugin", str(path), *quiet)
        assert checked.returncode == 1, checked.stdout + checked.stderr
        out = checked.stdout
        assert out.count("no attribute '_t'") == 1, out
        first = next(ln for ln in out.splitlines() if "no attribute '_t'" in ln)
        assert first.split()[0] == "FAIL" and "unexpected AttributeError" in first
        after = out.splitlines()[out.splitlines().index(first) + 1 :]
        frames = [ln.strip() for ln in after[:3] if ln.strip().startswith("at ")]
        assert frames and frames[-1] == f"at forgetful.py:{raising} in _step: self._t += dt"
        repeats = [ln for ln in out.splitlines() if "the same error as" in ln]
        assert len(repeats) >= 2, out
        assert all(ln.split()[0] == "FAIL" for ln in repeats)
        assert "DOES NOT CONFORM" in out


def test_unexpected_errors_are_keyed_by_type_message_and_line() -> None:
    from dmpbench.variants.checks import errors

    def boom(text: str) -> None:
        raise AttributeError(text)

    caught = []
    for text in ("a", "a", "b"):
        try:
            boom(text)
        except AttributeError as exc:
            caught.append(exc)
    keys = [errors.error_key(e) for e in caught]
    assert keys[0] == keys[1] != keys[2]
    frames = errors.last_frames(caught[0])
    assert frames[-1].endswith("in boom: raise AttributeError(text)")
    assert len(errors.last_frames(caught[0], n=1)) == 1
    with pytest.raises(ValueError, match="positive number of frames"):
        errors.last_frames(caught[0], n=0)
