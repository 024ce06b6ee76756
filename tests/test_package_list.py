"""pyproject.toml lists every sub-package, so the wheel cannot silently drop one.

setuptools installs only the packages named in ``[tool.setuptools] packages``; an editable
install finds the others anyway, so a forgotten sub-package would break only a real
installation.  This fast check compares that list with the folders on disk.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _setuptools() -> dict[str, object]:
    with (ROOT / "pyproject.toml").open("rb") as f:
        return dict(tomllib.load(f)["tool"]["setuptools"])


def package_dirs() -> dict[str, str]:
    """Every listed import package -> its repository folder (through ``package-dir``)."""
    table = _setuptools()
    roots: dict[str, str] = dict(table["package-dir"])  # type: ignore[arg-type]
    out = {}
    for name in table["packages"]:  # type: ignore[attr-defined]
        parent = max((r for r in roots if name == r or name.startswith(r + ".")), key=len)
        rest = name[len(parent) :].lstrip(".").replace(".", "/")
        out[name] = f"{roots[parent]}/{rest}".rstrip("/")
    return out


def _folders_with_init() -> dict[str, str]:
    """Every folder below a ``package-dir`` root that holds an ``__init__.py``, by import name."""
    roots: dict[str, str] = dict(_setuptools()["package-dir"])  # type: ignore[arg-type]
    found = {}
    for name, folder in roots.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder)
            if "__pycache__" in rel.parts:
                continue
            found[".".join((name, *rel.parts))] = init.parent.relative_to(ROOT).as_posix()
    return found


def test_every_package_folder_is_listed_in_pyproject() -> None:
    listed = package_dirs()
    on_disk = _folders_with_init()
    assert sorted(set(on_disk) - set(listed)) == [], "add these to [tool.setuptools] packages"
    assert sorted(set(listed) - set(on_disk)) == [], "listed packages without an __init__.py"
    assert listed == on_disk
