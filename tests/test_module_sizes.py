"""Every Python module of the repository is at most :data:`MAX_LINES` lines long.

A module that grows past it holds more than one responsibility: split it by
responsibility, with names that say what each part does.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 450


def _python_files() -> list[Path]:
    """The tracked and untracked-but-not-ignored ``.py`` files of the repository."""
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "*.py"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    return [ROOT / name for name in listed if (ROOT / name).is_file()]


def test_every_module_is_at_most_the_line_limit() -> None:
    files = _python_files()
    assert files, "git listed no Python files"
    long = {
        str(path.relative_to(ROOT)): n
        for path in files
        if (n := len(path.read_text().splitlines())) > MAX_LINES
    }
    assert long == {}, f"split these modules by responsibility (> {MAX_LINES} lines)"
