"""Where the compiled code lives, and what the machine-code cache's key covers.

Every compiled function is defined in a compiled source (:func:`jit.key_sources`: the
modules of ``variants/compiled``), reads globals only from compiled sources (a constant
is frozen into machine code), and the key hashes exactly those files: an edit of a Python
shell (a docstring of ``core/kernels.py``) keeps the machine code, an edit of a compiled
source selects a fresh cache.  Nothing here compiles.
"""

from __future__ import annotations

import ast
import importlib
import pkgutil
import shutil
import subprocess
import sys
import types
from pathlib import Path

import dmpbench.metrics.similarity  # noqa: F401  (defines nothing compiled, uses the metrics' recursions)
import pytest
from dmpbench.variants import compiled
from dmpbench.variants.compiled import entry_points, jit
from dmpbench.variants.compiled.layout import Layout

from dmpbench import variants  # noqa: F401  (imports every built-in variant)
from tests._compiled_cells import PAIRS

ROOT = Path(jit.__file__).resolve().parents[2]  # the dmpbench package root
PACKAGE = ROOT / "variants" / "compiled"
SOURCE_DIRS = ("dmpbench", "variants", "scenarios", "engine", "metrics", "reports")


def _key() -> set[Path]:
    return {p.resolve() for p in jit.key_sources()}


def _file(func: object) -> Path:
    return Path(func.py_func.__code__.co_filename).resolve()  # type: ignore[attr-defined]


def test_every_compiled_function_is_defined_in_a_compiled_source() -> None:
    outside = sorted(map(str, {_file(f) for f in jit.COMPILED} - _key()))
    assert outside == []
    assert len(jit.COMPILED) >= 50


def test_the_key_holds_no_python_shell() -> None:
    """Only modules of ``variants/compiled`` are hashed."""
    for path in jit.key_sources():
        rel = path.relative_to(ROOT).as_posix()
        assert rel.startswith("variants/compiled/"), rel
        assert path.name not in jit.INFRASTRUCTURE or path.parent != PACKAGE, rel


def _imports(tree: ast.Module, module: str) -> dict[str, str]:
    """``name -> module it is imported from`` for the ``from X import name`` of a module."""
    out = {}
    package = module.rsplit(".", 1)[0]
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            base = importlib.util.resolve_name("." * node.level + (node.module or ""), package)
            if node.level == 0:
                base = node.module or ""
            for alias in node.names:
                out[alias.asname or alias.name] = base
    return out


def _names(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _names(const)
    return names


def test_compiled_code_reads_globals_only_from_compiled_sources() -> None:
    """A constant or function a compiled function reads is frozen into (or linked with) its
    machine code, so it must be defined in a file of the key, not imported from a shell."""
    key = _key()
    wrong = []
    for f in jit.COMPILED:
        module = sys.modules[f.py_func.__module__]
        imported = _imports(ast.parse(Path(module.__file__).read_text()), module.__name__)
        for name in sorted(_names(f.py_func.__code__) & set(f.py_func.__globals__)):
            if isinstance(f.py_func.__globals__[name], types.ModuleType) or name not in imported:
                continue  # numpy, math; or defined in the compiled source itself
            origin = Path(importlib.import_module(imported[name]).__file__).resolve()
            if origin not in key:
                wrong.append(f"{f.py_func.__qualname__} reads {name} from {imported[name]}")
    assert wrong == []


def _copy(tmp_path: Path) -> Path:
    """A copy of the sources the key reads (``variants/``), as a package root."""
    root = tmp_path / "pkg"
    shutil.copytree(
        ROOT / "variants", root / "variants", ignore=shutil.ignore_patterns("__pycache__")
    )
    return root


@pytest.mark.parametrize(
    "shell",
    ["variants/core/kernels.py", "variants/dmp_pp/primitive.py", "variants/compiled/jit.py"],
)
def test_a_docstring_edit_of_a_shell_keeps_the_key(tmp_path: Path, shell: str) -> None:
    root = _copy(tmp_path)
    before = jit.sources_hash(root)
    assert before == jit.sources_hash()  # the copy hashes as the installed sources
    path = root / shell
    path.write_text('"""An edited docstring."""\n' + path.read_text())
    assert jit.sources_hash(root) == before


@pytest.mark.parametrize(
    "source", ["variants/compiled/basis.py", "variants/compiled/dmp_pp_cycle.py"]
)
def test_an_edit_of_a_compiled_source_changes_the_key(tmp_path: Path, source: str) -> None:
    root = _copy(tmp_path)
    before = jit.sources_hash(root)
    path = root / source
    path.write_text(path.read_text() + "\n# an edit\n")
    assert jit.sources_hash(root) != before
    (root / "variants" / "compiled" / "new_kernel.py").write_text("X = 1\n")
    path.write_text(path.read_text().removesuffix("\n# an edit\n"))
    assert jit.sources_hash(root) != before  # a new compiled module joins the key


def test_grep_for_numba_lists_only_the_compiled_package() -> None:
    """``grep -rl numba`` over the layers' files (every kind, not only Python) lists only
    the compiled core: the instruction-count tool (``dmpbench/bench``) names no JIT, the
    project's pyproject.toml does (docs/benchmarks.md §1)."""
    out = subprocess.run(
        ["grep", "-rl", "--exclude-dir=__pycache__", "numba", *SOURCE_DIRS],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    ).stdout.split()
    assert out, "grep found no compiled source"
    others = [p for p in out if not p.startswith("variants/compiled/")]
    assert others == []


# --------------------------------------------------------------------------- #
# the registry of entry points
# --------------------------------------------------------------------------- #
def _python_functions(module: types.ModuleType) -> list[types.FunctionType]:
    """The plain functions and methods (properties included) a module defines."""
    found: list[types.FunctionType] = []

    def add(obj: object) -> None:
        if isinstance(obj, (staticmethod, classmethod)):
            obj = obj.__func__
        if isinstance(obj, property):
            for f in (obj.fget, obj.fset):
                add(f)
        elif isinstance(obj, types.FunctionType) and obj.__module__ == module.__name__:
            found.append(obj)

    for obj in vars(module).values():
        add(obj)
        if isinstance(obj, type) and obj.__module__ == module.__name__:
            for attr in vars(obj).values():
                add(attr)
    return found


def test_every_compiled_function_called_from_python_is_an_entry_point() -> None:
    """A compiled function that Python code calls has registered signatures (so that
    ``dmpbench compile`` and ``warm`` load it); the others are called from compiled code."""
    entries = {id(e.function) for e in entry_points.ENTRY_POINTS}
    compiled = {id(f): f for f in jit.COMPILED}
    missing = set()
    for name, module in sorted(sys.modules.items()):
        if not name.startswith("dmpbench.") or name.startswith("dmpbench.bench"):
            continue
        for func in _python_functions(module):
            for ref in _names(func.__code__) & set(func.__globals__):
                target = func.__globals__[ref]
                if id(target) in compiled and id(target) not in entries:
                    missing.add(f"{func.__qualname__} ({name}) calls {ref}")
    assert sorted(missing) == []


def test_every_compiled_function_is_reached_from_an_entry_point() -> None:
    """The registry is complete: an entry point, or called by one (directly or not)."""
    by_name = {}
    for f in jit.COMPILED:
        by_name.setdefault((f.py_func.__module__, f.py_func.__name__), f)
    reached = {id(e.function) for e in entry_points.ENTRY_POINTS}
    todo = [e.function for e in entry_points.ENTRY_POINTS]
    while todo:
        f = todo.pop()
        for ref in _names(f.py_func.__code__) & set(f.py_func.__globals__):
            target = f.py_func.__globals__[ref]
            if any(target is g for g in jit.COMPILED) and id(target) not in reached:
                reached.add(id(target))
                todo.append(target)
    unreached = [
        f"{f.py_func.__module__}.{f.__name__}" for f in jit.COMPILED if id(f) not in reached
    ]
    assert unreached == []


def test_the_signatures_parse_and_name_their_module() -> None:
    assert len(entry_points.ENTRY_POINTS) >= 30
    for entry in entry_points.ENTRY_POINTS:
        assert entry.module.startswith("dmpbench.variants.compiled."), entry.name
        for types_ in entry.argument_types():
            assert len(types_) == entry.function.py_func.__code__.co_argcount, entry.name


def _entry_signatures() -> dict[str, set[tuple[object, ...]]]:
    return {e.name: set(e.function.signatures) for e in entry_points.ENTRY_POINTS}


@pytest.mark.parametrize(("scenario", "name"), PAIRS)
def test_the_cells_call_entry_points_only_with_their_signatures(scenario: str, name: str) -> None:
    """After :func:`warm` of every entry point, running the built-in variants' cells (and
    their metrics) adds no signature: the registered types are the ones Python passes."""
    from dmpbench.engine.cell import run_cell
    from dmpbench.metrics.registry import evaluate
    from dmpbench.scenarios.scenario import get

    entry_points.warm()
    declared = _entry_signatures()
    evaluate(run_cell(get(scenario), name))
    extra = {k: v - declared[k] for k, v in _entry_signatures().items() if v - declared[k]}
    assert extra == {}


# --------------------------------------------------------------------------- #
# packed layouts
# --------------------------------------------------------------------------- #
def _layouts() -> list[tuple[types.ModuleType, str, Layout]]:
    for info in pkgutil.iter_modules(compiled.__path__):
        importlib.import_module(f"{compiled.__name__}.{info.name}")
    found = []
    for mod_name, module in sorted(sys.modules.items()):
        if mod_name.startswith(f"{compiled.__name__}."):
            imported = _imports(ast.parse(Path(module.__file__).read_text()), mod_name)
            found += [
                (module, name, obj)
                for name, obj in vars(module).items()
                if isinstance(obj, Layout) and name not in imported  # declared here
            ]
    return found


def test_every_layout_constant_is_its_field_index() -> None:
    """The compiled module's constants (``V_GOAL``) are the layout's indices, name by name."""
    found = _layouts()
    assert {name for _, name, _ in found} >= {
        "VEC",
        "CFG",
        "KERN",
        "PHASE",
        "STATE",
        "ROWS",
    }
    for module, name, layout in found:
        for constant, index in layout.constants().items():
            assert getattr(module, constant) == index, f"{module.__name__}.{name}: {constant}"


def test_no_layout_constant_is_imported_outside_the_compiled_package() -> None:
    """Python code indexes a packed array by field name (``VEC.goal``), never by a constant:
    not imported (from the compiled module or a re-export), not read as a module's attribute
    (``cycle.V_GOAL``), and no star import of a compiled module brings them in."""
    constants = {c for _, _, layout in _layouts() for c in layout.constants()}
    assert constants
    wrong = []
    for folder in SOURCE_DIRS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.is_relative_to(PACKAGE):
                continue
            where = path.relative_to(ROOT).as_posix()
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ImportFrom):
                    if "compiled" in (node.module or "") and node.names[0].name == "*":
                        wrong.append(f"{where}: import *")
                    wrong += [f"{where}: {a.name}" for a in node.names if a.name in constants]
                elif isinstance(node, ast.Attribute) and node.attr in constants:
                    wrong.append(f"{where}: .{node.attr}")
    assert wrong == []


def test_a_layout_packs_by_name_and_names_what_is_wrong() -> None:
    layout = Layout("demo", ("k", "d"), "X_")
    assert layout.pack(d=2.0, k=1.0).tolist() == [1.0, 2.0]
    assert (layout.k, layout.d, len(layout)) == (0, 1, 2)
    assert layout.zeros(3).shape == (2, 3)
    with pytest.raises(ValueError, match=r"missing \['d'\], unknown \['q'\]"):
        layout.pack(k=1.0, q=0.0)
    with pytest.raises(AttributeError, match="layout demo has no field 'x'"):
        _ = layout.x
    with pytest.raises(ValueError, match="distinct identifiers"):
        Layout("bad", ("a", "a"), "B_")


def test_no_hand_kept_warm_up_remains() -> None:
    """Variants warm their entry points through the registry, not by calling them."""
    hits = []
    for folder in SOURCE_DIRS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            text = path.read_text()
            if "def warm_up(" in text or "\n_warm = " in text or "WARM_CELLS" in text:
                hits.append(path.relative_to(ROOT).as_posix())
    assert hits == []
