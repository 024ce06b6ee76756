"""Run mypy over the ``dmpbench`` package as it is installed (``make typecheck``).

mypy does not follow setuptools' editable-install import hooks, and the
repository's folders are not laid out as the package (``variants/`` is
``dmpbench.variants``, ...).  This builds the package's layout from
``[tool.setuptools.package-dir]`` as a tree of symlinks in ``build/typecheck``
(the root package's files linked one by one, each sub-package's folder linked
whole) and runs ``mypy -p dmpbench`` there with the ``[tool.mypy]`` settings of
``pyproject.toml``.  Extra arguments go to mypy.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TREE = ROOT / "build" / "typecheck"


def build_tree() -> str:
    """Lay the package out under :data:`TREE`; return the top-level package name."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    package_dir: dict[str, str] = config["package-dir"]
    (top,) = {name for name in package_dir if "." not in name}
    shutil.rmtree(TREE, ignore_errors=True)
    (TREE / top).mkdir(parents=True)
    for f in sorted((ROOT / package_dir[top]).glob("*.py")):
        (TREE / top / f.name).symlink_to(f)
    for name, folder in package_dir.items():
        if name != top:
            (TREE / Path(*name.split("."))).symlink_to(ROOT / folder, target_is_directory=True)
    return top


def main(argv: list[str]) -> int:
    top = build_tree()
    cmd = [sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"),
           "--cache-dir", str(ROOT / "build" / "mypy-cache")]  # fmt: skip
    return subprocess.call([*cmd, *argv, "-p", top], cwd=TREE)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
