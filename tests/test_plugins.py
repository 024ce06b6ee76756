"""Plug-ins: entry-point discovery, broken plug-ins, plug-in files and the example package."""

from __future__ import annotations

import csv
import importlib
import os
import shutil
import subprocess
import sys
import textwrap
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import dmpbench.metrics.registry as mreg
import dmpbench.scenarios.scenario as sreg
import numpy as np
import pytest

from dmpbench import plugins, variants
from dmpbench import plugins as loader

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


# --------------------------------------------------------------------------- #
# entry points
# --------------------------------------------------------------------------- #
def test_entry_point_variant_is_found_lazily_and_conforms(site: Path) -> None:
    install_fake_distribution(
        site,
        "fakeplug",
        {"dmpbench.variants": {"fake_hold": "fakeplug_hold:Hold"}},
        {"fakeplug_hold": GOOD_VARIANT.format(name="fake_hold")},
    )
    assert "fakeplug_hold" not in sys.modules  # nothing imported before the first lookup
    assert "fake_hold" in variants.available()
    assert {"dmp", "dmp_pp"} <= set(variants.available())
    v = variants.create("fake_hold")
    assert type(v).__module__ == "fakeplug_hold"
    assert variants.check_variant("fake_hold").passed
    assert plugins.plugin_errors() == []


def test_get_discovers_plugins_without_available(site: Path) -> None:
    install_fake_distribution(
        site,
        "fakeplug",
        {"dmpbench.variants": {"fake_hold2": "fakeplug_hold2:Hold"}},
        {"fakeplug_hold2": GOOD_VARIANT.format(name="fake_hold2")},
    )
    assert variants.get("fake_hold2").name == "fake_hold2"


def test_broken_plugins_are_reported_by_name_and_do_not_take_the_suite_down(site: Path) -> None:
    install_fake_distribution(
        site,
        "fakeplug",
        {
            "dmpbench.variants": {
                "missing": "fakeplug_nowhere:Thing",
                "raises": "fakeplug_raises:Thing",
                "not_a_variant": "fakeplug_obj:OBJ",
                "wrong_name": "fakeplug_wrong:Hold",
                "good": "fakeplug_good:Hold",
            }
        },
        {
            "fakeplug_raises": "raise RuntimeError('boom at import')\n",
            "fakeplug_obj": "OBJ = 42\n",
            "fakeplug_wrong": GOOD_VARIANT.format(name="other_name"),
            "fakeplug_good": GOOD_VARIANT.format(name="good"),
        },
    )
    with pytest.warns(plugins.PluginWarning) as record:
        names = variants.available()
    assert "good" in names and "dmp" in names
    assert "other_name" not in names
    errors = {e.name: e for e in plugins.plugin_errors()}
    assert set(errors) == {"missing", "raises", "not_a_variant", "wrong_name"}
    assert "ModuleNotFoundError" in errors["missing"].error
    assert "RuntimeError: boom at import" in errors["raises"].error
    assert "Variant subclass" in errors["not_a_variant"].error
    assert "differs from" in errors["wrong_name"].error
    assert errors["raises"].target == "fakeplug_raises:Thing"
    assert errors["raises"].group == "dmpbench.variants"
    assert len(record) == 4 and all("dmpbench.variants" in str(w.message) for w in record)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        variants.available()  # reported once, not on every lookup
    assert len(plugins.plugin_errors()) == 4


def test_scenario_and_metric_entry_points(site: Path) -> None:
    install_fake_distribution(
        site,
        "fakeplug",
        {
            "dmpbench.scenarios": {
                "one": "fakeplug_sc:ONE",
                "many": "fakeplug_sc:make",
                "bad": "fakeplug_sc:not_scenarios",
            },
            "dmpbench.metrics": {"mod": "fakeplug_metrics", "peak": "fakeplug_metrics:peak"},
        },
        {
            "fakeplug_sc": """
                from dmpbench.scenarios.scenario import Scenario

                ONE = Scenario("fake_one", demo="vp", goal=(0.0, 0.0), dt=0.01)

                def make():
                    return [Scenario(f"fake_{k}", demo="vp", goal=(0.0, k), dt=0.01)
                            for k in (2, 3)]

                def not_scenarios():
                    return 7
                """,
            "fakeplug_metrics": """
                from dmpbench.metrics.registry import metric

                @metric("fake_registered", "registered on import", "m")
                def registered(cell):
                    return 1.0

                def peak(cell):
                    return 2.0
                """,
        },
    )
    with pytest.warns(plugins.PluginWarning, match="'bad'"):
        assert {"fake_one", "fake_2", "fake_3"} <= set(sreg.available())
    assert sreg.get("fake_2").goal == (0.0, 2)
    assert [e.name for e in plugins.plugin_errors()] == ["bad"]
    assert {"fake_registered", "peak"} <= set(mreg.available())
    assert mreg.get("fake_registered").units == "m"
    assert mreg.get("peak").fn(None) == 2.0


def test_generic_loader_runs_each_group_once(site: Path) -> None:
    install_fake_distribution(
        site,
        "fakeplug",
        {"dmpbench.testgroup": {"a": "fakeplug_obj2:A", "b": "fakeplug_obj2:B"}},
        {"fakeplug_obj2": "A = 1\nB = 2\n"},
    )
    seen: list[tuple[str, object]] = []
    group = plugins.EntryPointGroup("dmpbench.testgroup", lambda n, o: seen.append((n, o)))
    try:
        assert group.load() == []
        assert group.load() == []
        assert seen == [("a", 1), ("b", 2)]
        group.reset()
        group.load()
        assert len(seen) == 4
    finally:
        group.close()
    assert "dmpbench.testgroup" not in {g.group for g in loader._GROUPS.values()}


# --------------------------------------------------------------------------- #
# plug-in files
# --------------------------------------------------------------------------- #
def _plugin_file(tmp_path: Path, name: str = "fileplug_hold") -> Path:
    path = tmp_path / "my_plugin.py"
    path.write_text(
        GOOD_VARIANT.format(name=name)
        + "\nfrom dmpbench import variants\nvariants.register(Hold)\n"
        + "from dmpbench.scenarios.scenario import Scenario, register\n"
        + "register(Scenario('fileplug_scenario', demo='vp', goal=(0.0, 0.0), dt=0.01))\n"
    )
    return path


def test_load_plugin_file_registers_and_is_idempotent(site: Path, tmp_path: Path) -> None:
    path = _plugin_file(tmp_path)
    mod = plugins.load_plugin_file(path)
    assert "fileplug_hold" in variants.available()
    assert "fileplug_scenario" in sreg.available()
    assert plugins.load_plugin_file(str(path)) is mod
    assert sys.modules[mod.__name__] is mod
    assert str(path.resolve()) in os.environ[plugins.PLUGIN_FILES_ENV].split(os.pathsep)


def test_load_plugin_file_errors(site: Path, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="does not exist"):
        plugins.load_plugin_file(tmp_path / "nope.py")
    txt = tmp_path / "plugin.txt"
    txt.write_text("x = 1\n")
    with pytest.raises(ValueError, match=r"not a \.py file"):
        plugins.load_plugin_file(txt)
    bad = tmp_path / "bad_plugin.py"
    bad.write_text("from dmpbench import variants\nraise KeyError('oops')\n")
    with pytest.raises(ImportError, match=r"bad_plugin\.py' failed: KeyError") as info:
        plugins.load_plugin_file(bad)
    assert isinstance(info.value.__cause__, KeyError)
    assert not any(m.startswith("dmpbench_plugin_bad_plugin") for m in sys.modules)


def test_worker_processes_load_plugin_files_from_the_environment(
    site: Path, tmp_path: Path
) -> None:
    plugins.load_plugin_file(_plugin_file(tmp_path))
    code = "from dmpbench import variants; print(variants.get('fileplug_hold').__module__)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert out.stdout.strip().startswith("dmpbench_plugin_my_plugin_")


def test_reused_worker_processes_load_plugin_files_given_after_they_started(
    site: Path, tmp_path: Path
) -> None:
    """joblib keeps its worker processes between sweeps: a worker started before a
    ``--plugin`` file was loaded (so without it in its environment) still runs its cells."""
    from dmpbench.engine.sweep import run_sweep

    # two cells: both workers start now, before the plug-in file exists
    run_sweep(["goal_at_start", "mirroring"], ["dmp"], tmp_path / "before", jobs=2, progress=False)
    plugins.load_plugin_file(_plugin_file(tmp_path))
    recs = run_sweep(
        ["goal_at_start", "mirroring"],
        ["fileplug_hold"],
        tmp_path / "after",
        jobs=2,
        progress=False,
    )
    assert {r["status"] for r in recs} == {"ok"}, [r["note"] for r in recs]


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
    path = _plugin_file(tmp_path, name="cli_hold")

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
