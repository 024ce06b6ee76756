"""What reports and the engine say of a variant is what its configured instance runs with.

``label``, ``capabilities``, ``stopping`` and ``requires`` may be computed per instance
(:class:`~dmpbench.variants.per_instance`): ``dmpbench list``, ``meta.json`` and the cell's
applicability test read them from an instance built with the cell's parameters, and the
class-level (declared) values of every built-in equal those of its default instance.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator

import numpy as np
import pytest
from dmpbench.engine.cell import run_cell
from dmpbench.engine.sweep import CellSpec, describe_variant
from dmpbench.reports.cli import main
from dmpbench.scenarios import scenario as sc
from dmpbench.variants.interface import (
    Changes,
    Demo,
    FloatArray,
    State,
    Variant,
    VariantWarning,
    per_instance,
)
from dmpbench.variants.pose.primitive import PoseVariant, position_stopping

from dmpbench import variants

ATTRIBUTES = ("label", "capabilities", "stopping", "requires")


class _Configurable(Variant):
    """A straight line whose label and via-point capability follow its ``via`` parameter."""

    name = "_test_configurable"

    @per_instance("declared label")
    def label(self) -> str:
        """Says whether via-points are on."""
        return f"line ({'via' if self.via else 'plain'})"

    @per_instance(frozenset({"online_goal"}))
    def capabilities(self) -> frozenset[str]:
        """``online_goal``, and ``via_points`` when ``via``."""
        return frozenset({"online_goal", "via_points"} if self.via else {"online_goal"})

    def __init__(self, via: bool = True) -> None:
        super().__init__()
        self.via = via

    def _fit(self, demo: Demo) -> None:
        pass

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        self._y0, self._g, self._t = y0, goal, 0.0
        return self._at(0.0)

    def _at(self, t: float) -> State:
        s = min(t / self._duration, 1.0)
        y = self._y0 + s * (self._g - self._y0)
        return State(t, s, y, np.zeros_like(y), np.zeros_like(y))

    def _step(self, dt: float, changes: Changes) -> State:
        if changes.goal is not None:
            self._g = changes.goal
        self._t += dt
        return self._at(self._t)


@pytest.fixture
def configurable() -> Iterator[str]:
    variants.register(_Configurable)
    yield _Configurable.name
    variants.unregister(_Configurable.name)


@pytest.mark.parametrize("name", variants.available())
def test_a_builtin_class_declares_what_its_default_instance_runs_with(name: str) -> None:
    cls, instance = variants.get(name), variants.create(name)
    for attr in ATTRIBUTES:
        assert getattr(cls, attr) == getattr(instance, attr), attr


def test_a_pose_variant_declares_the_stopping_rule_of_its_position_class() -> None:
    class FixedPose(PoseVariant):
        name = "_test_fixed_pose"
        position_class = variants.ClassicalDMP
        stopping = position_stopping(variants.ClassicalDMP)

    assert variants.ClassicalDMP.stopping.fixed_duration
    assert FixedPose.stopping == variants.ClassicalDMP.stopping == FixedPose().stopping
    assert variants.get("dmp_pose").stopping.fixed_duration  # was the converging default
    assert not variants.get("dmp_pp_pose").stopping.fixed_duration
    with pytest.raises(TypeError, match=r"declare stopping = position_stopping\(ClassicalDMP\)"):

        class Undeclared(PoseVariant):  # would report CONVERGE but run FIXED_DURATION
            position_class = variants.ClassicalDMP


def test_configured_reads_the_instance_and_falls_back_to_the_class(configurable: str) -> None:
    assert variants.configured(configurable).label == "line (via)"
    assert variants.configured(configurable, via=False).capabilities == {"online_goal"}
    assert variants.configured(configurable, speed=2.0) is _Configurable  # refused keyword


def test_list_shows_the_default_instance_values(
    configurable: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["list", "variants"]) == 0
    (line,) = [x for x in capsys.readouterr().out.splitlines() if configurable in x]
    assert "line (via)" in line and "declared label" not in line
    assert line.endswith("capabilities: online_goal, via_points")


def test_meta_lists_each_configuration_whose_capabilities_differ() -> None:
    open_, closed = (sc.get(f"perturbation_push_vp_{c}") for c in ("open", "closed"))
    entry = describe_variant("dmp", [CellSpec(open_, "dmp"), CellSpec(closed, "dmp")])
    assert entry["label"] == "DMP"
    assert entry["capabilities"] == ["measured_state", "online_goal"]
    assert [c["capabilities"] for c in entry["configurations"]] == [
        ["online_goal"],
        ["measured_state", "online_goal"],
    ]
    assert entry["configurations"][1]["params"]["phase_stopping"] > 0
    # one configuration (or several alike): label and capabilities only, as before
    same = describe_variant("dmp", [CellSpec(open_, "dmp"), CellSpec(open_, "vmp")])
    assert same == {"label": "DMP", "capabilities": ["online_goal"]}


def test_applicability_is_decided_on_the_configured_instance(configurable: str) -> None:
    scenario = sc.get("dynamic_via_points")  # needs online_goal and via_points
    assert run_cell(scenario, configurable).status == "ok"
    cell = run_cell(scenario, configurable, extra_params={"via": False})
    assert cell.status == "not_applicable"
    assert cell.note == (f"needs capability via_points (variant '{configurable}' has: online_goal)")
    assert cell.params == {"via": False}


def test_a_constructor_that_refuses_the_parameters_fails_the_cell(configurable: str) -> None:
    cell = run_cell(sc.get("dynamic_via_points"), configurable, extra_params={"speed": 2.0})
    assert cell.status == "failed" and "speed" in cell.note


class _DeclaredPose(_Configurable):
    """Declares ``orientation`` on the class, but its default instance steps positions."""

    name = "_test_declared_pose"

    @per_instance(frozenset({"orientation"}))
    def capabilities(self) -> frozenset[str]:
        """``online_goal`` only: the default instance is a position variant."""
        return frozenset({"online_goal"})


def test_reproduce_sorts_variants_by_what_their_default_instance_declares() -> None:
    from dmpbench.reports.cli.reproduce import paper_variants, pose_variants

    variants.register(_DeclaredPose)
    try:
        assert _DeclaredPose.name in paper_variants()
        assert _DeclaredPose.name not in pose_variants([])
    finally:
        variants.unregister(_DeclaredPose.name)


class _WarnsAtConstruction(_Configurable):
    """Warns (a VariantWarning) in its constructor."""

    name = "_test_warns_at_construction"

    def __init__(self, via: bool = True) -> None:
        super().__init__(via)
        warnings.warn("built with a caveat", VariantWarning, stacklevel=2)


def test_a_not_applicable_cell_keeps_its_constructor_warnings() -> None:
    variants.register(_WarnsAtConstruction)
    try:
        cell = run_cell(
            sc.get("dynamic_via_points"), _WarnsAtConstruction.name, extra_params={"via": False}
        )
    finally:
        variants.unregister(_WarnsAtConstruction.name)
    assert cell.status == "not_applicable"
    assert cell.info["warnings"] == [{"warning": "VariantWarning: built with a caveat", "count": 1}]
