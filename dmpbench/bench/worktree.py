"""Measure a recorded commit in the same run: a git worktree of it, counted like now.

When the environment of the committed baseline differs from this machine's, its counts
say nothing about this run.  The gate then checks out the baseline's commit into a
temporary worktree, runs the project's ``worktree-setup`` command there (for a layout
that needs one, e.g. a package assembled from several folders), and counts that tree
with this interpreter, its ``worktree-pythonpath`` entries first on ``PYTHONPATH``.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .client import cache_dir
from .config import BenchConfig
from .config import load as load_config
from .runner import BenchError, Target, count, run_env

#: Where the baseline commits are checked out.
WORKTREES = cache_dir() / "baseline-worktrees"


def git(root: Path, *args: str) -> str:
    """Run git in ``root``; its stdout (stripped).

    Raises
    ------
    BenchError
        If git fails.
    """
    proc = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise BenchError(f"git {' '.join(args)} failed in {root}: {proc.stderr.strip()}")
    return proc.stdout.strip()


def head_commit(root: Path) -> tuple[str | None, bool]:
    """The commit checked out at ``root`` and whether the tree has uncommitted changes."""
    try:
        commit = git(root, "rev-parse", "HEAD")
        dirty = bool(git(root, "status", "--porcelain", "--untracked-files=no"))
    except (BenchError, FileNotFoundError):
        return None, True
    return commit, dirty


def measure_commit(
    cfg: BenchConfig, commit: str, *, extra_pytest: Sequence[str] = ()
) -> dict[str, Any]:
    """Count ``commit``'s benchmarks in a temporary worktree (removed afterwards).

    Raises
    ------
    BenchError
        If the commit is not in the repository or its set-up or run fails.
    """
    git(cfg.root, "cat-file", "-e", f"{commit}^{{commit}}")
    # A fixed place per commit: numba's cache is keyed by the source files' paths, so a
    # second measurement of the same commit on this machine compiles nothing.
    tree = WORKTREES / commit[:16]
    if tree.exists():
        subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=cfg.root)
        shutil.rmtree(tree, ignore_errors=True)
    git(cfg.root, "worktree", "prune")
    tree.parent.mkdir(parents=True, exist_ok=True)
    git(cfg.root, "worktree", "add", "--detach", str(tree), commit)
    try:
        old = load_config(tree)  # the commit's own settings (paths, calls, packages)
        target = Target(tree, tuple(tree / p for p in old.worktree_pythonpath))
        if old.worktree_setup:
            setup = [a.replace("{python}", target.python) for a in old.worktree_setup]
            proc = subprocess.run(setup, cwd=tree, env=run_env(old, target), check=False)
            if proc.returncode != 0:
                raise BenchError(f"worktree-setup failed in {tree}: {old.worktree_setup}")
        counts = count(old, target, extra_pytest=extra_pytest)
    finally:
        subprocess.run(
            ["git", "worktree", "remove", "--force", str(tree)], cwd=cfg.root, check=False
        )
        shutil.rmtree(tree, ignore_errors=True)
    counts["commit"] = commit
    counts["dirty"] = False
    return counts
