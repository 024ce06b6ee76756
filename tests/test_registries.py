"""Scenario and metric registries refuse a name clash (a plug-in cannot change paper results)."""

from __future__ import annotations

import dataclasses
import importlib
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path

import dmpbench.metrics.registry as mreg
import dmpbench.scenarios.scenario as sreg
import numpy as np
import pytest

from dmpbench import plugins
from tests._plugin_site import install_fake_distribution
from tests._plugin_site import site as site  # the fixture, re-exported


@pytest.fixture
def scratch() -> Iterator[list[str]]:
    """Names a test registers; removed from both registries afterwards."""
    names: list[str] = []
    yield names
    for name in names:
        sreg.unregister(name)
        mreg.unregister(name)


# --------------------------------------------------------------------------- #
# scenarios
# --------------------------------------------------------------------------- #
def test_scenario_name_clash_raises_and_keeps_the_original() -> None:
    original = sreg.get("mirroring")
    impostor = dataclasses.replace(original, goal=tuple(g + 1.0 for g in original.goal))
    with pytest.raises(ValueError, match="scenario name 'mirroring' is already registered"):
        sreg.register(impostor)
    assert sreg.get("mirroring") is original


def test_registering_the_same_scenario_again_is_allowed(scratch: list[str]) -> None:
    original = sreg.get("mirroring")
    assert sreg.register(original) is original
    copy = dataclasses.replace(original)  # what a module reload creates: equal, not identical
    assert copy is not original
    sreg.register(copy)
    assert sreg.get("mirroring") == original


def test_scenario_equality_compares_numpy_extras(scratch: list[str]) -> None:
    def make(corner: list[float]) -> sreg.Scenario:
        extras = {"box": {"corner": np.array(corner)}, "tags": ("x",)}
        return sreg.Scenario("_test_np_extras", demo="vp", goal=(0.0, 0.0), dt=0.01, extras=extras)

    scratch.append("_test_np_extras")
    sreg.register(make([0.0, 1.0]))
    sreg.register(make([0.0, 1.0]))  # equal arrays: the same definition
    with pytest.raises(ValueError, match="'_test_np_extras'"):
        sreg.register(make([0.0, 2.0]))
    with pytest.raises(ValueError, match="'_test_np_extras'"):
        sreg.register(make([0.0, 1.0, 2.0]))


# --------------------------------------------------------------------------- #
# metrics
# --------------------------------------------------------------------------- #
def test_metric_name_clash_raises_naming_both_functions() -> None:
    original = mreg.get("goal_error")

    def goal_error(cell):  # a plug-in's function under a built-in name
        return 0.0

    with pytest.raises(ValueError, match="metric name 'goal_error' is already registered") as exc:
        mreg.metric("goal_error")(goal_error)
    msg = str(exc.value)
    assert "dmpbench.metrics.builtin.reaching.goal_error" in msg
    assert "test_metric_name_clash_raises_naming_both_functions.<locals>.goal_error" in msg
    assert mreg.get("goal_error") is original


def test_lambdas_with_one_qualified_name_still_clash(scratch: list[str]) -> None:
    scratch.append("_test_lambda")
    mreg.metric("_test_lambda")(lambda cell: 1.0)
    with pytest.raises(ValueError, match="'_test_lambda'"):
        mreg.metric("_test_lambda")(lambda cell: 2.0)


def test_metric_needs_a_name() -> None:
    with pytest.raises(ValueError, match="non-empty name"):
        mreg.metric("")


def test_re_registering_a_metric_function_is_allowed(
    scratch: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scratch.append("_test_reloaded")
    (tmp_path / "_dmpbench_test_metric_mod.py").write_text(
        textwrap.dedent(
            """
            from dmpbench.metrics.registry import metric

            @metric("_test_reloaded", "first", "m")
            def reloaded(cell):
                return 1.0
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        mod = importlib.import_module("_dmpbench_test_metric_mod")
        mreg.metric("_test_reloaded", "again", "m")(mod.reloaded)  # the identical function
        assert mreg.get("_test_reloaded").description == "again"
        mod = importlib.reload(mod)  # a new function object of the same module and name
        assert mreg.get("_test_reloaded").fn is mod.reloaded
    finally:
        sys.modules.pop("_dmpbench_test_metric_mod", None)


# --------------------------------------------------------------------------- #
# plug-ins: a clash is a broken plug-in, named, and the built-ins survive
# --------------------------------------------------------------------------- #
def test_plugin_clashing_with_builtins_is_reported_as_broken(site: Path) -> None:
    builtin_metric = mreg.get("goal_error")
    builtin_scenario = sreg.get("mirroring")
    install_fake_distribution(
        site,
        "fakeplug",
        {
            "dmpbench.scenarios": {"shadow_sc": "fakeplug_clash:MIRRORING"},
            "dmpbench.metrics": {
                "goal_error": "fakeplug_clash:my_goal_error",
                "shadow_mod": "fakeplug_clash_mod",
            },
        },
        {
            "fakeplug_clash": """
                from dmpbench.scenarios.scenario import Scenario

                MIRRORING = Scenario("mirroring", demo="vp", goal=(0.0, 0.0), dt=0.01)

                def my_goal_error(cell):
                    return 0.0
                """,
            "fakeplug_clash_mod": """
                from dmpbench.metrics.registry import metric

                @metric("mirroring")
                def mirroring(cell):
                    return 0.0
                """,
        },
    )
    with pytest.warns(plugins.PluginWarning):
        sreg.available()
        mreg.available()
    errors = {e.name: e for e in plugins.plugin_errors()}
    assert set(errors) == {"shadow_sc", "goal_error", "shadow_mod"}
    assert "scenario name 'mirroring' is already registered" in errors["shadow_sc"].error
    assert "metric name 'goal_error' is already registered" in errors["goal_error"].error
    assert "metric name 'mirroring' is already registered" in errors["shadow_mod"].error
    assert errors["goal_error"].group == "dmpbench.metrics"
    assert errors["shadow_sc"].group == "dmpbench.scenarios"
    assert mreg.get("goal_error") is builtin_metric
    assert mreg.get("mirroring").fn.__module__ == "dmpbench.metrics.builtin.shape"
    assert sreg.get("mirroring") is builtin_scenario


def test_rediscovering_plugin_scenarios_is_not_a_clash(site: Path) -> None:
    install_fake_distribution(
        site,
        "fakeplug",
        {"dmpbench.scenarios": {"fresh": "fakeplug_fresh:make"}},
        {
            "fakeplug_fresh": """
                from dmpbench.scenarios.scenario import Scenario

                def make():  # new, equal objects on every call
                    return [Scenario("fake_fresh", demo="vp", goal=(0.0, 1.0), dt=0.01)]
                """
        },
    )
    assert "fake_fresh" in sreg.available()
    plugins.reset()  # discovery runs again (tests, new installs)
    assert "fake_fresh" in sreg.available()
    assert plugins.plugin_errors() == []


# --------------------------------------------------------------------------- #
# the one registry type
# --------------------------------------------------------------------------- #
def test_every_registry_is_the_one_registry_type() -> None:
    from dmpbench.reports import cli
    from dmpbench.variants.registry import VARIANTS

    from dmpbench.registry import Registry

    for reg in (VARIANTS, sreg.SCENARIOS, mreg.METRICS, cli.COMMANDS):
        assert isinstance(reg, Registry)
    groups = [r.plugins.group for r in (VARIANTS, sreg.SCENARIOS, mreg.METRICS) if r.plugins]
    assert groups == ["dmpbench.variants", "dmpbench.scenarios", "dmpbench.metrics"]


def test_the_clash_rule_of_the_generic_registry() -> None:
    from dmpbench.registry import Registry

    @dataclasses.dataclass(frozen=True)
    class Thing:
        name: str
        value: object = 0

    reg: Registry[Thing] = Registry("thing")
    first = reg.register(Thing("a", np.array([1.0, 2.0])))
    reg.register(Thing("a", np.array([1.0, 2.0])))  # the same definition: replaces, no clash
    assert reg.get("a") is not first and reg.available() == ["a"]
    clash = r"thing name 'a' is already registered by Thing 'a'; cannot register Thing 'a' "
    with pytest.raises(ValueError, match=clash + r"under it \(they differ in: value\)"):
        reg.register(Thing("a", np.array([1.0, 3.0])))
    with pytest.raises(ValueError, match="unknown thing 'b'; available: a"):
        reg.get("b")
    with pytest.raises(ValueError, match="non-empty name"):
        reg.register(Thing(""))
    reg.unregister("a")
    assert "a" not in reg and reg.available() == []


def test_registry_sources_run_lazily_before_plugins() -> None:
    from dmpbench.registry import Registry

    @dataclasses.dataclass(frozen=True)
    class Thing:
        name: str

    calls: list[str | None] = []
    reg: Registry[Thing] = Registry("thing")
    reg.add_source(lambda name: calls.append(name) or reg.register(Thing("lazy")))
    assert reg.get("lazy").name == "lazy" and calls == ["lazy"]
    assert reg.get("lazy") and calls == ["lazy"]  # found: no source consulted
    assert reg.available() == ["lazy"] and calls == ["lazy", None]


def test_a_variant_clash_names_both_classes() -> None:
    from dmpbench import variants

    class ClassicalDMP(variants.Variant):  # an impostor under the built-in's name
        name = "dmp"

    with pytest.raises(ValueError, match="variant name 'dmp' is already registered by ") as exc:
        variants.register(ClassicalDMP)
    assert "dmpbench.variants.classical.dmp.ClassicalDMP" in str(exc.value)
    assert "<locals>.ClassicalDMP under it" in str(exc.value)
    assert variants.get("dmp").__module__ == "dmpbench.variants.classical.dmp"


def test_a_command_clash_raises_and_the_same_command_again_is_fine() -> None:
    from dmpbench.reports import cli

    run = cli.COMMANDS.get("run")
    assert cli.register_command(run) is run
    assert cli.register_command(dataclasses.replace(run)) is not None  # an equal definition
    with pytest.raises(ValueError, match="command name 'run' is already registered"):
        cli.register_command(dataclasses.replace(run, run=lambda args: 0))
    assert cli.COMMANDS.get("run").run is run.run
    with pytest.raises(ValueError, match="invalid command name"):
        cli.register_command(dataclasses.replace(run, name="two words"))


# --------------------------------------------------------------------------- #
# metrics describe themselves
# --------------------------------------------------------------------------- #
def test_metric_declarations_cover_sub_rows(scratch: list[str]) -> None:
    assert mreg.direction("goal_error.position") == "lower"
    assert mreg.direction("goal_error.reached") == "higher"
    assert mreg.direction("amplitude_ratio.overscaling") == "one"
    assert mreg.direction("mirroring.sign.x") == "higher"
    assert mreg.direction("peak_velocity_ratio.demo_peak") == "neutral"
    assert mreg.direction("no_such_metric.x") == "lower"  # not registered: an error
    scratch.append("_test_declared")
    subs = {"spread": "neutral", "spread.worst": "lower"}
    mreg.metric("_test_declared", "a score", "1", better="higher", sub_better=subs)(lambda c: 1.0)
    m = mreg.get("_test_declared")
    assert (m.better, m.timing, m.units) == ("higher", False, "1")
    assert [m.direction(s) for s in ("", "x", "spread", "spread.x", "spread.worst")] == [
        "higher", "higher", "neutral", "neutral", "lower",
    ]  # fmt: skip
    with pytest.raises(ValueError, match="unknown direction 'up'"):
        mreg.metric("_test_bad_direction", better="up")(lambda cell: 1.0)  # type: ignore[arg-type]
    assert "_test_bad_direction" not in mreg.METRICS


def test_plugin_metrics_declare_or_get_the_default(site: Path) -> None:
    install_fake_distribution(
        site,
        "fakeplug",
        {"dmpbench.metrics": {"mod": "fakeplug_declared", "plain": "fakeplug_declared:plain"}},
        {
            "fakeplug_declared": """
                from dmpbench.metrics import metric

                @metric("fake_score", "a score", "1", better="higher", timing=False)
                def score(cell):
                    return 1.0

                @metric("fake_seconds", "wall time", "s", timing=True)
                def seconds(cell):
                    return 1.0

                def plain(cell):
                    return 2.0
                """
        },
    )
    assert {"fake_score", "fake_seconds", "plain"} <= set(mreg.available())
    assert mreg.direction("fake_score") == "higher" and mreg.is_timing("fake_seconds.x")
    plain = mreg.get("plain")
    assert (plain.better, plain.timing, plain.units) == ("lower", False, "")


def test_the_command_line_lists_every_command_in_one_place() -> None:
    from dmpbench.reports import cli

    names = ["run", "list", "report", "reproduce", "check", "compare", "compile", "bench"]
    assert [c.name for c in cli.BUILTIN_COMMANDS] == names
    assert [c.name for c in cli.commands()][: len(names)] == names
    parser_commands = cli.build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    assert list(parser_commands)[: len(names)] == names
