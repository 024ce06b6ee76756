"""Provenance of a sweep: the code state (git commit, source hash), package versions, machine.

:func:`code_state` identifies the code that computes the cells: a content hash
of every file of the packages that compute them (``dmpbench`` root files,
``dmpbench.variants``, ``dmpbench.scenarios``, ``dmpbench.metrics``).  In a git
checkout (:func:`dmpbench.source.repository_root`) the files are the tracked and
untracked-but-not-ignored ones, and the state also records the commit and the
files with uncommitted changes; elsewhere (an installed wheel) every file of
the installed packages is hashed.  Each file is hashed like ``git hash-object``,
so a committed file and the same uncommitted content hash alike: the state is
the committed sources plus the uncommitted changes, whichever commit holds them.
"""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from dmpbench import blas

#: (label, import name, recursive) of the packages whose sources compute the cells;
#: ``dmpbench.reports`` only reads results and is left out.
SOURCE_PACKAGES: tuple[tuple[str, str, bool], ...] = (
    ("dmpbench", "dmpbench", False),
    ("variants", "dmpbench.variants", True),
    ("scenarios", "dmpbench.scenarios", True),
    ("engine", "dmpbench.engine", True),
    ("metrics", "dmpbench.metrics", True),
)
#: The peer libraries behind the ``peers`` extra's variants (dmpbench.variants.peers).
PEER_DISTRIBUTIONS = ("movement-primitives", "pytransform3d", "pydmps")
#: Files never hashed (byte code, caches).
_SKIP_PARTS = frozenset({"__pycache__", ".pytest_cache", ".ruff_cache"})
_SKIP_SUFFIXES = (".pyc", ".pyo", ".tmp")


@dataclass(frozen=True)
class CodeState:
    """The code computing a sweep.

    Attributes
    ----------
    id : str
        Hash (16 hex digits) of :attr:`files`: equal ids, equal sources.
    files : dict of str to str
        Source file (``variants/classical/dmp.py``, ``dmpbench/__init__.py``, ...) to its
        git blob hash of the content read.
    source : {"git", "files"}
        Where the file list came from: a git checkout, or the installed packages.
    git_commit : str or None
        ``HEAD`` of the checkout.
    uncommitted : tuple of str
        Source files that differ from ``HEAD`` (modified, added, deleted, untracked).
    """

    id: str
    files: dict[str, str] = field(default_factory=dict)
    source: str = "files"
    git_commit: str | None = None
    uncommitted: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``code.json`` of a run directory)."""
        return {
            "id": self.id,
            "source": self.source,
            "git_commit": self.git_commit,
            "uncommitted": list(self.uncommitted),
            "files": dict(self.files),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CodeState:
        """Inverse of :meth:`to_dict`."""
        return cls(
            id=str(data["id"]),
            files={str(k): str(v) for k, v in dict(data.get("files", {})).items()},
            source=str(data.get("source", "files")),
            git_commit=data.get("git_commit"),
            uncommitted=tuple(data.get("uncommitted", ())),
        )


def blob_hash(data: bytes) -> str:
    """The git blob id of ``data`` (``git hash-object``)."""
    return hashlib.sha1(b"blob %d\0" % len(data) + data, usedforsecurity=False).hexdigest()


def _package_dirs() -> list[tuple[str, Path, bool]]:
    import importlib

    out = []
    for label, module, recursive in SOURCE_PACKAGES:
        mod = importlib.import_module(module)
        out.append((label, Path(next(iter(mod.__path__))).resolve(), recursive))
    return out


def _skipped(rel: Path) -> bool:
    return bool(_SKIP_PARTS & set(rel.parts)) or rel.name.endswith(_SKIP_SUFFIXES)


def _walk(base: Path, recursive: bool) -> list[Path]:
    files = base.rglob("*") if recursive else base.iterdir()
    return sorted(f for f in files if f.is_file() and not _skipped(f.relative_to(base)))


def _git(root: Path, *args: str) -> str:
    return subprocess.run(
        ["git", "-C", str(root), *args], capture_output=True, text=True, timeout=30, check=True
    ).stdout


def _git_files(root: Path, base: Path, recursive: bool) -> tuple[list[Path], set[Path]]:
    """Tracked and untracked (not ignored) files under ``base``, and those differing from HEAD."""
    rel = os.path.relpath(base, root)
    listed = _git(root, "ls-files", "-z", "--cached", "--others", "--exclude-standard", "--", rel)
    status = _git(root, "status", "--porcelain", "-z", "--untracked-files=all", "--", rel)
    files = {root / p for p in listed.split("\0") if p}
    changed = set()
    entries = status.split("\0")
    i = 0
    while i < len(entries):
        entry = entries[i]
        i += 1
        if len(entry) < 4:
            continue
        changed.add(root / entry[3:])
        if entry[0] in "RC":  # a rename's source path follows
            changed.add(root / entries[i])
            i += 1
    keep = [
        f for f in files if (recursive or f.parent == base) and not _skipped(f.relative_to(base))
    ]
    return sorted(keep), {f for f in changed if recursive or f.parent == base}


def code_state() -> CodeState:
    """The state of the sources computing cells (see the module docstring).

    Returns
    -------
    CodeState
        In a git checkout with a working ``git``: ``source == "git"``, the
        commit and the uncommitted files; otherwise ``source == "files"``.
    """
    from ..source import repository_root

    root = repository_root()
    dirs = _package_dirs()
    files: dict[str, str] = {}
    uncommitted: list[str] = []
    commit: str | None = None
    source = "files"
    if root is not None and (root / ".git").exists():
        try:
            commit = _git(root, "rev-parse", "HEAD").strip() or None
            listing = [(label, base, *_git_files(root, base, rec)) for label, base, rec in dirs]
            source = "git"
        except (OSError, subprocess.SubprocessError):
            commit, source = None, "files"
    if source == "files":
        listing = [(label, base, _walk(base, rec), set()) for label, base, rec in dirs]
    for label, base, paths, changed in listing:
        for path in paths:
            name = f"{label}/{path.relative_to(base).as_posix()}"
            if path in changed:
                uncommitted.append(name)
            if path.is_file():  # a tracked file deleted in the work tree is absent
                files[name] = blob_hash(path.read_bytes())
        for path in changed - set(paths):  # deleted since HEAD
            uncommitted.append(f"{label}/{path.relative_to(base).as_posix()}")
    digest = hashlib.sha256("".join(f"{k}\0{v}\n" for k, v in sorted(files.items())).encode())
    return CodeState(
        id=digest.hexdigest()[:16],
        files=files,
        source=source,
        git_commit=commit,
        uncommitted=tuple(sorted(set(uncommitted))),
    )


def changed_files(old: Mapping[str, str], new: Mapping[str, str]) -> list[str]:
    """Files whose hash differs between two :attr:`CodeState.files` maps (added/removed too)."""
    return sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))


def package_version() -> str:
    """The installed dmpbench version (``"unknown"`` when run from an uninstalled tree)."""
    try:
        return metadata.version("dmpbench")
    except metadata.PackageNotFoundError:
        return "unknown"


def code_version(state: CodeState | None = None) -> dict[str, Any]:
    """The ``code`` entry of ``meta.json``: package version, git commit, dirtiness, source id.

    Parameters
    ----------
    state : CodeState, optional
        The state of the sweep (computed when omitted).
    """
    state = code_state() if state is None else state
    return {
        "package_version": package_version(),
        "git_commit": state.git_commit,
        "git_dirty": bool(state.uncommitted) if state.source == "git" else None,
        "sources": state.id,
        "uncommitted": list(state.uncommitted),
    }


def package_versions() -> dict[str, str]:
    """Versions of Python, the numerical dependencies and the peer libraries (when installed)."""
    out = {"python": platform.python_version()}
    for pkg in (
        "numpy",
        "scipy",
        "pandas",
        "matplotlib",
        "joblib",
        "tqdm",
        "similaritymeasures",
        *PEER_DISTRIBUTIONS,
    ):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            continue
    return out


def machine_info() -> dict[str, Any]:
    """Platform, CPU count and BLAS kernels of the machine running the sweep."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
        "blas_kernels": blas.kernels(),
    }
