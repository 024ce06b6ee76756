"""The package's import structure: one import name, layers pointing one way, no cycles.

``dmpbench`` is assembled from the repository folders ``dmpbench/`` (the root),
``variants/``, ``scenarios/``, ``engine/``, ``metrics/`` and ``reports/``; imports point
one way, variants <- scenarios <- engine <- metrics <- reports, the modules' import graph is
acyclic, and nothing imports a layer under its bare folder name (``import
variants``), which would load a second copy.
"""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ["variants", "scenarios", "engine", "metrics", "reports"]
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


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports, from every import statement in its file.

    Imports inside functions and under ``if TYPE_CHECKING:`` count: a lazy import
    is still a dependency, and a cycle through one is a cycle in the design
    (it only moves the failure from import time to call time).  ``from P import
    name`` depends on the module ``P.name`` when that is a module, else on ``P``
    itself.  The implicit import of a module's parent packages is not an edge:
    a package's ``__init__`` importing its submodules is its structure.
    """
    files = {_module_name(p): p for p in _package_files()}
    graph: dict[str, set[str]] = {}
    for module, path in files.items():
        package = module if path.name == "__init__.py" else module.rpartition(".")[0]
        edges: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                edges |= {alias.name for alias in node.names if alias.name in files}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = importlib.util.resolve_name("." * node.level + base, package)
                for alias in node.names:
                    if f"{base}.{alias.name}" in files:
                        edges.add(f"{base}.{alias.name}")
                    elif base in files:
                        edges.add(base)
        graph[module] = edges - {module}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle ``[a, b, ..., a]`` of ``graph``, or ``[]`` when it is acyclic."""
    done: set[str] = set()
    path: list[str] = []
    on_path: set[str] = set()

    def visit(node: str) -> list[str]:
        path.append(node)
        on_path.add(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt in on_path:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in done and (cycle := visit(nxt)):
                return cycle
        on_path.discard(path.pop())
        done.add(node)
        return []

    for start in sorted(graph):
        if start not in done and (cycle := visit(start)):
            return cycle
    return []


def test_the_module_import_graph_is_acyclic() -> None:
    """No two package modules import each other, directly or through others, even lazily."""
    graph = import_graph()
    assert "dmpbench.variants.registry" in graph["dmpbench.variants"]  # the graph sees edges
    cycle = find_cycle(graph)
    assert not cycle, "import cycle: " + " -> ".join(cycle)


def test_the_cycle_finder_finds_cycles() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) == []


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
    venvs = {cfg.parent.name for cfg in ROOT.glob("*/pyvenv.cfg")}  # .venv and the like
    skip = {".venv", ".git", "build", "results", *venvs}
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
