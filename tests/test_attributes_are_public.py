"""No object of dmpbench reaches into another object's private attributes.

A leading underscore on an attribute says "only this object (its class) uses it": what
another object needs gets a public name (or a documented method) on the class that owns
it.  Checked statically over every source file: ``obj._name`` is refused unless ``obj``
is ``self``, ``cls`` or ``super()``.  Dunder names (``__dict__``) are public protocol.
:mod:`tests.test_imports_are_public` checks the same for module-level names.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("dmpbench", "variants", "scenarios", "engine", "metrics", "reports")
#: ``(file, expression)`` uses allowed anyway, each with its reason.
ALLOWED: dict[tuple[str, str], str] = {
    ("engine/workers.py", "os._exit"): "the standard library's exit without clean-up",
    ("variants/compiled/cache.py", "dispatcher._cache"): (
        "numba offers no public way to give a dispatcher its on-disk cache"
    ),
    ("variants/compiled/layout.py", "view._getvalue"): (
        "numba's struct proxies (cgutils.Structure) return their value only by _getvalue()"
    ),
}
_OWN = ("self", "cls")


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _own(node: ast.expr) -> bool:
    """``self``, ``cls`` or ``super()``: the object whose class defines the attribute."""
    if isinstance(node, ast.Name):
        return node.id in _OWN
    return (
        isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "super"
    )


def private_attributes(source: str, filename: str = "<source>") -> list[str]:
    """``"<line>: <expression>"`` for each private attribute of another object in ``source``."""
    found = []
    for node in ast.walk(ast.parse(source, filename=filename)):
        if isinstance(node, ast.Attribute) and _private(node.attr) and not _own(node.value):
            found.append((node.lineno, ast.unparse(node)))
    return [f"{line}: {expr}" for line, expr in sorted(found)]


def _sources() -> list[Path]:
    return sorted(p for folder in FOLDERS for p in (ROOT / folder).rglob("*.py"))


def test_no_object_uses_a_private_attribute_of_another() -> None:
    bad, used = [], set()
    for path in _sources():
        rel = path.relative_to(ROOT).as_posix()
        for use in private_attributes(path.read_text(), rel):
            expr = use.split(": ", 1)[1]
            if (rel, expr) in ALLOWED:
                used.add((rel, expr))
            else:
                bad.append(f"{rel}:{use}")
    assert bad == [], "give these a public name (or method) on the class that owns them"
    assert used == set(ALLOWED), f"allowed but no longer used: {sorted(set(ALLOWED) - used)}"


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("self._x = 1\ncls._y\nsuper()._z()\nobj.__dict__\n", []),
        ("other._q0\n", ["1: other._q0"]),
        ("self.inner._state = s\n", ["1: self.inner._state"]),
        ("f(x)._data.get(1)\n", ["1: f(x)._data"]),
        ("def m(self):\n    return [o._k for o in self.items]\n", ["2: o._k"]),
    ],
)
def test_the_scan_tells_own_from_other_objects(source: str, expected: list[str]) -> None:
    assert private_attributes(source) == expected
