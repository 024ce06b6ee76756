"""No module of dmpbench reaches into another module's private names.

A leading underscore says "only this module uses it"; a helper another module needs
gets a public name in the module that owns it (one definition, reused).  Checked
statically over every source file: ``from M import _name`` and ``m._name`` where
``m`` is a dmpbench module bound by an import.  A package's ``__init__`` importing
from its own sub-modules is its structure, not a reach into another module.
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("variants", "scenarios", "engine", "metrics", "reports")
#: Repository folder -> dotted package it is installed as.
PACKAGES = {"dmpbench": "dmpbench", **{layer: f"dmpbench.{layer}" for layer in LAYERS}}
#: ``(module, imported name)`` pairs allowed anyway, each with its reason.
ALLOWED: dict[tuple[str, str], str] = {}


def _modules() -> dict[str, Path]:
    out = {}
    for folder, package in PACKAGES.items():
        for path in (ROOT / folder).rglob("*.py"):
            parts = [package, *path.relative_to(ROOT / folder).parts]
            parts[-1] = parts[-1].removesuffix(".py")
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def private_uses(module: str, path: Path, modules: set[str]) -> list[str]:
    """``"<line>: <what>"`` for each private name of another module that ``path`` uses."""
    is_init = path.name == "__init__.py"
    package = module if is_init else module.rpartition(".")[0]
    tree = ast.parse(path.read_text(), filename=str(path))
    bound: set[str] = set()  # local names of imported dmpbench modules
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in modules and alias.asname:
                    bound.add(alias.asname)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = importlib.util.resolve_name("." * node.level + base, package)
            own = is_init and base.startswith(module + ".")
            for alias in node.names:
                if f"{base}.{alias.name}" in modules:
                    bound.add(alias.asname or alias.name)
                elif base not in modules or own or (base, alias.name) in ALLOWED:
                    continue
                elif _private(alias.name):
                    found.append(f"{node.lineno}: from {base} import {alias.name}")
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in bound
            and _private(node.attr)
        ):
            found.append(f"{node.lineno}: {node.value.id}.{node.attr}")
    return found


def test_no_module_imports_a_private_name_of_another() -> None:
    modules = _modules()
    bad = [
        f"{path.relative_to(ROOT)}:{use}"
        for module, path in sorted(modules.items())
        for use in private_uses(module, path, set(modules))
    ]
    assert bad == [], "give these helpers a public name in the module that owns them"


def test_the_scan_finds_a_private_import(tmp_path: Path) -> None:
    src = tmp_path / "mod.py"
    src.write_text(
        "from .tables import _helper, public\nfrom . import store as st\nx = st._inner + st.outer\n"
    )
    modules = {"dmpbench.reports.tables", "dmpbench.reports.store", "dmpbench.reports.mod"}
    assert private_uses("dmpbench.reports.mod", src, modules) == [
        "1: from dmpbench.reports.tables import _helper",
        "3: st._inner",
    ]


def test_a_package_may_import_its_own_sub_modules_private_names(tmp_path: Path) -> None:
    init = tmp_path / "__init__.py"
    init.write_text("from .style import _save\nfrom ..tables import _other\n")
    modules = {
        "dmpbench.reports.figures",
        "dmpbench.reports.figures.style",
        "dmpbench.reports.tables",
    }
    assert private_uses("dmpbench.reports.figures", init, modules) == [
        "2: from dmpbench.reports.tables import _other"
    ]
