"""Measure a recorded commit in the same run: a git worktree of it, counted like now.

When the environment of the committed baseline differs from this machine's, its counts
say nothing about this run.  The gate then checks out the baseline's commit into a
worktree, runs the project's ``worktree-setup`` command there (for a layout
that needs one, e.g. a package assembled from several folders), and counts that tree
with this interpreter, its ``worktree-pythonpath`` entries first on ``PYTHONPATH`` and
the current directory off ``sys.path`` (``PYTHONSAFEPATH``), so that a folder of the
worktree named like the package cannot shadow the path.  The modules named in
``worktree-check`` must then import from the worktree: otherwise (an editable install
of the current checkout found first, say) the run would count the current code.  The
environment of that count is this run's (:func:`commit_settings`).
"""

from __future__ import annotations

import fcntl
import shutil
import subprocess
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

from .client import cache_dir
from .config import BenchConfig
from .config import load as load_config
from .runner import BenchError, Target, count, run_env


def worktrees() -> Path:
    """Where the baseline commits are checked out (one folder per commit, kept)."""
    return cache_dir() / "baseline-worktrees"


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
    """Count ``commit``'s benchmarks in a worktree of it, with this interpreter.

    The worktree is kept under :func:`worktrees` for the next measurement of the same
    commit (a JIT compiler's on-disk cache, keyed by the source files' paths or contents,
    then compiles nothing the second time); a lock file keeps two gates measuring the same
    commit at once from sharing it.  The project may sit in a sub-folder of its repository.

    Raises
    ------
    BenchError
        If the commit is not in the repository (a shallow clone: fetch the history), if
        its set-up or run fails, or if the run imported code from outside the worktree.
    """
    try:
        git(cfg.root, "cat-file", "-e", f"{commit}^{{commit}}")
    except BenchError:
        raise BenchError(
            f"the baseline's commit {commit[:12]} is not in this repository (a shallow clone? "
            "fetch the history, e.g. actions/checkout with fetch-depth: 0)"
        ) from None
    prefix = git(cfg.root, "rev-parse", "--show-prefix")
    tree = worktrees() / commit[:16]
    tree.parent.mkdir(parents=True, exist_ok=True)
    with _locked(tree.with_suffix(".lock")):
        if not _is_checkout(tree, commit):
            if tree.exists():
                subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=cfg.root)
                shutil.rmtree(tree, ignore_errors=True)
            git(cfg.root, "worktree", "prune")
            git(cfg.root, "worktree", "add", "--detach", str(tree), commit)
        project = tree / prefix
        old = commit_settings(cfg, project)
        target = Target(project, tuple(project / p for p in old.worktree_pythonpath), safe=True)
        if old.worktree_setup:
            setup = [a.replace("{python}", target.python) for a in old.worktree_setup]
            proc = subprocess.run(setup, cwd=project, env=run_env(old, target), check=False)
            if proc.returncode != 0:
                raise BenchError(f"worktree-setup failed in {project}: {old.worktree_setup}")
        if old.worktree_check:
            _check_imports(old, target, tree)
        counts = count(old, target, extra_pytest=extra_pytest)
    counts["commit"] = commit
    counts["dirty"] = False
    return counts


def commit_settings(cfg: BenchConfig, project: Path) -> BenchConfig:
    """The settings to count a worktree of a recorded commit with, in this run's environment.

    What runs is the commit's own (``paths``, ``pytest-args``, ``calls``, the
    ``worktree-*`` keys of its pyproject.toml); the environment is this run's
    (``packages``, ``run-env``, ``unset-env`` of ``cfg``), so that both sides of the
    comparison are counted alike even when the commit configured them otherwise or
    not at all.  Keys the commit's file has that this version does not know are ignored
    (an older spelling of a setting this run takes from ``cfg``).
    """
    old = load_config(project, strict=False)
    return replace(old, packages=cfg.packages, run_env=cfg.run_env, unset_env=cfg.unset_env)


def _is_checkout(tree: Path, commit: str) -> bool:
    if not (tree / ".git").exists():
        return False
    try:
        return git(tree, "rev-parse", "HEAD") == commit and not git(
            tree, "status", "--porcelain", "--untracked-files=no"
        )
    except BenchError:
        return False


def _check_imports(cfg: BenchConfig, target: Target, tree: Path) -> None:
    """The ``worktree-check`` modules must import from the worktree, not from elsewhere."""
    code = "import importlib, sys; print(importlib.import_module(sys.argv[1]).__file__)"
    for module in cfg.worktree_check:
        proc = subprocess.run(
            [target.python, "-c", code, module],
            cwd=target.cwd,
            env=run_env(cfg, target),
            capture_output=True,
            text=True,
            check=False,
        )
        where = Path(proc.stdout.strip()).resolve() if proc.returncode == 0 else None
        if where is None or not where.is_relative_to(tree.resolve()):
            raise BenchError(
                f"in the worktree of the baseline's commit, {module} imports from "
                f"{where or proc.stderr.strip()}, not from {tree}: the measurement would "
                "count other code (check worktree-setup and worktree-pythonpath)"
            )


@contextmanager
def _locked(path: Path) -> Iterator[None]:
    with path.open("a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
