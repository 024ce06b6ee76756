"""``--resume`` never mixes code states: a real source edit in a copy of the package is refused.

The package is copied into a temporary ``site`` folder in its installed layout
(``dmpbench/``, ``dmpbench/variants/``, ...) and run as a subprocess with that
folder first on ``PYTHONPATH``.  With a ``pyproject.toml`` and ``git init``
next to it the copy is a git checkout (commit plus uncommitted changes); without
them it is an installed package (hash of the package sources).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from dmpbench.engine import provenance

import dmpbench
from dmpbench import engine, metrics, reports, scenarios, variants
from dmpbench.source import repository_root

ROOT = repository_root()
ARGS = ["run", "--scenario", "goal_at_start", "--variant", "dmp", "--quiet"]
EXIT_USAGE = 2


def _copy_package(site: Path) -> Path:
    """The package's sources in their installed layout under ``site``; returns ``site/dmpbench``."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    pkg = site / "dmpbench"
    shutil.copytree(Path(next(iter(dmpbench.__path__))), pkg, ignore=ignore)
    for name, mod in (
        ("variants", variants),
        ("scenarios", scenarios),
        ("engine", engine),
        ("metrics", metrics),
        ("reports", reports),
    ):
        shutil.copytree(Path(next(iter(mod.__path__))), pkg / name, ignore=ignore)
    return pkg


def _dmpbench(site: Path, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(site)}
    code = "import sys; from dmpbench.reports.cli import main; sys.exit(main())"
    return subprocess.run(
        [sys.executable, "-c", code, *ARGS, "--out", str(out), *extra],
        capture_output=True,
        text=True,
        env=env,
        cwd=site.parent,
        timeout=300,
        check=False,
    )


def _git(site: Path, *args: str) -> None:
    subprocess.run(
        ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-C", str(site), *args],
        capture_output=True,
        check=True,
    )


def _edit(pkg: Path) -> None:
    path = pkg / "variants" / "classical" / "dmp.py"
    path.write_text(path.read_text() + "\n# an edit after the first run\n")


@pytest.mark.skipif(ROOT is None or shutil.which("git") is None, reason="needs git")
def test_resume_after_editing_a_variant_in_a_git_checkout_is_refused(tmp_path: Path) -> None:
    site = tmp_path / "site"
    pkg = _copy_package(site)
    shutil.copyfile(ROOT / "pyproject.toml", site / "pyproject.toml")
    _git(site, "init", "-q")
    _git(site, "add", "-A")
    _git(site, "commit", "-q", "-m", "copy")
    out = tmp_path / "run"
    first = _dmpbench(site, out)
    assert first.returncode == 0, first.stderr
    results = (out / "results.csv").read_text()
    assert _dmpbench(site, out, "--resume").returncode == 0  # same code: resumes

    _edit(pkg)  # an uncommitted change
    res = _dmpbench(site, out, "--resume")
    assert res.returncode == EXIT_USAGE, res.stderr
    assert "cannot resume in" in res.stderr and "by other code at commit" in res.stderr
    assert "changed since: variants/classical/dmp.py" in res.stderr
    assert (out / "results.csv").read_text() == results  # nothing was touched

    _git(site, "commit", "-q", "-am", "edit")  # committed, the code still differs from the run's
    res = _dmpbench(site, out, "--resume")
    assert res.returncode == EXIT_USAGE and "variants/classical/dmp.py" in res.stderr
    assert "now commit" in res.stderr

    assert _dmpbench(site, out, "--overwrite").returncode == 0  # starting over works, then resumes
    assert _dmpbench(site, out, "--resume").returncode == 0
    code = (out / "code.json").read_text()
    assert '"source": "git"' in code and '"uncommitted": []' in code


def test_resume_after_editing_an_installed_package_is_refused(tmp_path: Path) -> None:
    site = tmp_path / "site"
    pkg = _copy_package(site)  # no pyproject.toml: not a checkout
    out = tmp_path / "run"
    assert _dmpbench(site, out).returncode == 0
    assert '"source": "files"' in (out / "code.json").read_text()
    _edit(pkg)
    res = _dmpbench(site, out, "--resume")
    assert res.returncode == EXIT_USAGE, res.stderr
    assert "by other code: changed since: variants/classical/dmp.py" in res.stderr


def test_code_state_hashes_like_git_and_names_changed_files() -> None:
    assert provenance.blob_hash(b"") == "e69de29bb2d1d6434b8b29ae775ad8c2e48c5391"
    old = {"variants/a.py": "1", "variants/b.py": "2"}
    new = {"variants/a.py": "1", "variants/b.py": "3", "metrics/c.py": "4"}
    assert provenance.changed_files(old, new) == ["metrics/c.py", "variants/b.py"]
    state = provenance.code_state()
    assert "variants/interface.py" in state.files and "engine/sweep.py" in state.files
    assert not any(name.startswith("reports/") for name in state.files)
    assert provenance.CodeState.from_dict(state.to_dict()) == state
