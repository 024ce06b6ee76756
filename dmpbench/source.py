"""Where dmpbench runs from: the repository checkout holding its sources, if any.

The package's root folder ``dmpbench/`` sits at the top of the repository, next
to ``pyproject.toml`` and the committed reports in ``results/``.  An editable
install (``pip install -e .``, what ``make install`` does) imports this file
from there; a wheel installs it into ``site-packages``, where there is no
repository and :func:`repository_root` returns None.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

#: The distribution name a repository's ``pyproject.toml`` must declare.
DISTRIBUTION = "dmpbench"


def repository_root() -> Path | None:
    """The root of the source checkout this package is imported from, or None.

    Returns
    -------
    pathlib.Path or None
        The folder holding ``pyproject.toml`` (with ``[project] name = "dmpbench"``)
        next to the ``dmpbench/`` package folder; None for an installed wheel.

    Examples
    --------
    >>> root = repository_root()
    >>> root is None or (root / "pyproject.toml").is_file()
    True
    """
    candidate = Path(__file__).resolve().parent.parent
    pyproject = candidate / "pyproject.toml"
    if not pyproject.is_file():
        return None
    try:
        name = tomllib.loads(pyproject.read_text()).get("project", {}).get("name")
    except (OSError, tomllib.TOMLDecodeError):
        return None
    return candidate if name == DISTRIBUTION else None


def committed_results_dir(suite: str) -> Path | None:
    """``<repository>/results/<suite>``: where ``dmpbench reproduce`` writes by default.

    Parameters
    ----------
    suite : str
        The reproduced suite (``"paper"``, ``"pose"``, ``"lasa"``).

    Returns
    -------
    pathlib.Path or None
        None when not running from a source checkout (pass ``--out`` then).
    """
    root = repository_root()
    return None if root is None else root / "results" / suite
