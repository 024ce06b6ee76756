"""The examples in the package's docstrings run (``doctest`` over every module of dmpbench).

pytest's ``--doctest-modules`` collects files by path and, in importlib mode, would
import ``variants/x.py`` as ``variants.x`` (which the folders refuse); here every
module is imported by its package name instead, from the packages that
``pyproject.toml`` declares, and ``doctest`` runs over it.
"""

from __future__ import annotations

import doctest
import importlib
import io
import pkgutil
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
#: Modules whose examples are known to be out of date (fix the docstring, then drop the entry).
KNOWN_FAILURES: dict[str, str] = {}


def _modules() -> list[str]:
    names = set(PACKAGES)
    for package in PACKAGES:
        # each package's own folder (an editable install maps every package to its folder)
        path = importlib.import_module(package).__path__
        names |= {m.name for m in pkgutil.walk_packages(path, f"{package}.")}
    # a ``__main__`` module runs its command on import; it holds no examples
    return sorted(n for n in names if not n.endswith(".__main__"))


MODULES = _modules()


def test_every_package_folder_is_walked() -> None:
    expected = {"dmpbench.source", "dmpbench.variants.dmp_pp.primitive", "dmpbench.reports.cli"}
    assert expected <= set(MODULES)


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(m, marks=pytest.mark.xfail(reason=KNOWN_FAILURES[m]))
        if m in KNOWN_FAILURES
        else m
        for m in MODULES
    ],
)
def test_docstring_examples(name: str) -> None:
    module = importlib.import_module(name)
    out = io.StringIO()
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    for test in doctest.DocTestFinder().find(module, name):
        runner.run(test, out=out.write)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, out.getvalue()
