"""Print pip constraints pinning every declared dependency of pyproject.toml to its lower bound.

``make test-min`` installs dmpbench with these constraints into ``.venv-min``,
so that the tests run against exactly the oldest versions ``pyproject.toml``
claims to support (``name>=X`` becomes ``name==X``; ``name==X`` stays).
A requirement without a lower bound is an error: every dependency must
declare the oldest version it is known to work with.  Only the project's
direct dependencies are pinned; what they pull in resolves as usual.

Usage::

    python .ci/lower_bounds.py [--extras dev,lasa,dask] [pyproject.toml] > constraints.txt
"""

from __future__ import annotations

import argparse
import re
import sys
import tomllib
from pathlib import Path

#: ``name[extras] (>=|==) version`` with optional further clauses and an environment marker.
_REQ = re.compile(
    r"^\s*(?P<name>[A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[[^\]]*\])?\s*(?P<spec>[^;]*)(?:;.*)?$"
)
_UNBOUNDED = {"wheel"}  # build helpers whose version does not matter to the tests


def lower_bound(requirement: str) -> str | None:
    """``name==X`` for ``name>=X`` or ``name==X`` (extras and other clauses dropped)."""
    m = _REQ.match(requirement)
    if m is None:
        raise ValueError(f"cannot parse requirement {requirement!r}")
    name = m["name"]
    for clause in filter(None, (c.strip() for c in m["spec"].split(","))):
        op, version = re.match(r"(>=|==|~=|<=|<|>|!=)\s*(\S+)", clause).groups()  # type: ignore[union-attr]
        if op in (">=", "==", "~="):
            return f"{name}=={version}"
    if name.lower() in _UNBOUNDED:
        return None
    raise ValueError(f"requirement {requirement!r} declares no lower bound")


def constraints(pyproject: Path, extras: list[str]) -> list[str]:
    project = tomllib.loads(pyproject.read_text())["project"]
    reqs = list(project.get("dependencies", []))
    optional = project.get("optional-dependencies", {})
    for extra in extras:
        if extra not in optional:
            raise ValueError(f"no extra {extra!r} in {pyproject}")
        reqs += optional[extra]
    pins = [p for p in map(lower_bound, reqs) if p is not None]
    return list(dict.fromkeys(pins))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pyproject", nargs="?", type=Path, default=Path("pyproject.toml"))
    parser.add_argument("--extras", default="", help="comma-separated extras to include")
    args = parser.parse_args(argv)
    extras = [e for e in args.extras.split(",") if e]
    try:
        print("\n".join(constraints(args.pyproject, extras)))
    except (ValueError, OSError) as exc:
        print(f"lower_bounds: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
