"""Run mypy over the ``dmpbench`` package as it is installed (``make typecheck``).

mypy does not follow setuptools' editable-install import hooks, and the
repository's folders are not laid out as the package (``variants/`` is
``dmpbench.variants``, ...).  This builds the package's layout as a tree of
symlinks in ``build/typecheck`` (``.ci/package_tree.py``) and runs ``mypy -p dmpbench``
there with the ``[tool.mypy]`` settings of ``pyproject.toml``.  Extra arguments go to mypy.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import package_tree

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "build" / "typecheck"


def build_tree() -> str:
    """Lay the package out under :data:`TREE`; return the top-level package name."""
    return package_tree.build_tree(TREE, ROOT)


def main(argv: list[str]) -> int:
    top = build_tree()
    cmd = [sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"),
           "--cache-dir", str(ROOT / "build" / "mypy-cache")]  # fmt: skip
    return subprocess.call([*cmd, *argv, "-p", top], cwd=TREE)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
