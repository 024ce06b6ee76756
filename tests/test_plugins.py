"""Plug-ins: entry-point discovery, broken plug-ins and plug-in files."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import dmpbench.metrics.registry as mreg
import dmpbench.scenarios.scenario as sreg
import pytest

from dmpbench import plugins, variants
from dmpbench import plugins as loader
from tests._plugin_site import GOOD_VARIANT, install_fake_distribution, plugin_file
from tests._plugin_site import site as site  # the fixture, re-exported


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
def test_load_plugin_file_registers_and_is_idempotent(site: Path, tmp_path: Path) -> None:
    path = plugin_file(tmp_path)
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
    plugins.load_plugin_file(plugin_file(tmp_path))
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
    plugins.load_plugin_file(plugin_file(tmp_path))
    recs = run_sweep(
        ["goal_at_start", "mirroring"],
        ["fileplug_hold"],
        tmp_path / "after",
        jobs=2,
        progress=False,
    )
    assert {r["status"] for r in recs} == {"ok"}, [r["note"] for r in recs]
