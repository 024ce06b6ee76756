"""The package's import structure: one import name, layers pointing one way.

``dmpbench`` is assembled from the repository folders ``dmpbench/`` (the root),
``variants/``, ``scenarios/``, ``metrics/`` and ``reports/``; imports point one
way, variants <- scenarios <- metrics <- reports, and nothing imports a layer
under its bare folder name (``import variants``), which would load a second copy.
"""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ["variants", "scenarios", "metrics", "reports"]
#: Repository folder -> dotted package it is installed as.
PACKAGES = {"dmpbench": "dmpbench", **{layer: f"dmpbench.{layer}" for layer in LAYERS}}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT)
    parts = [PACKAGES[rel.parts[0]], *rel.parts[1:]]
    parts[-1] = parts[-1].removesuffix(".py")
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _package_files() -> list[Path]:
    return sorted(p for folder in PACKAGES for p in (ROOT / folder).rglob("*.py"))


def _imports(path: Path) -> set[str]:
    """Absolute dotted names imported by ``path`` (relative imports resolved)."""
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = importlib.util.resolve_name("." * node.level + base, package)
            names.add(base)
            names |= {f"{base}.{alias.name}" for alias in node.names}
    return names


def _layer(name: str) -> str | None:
    parts = name.split(".")
    if parts[0] == "dmpbench" and len(parts) > 1 and parts[1] in LAYERS:
        return parts[1]
    return None


@pytest.mark.parametrize("layer", LAYERS)
def test_a_layer_imports_only_layers_below_it(layer: str) -> None:
    above = set(LAYERS[LAYERS.index(layer) + 1 :])
    offenders = {}
    for path in sorted((ROOT / layer).rglob("*.py")):
        bad = sorted({n for n in _imports(path) if _layer(n) in above})
        if bad:
            offenders[str(path.relative_to(ROOT))] = bad
    assert not offenders, f"{layer} imports a layer above it: {offenders}"


def test_the_package_root_imports_no_layer() -> None:
    """``dmpbench/`` is the bottom: the layers import it, never the other way round."""
    offenders = {
        str(p.relative_to(ROOT)): sorted(n for n in _imports(p) if _layer(n))
        for p in sorted((ROOT / "dmpbench").rglob("*.py"))
        if any(_layer(n) for n in _imports(p))
    }
    assert not offenders, offenders


def _python_files() -> list[Path]:
    skip = {".venv", ".git", "build", "results"}
    return sorted(
        p
        for p in ROOT.rglob("*.py")
        if not (set(p.relative_to(ROOT).parts) & skip) and ".egg-info" not in str(p)
    )


def test_nothing_imports_a_layer_by_its_bare_folder_name() -> None:
    offenders: dict[str, list[str]] = {}
    for path in _python_files():
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                bad = [a.name for a in node.names if a.name.split(".")[0] in LAYERS]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                bad = [node.module] if node.module.split(".")[0] in LAYERS else []
            else:
                bad = []
            if bad:
                offenders.setdefault(str(path.relative_to(ROOT)), []).extend(bad)
    assert not offenders, f"import dmpbench.<layer>, not the bare folder: {offenders}"


@pytest.mark.parametrize("layer", LAYERS)
def test_a_layer_refuses_to_load_under_its_folder_name(layer: str) -> None:
    """From the repository root, ``import variants`` fails instead of loading a second copy."""
    proc = subprocess.run(
        [sys.executable, "-c", f"import {layer}"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode != 0
    assert f"import this package as 'dmpbench.{layer}'" in proc.stderr
