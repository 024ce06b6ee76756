"""Lay the ``dmpbench`` package out as a tree of symlinks, importable from ``PYTHONPATH``.

The repository's folders are not laid out as the package (``variants/`` is
``dmpbench.variants``, ...): this builds the layout from
``[tool.setuptools.package-dir]`` of pyproject.toml (the root package's files linked
one by one, each sub-package's folder linked whole).  ``make typecheck`` runs mypy on
such a tree; ``dmpbench bench gate`` imports a worktree of the baseline's commit
through one (``worktree-setup`` in ``[tool.dmpbench.bench]``).

Usage: ``python .ci/package_tree.py DEST`` (relative to the repository root).
"""

from __future__ import annotations

import shutil
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def build_tree(dest: Path, root: Path = ROOT) -> str:
    """Lay the package of ``root`` out under ``dest``; return the top-level package name."""
    config = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]
    package_dir: dict[str, str] = config["package-dir"]
    (top,) = {name for name in package_dir if "." not in name}
    shutil.rmtree(dest, ignore_errors=True)
    (dest / top).mkdir(parents=True)
    for f in sorted((root / package_dir[top]).glob("*.py")):
        (dest / top / f.name).symlink_to(f)
    for name, folder in package_dir.items():
        if name != top:
            (dest / Path(*name.split("."))).symlink_to(root / folder, target_is_directory=True)
    return top


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    build_tree(ROOT / sys.argv[1])
