"""Who may write a run directory: its marker, the sweep's lock, and what dmpbench may delete.

A run directory is written by one sweep at a time (:class:`RunLock`, an OS
lock that dies with its process), only if it is new, empty or marked as a
dmpbench run (:data:`~dmpbench.scenarios.store.MARKER_FILE`), and dmpbench
only ever deletes the files it writes itself (docs/run-directory.md §4).
"""

from __future__ import annotations

import datetime as _dt
import errno
import json
import os
import socket
from pathlib import Path

from .store import (
    CELLS_DIR,
    CODE_FILE,
    LOCK_FILE,
    MARKER_FILE,
    META_FILE,
    RESULTS_FILE,
    STEP_TIMES_DIR,
    TRAJECTORIES_DIR,
    read_json,
    write_json,
)


def _dmpbench_file(path: Path, out: Path) -> bool:
    """True for a file name that dmpbench writes under ``cells/``, ``trajectories/``,
    ``step_times/`` (or a temporary file of :func:`atomic_write`)."""
    rel = path.relative_to(out).parts
    if path.name.startswith(".") and path.name.endswith(".tmp"):
        return True
    if rel[0] == CELLS_DIR:
        return len(rel) == 2 and "__" in path.stem and path.suffix in (".csv", ".json")
    if rel[0] == TRAJECTORIES_DIR:
        return len(rel) == 3 and path.suffix == ".csv"
    return rel[0] == STEP_TIMES_DIR and len(rel) == 3 and path.suffix == ".npy"


def clear_outputs(out: Path) -> None:
    """Remove the cell, trajectory, step-time, results, meta and code files of an earlier sweep.

    Only file names dmpbench writes are removed (and directories left empty);
    call it on a recognised run directory only (:func:`check_run_dir`).
    """
    out = Path(out)
    for sub in (CELLS_DIR, TRAJECTORIES_DIR, STEP_TIMES_DIR):
        d = out / sub
        if not d.is_dir():
            continue
        for f in sorted(d.rglob("*"), reverse=True):
            if f.is_file() and _dmpbench_file(f, out):
                f.unlink()
            elif f.is_dir() and not any(f.iterdir()):
                f.rmdir()
    for name in (RESULTS_FILE, META_FILE, CODE_FILE):
        (out / name).unlink(missing_ok=True)


# --------------------------------------------------------------------------- #
# ownership: the marker and the lock
# --------------------------------------------------------------------------- #
class RunDirError(ValueError):
    """A directory dmpbench refuses to write into (not a run, or in use)."""


def is_run_dir(out: str | Path) -> bool:
    """True if ``out`` holds the marker file (or is a run directory of an older dmpbench,
    which wrote ``meta.json`` with its ``layout`` and no marker)."""
    out = Path(out)
    if (out / MARKER_FILE).is_file():
        return True
    meta = read_json(out / META_FILE) if (out / META_FILE).is_file() else None
    return bool(meta and "layout" in meta and (out / CELLS_DIR).is_dir())


def check_run_dir(out: str | Path, *, resume: bool, overwrite: bool) -> None:
    """Refuse to write into ``out`` unless it is new/empty, or a run directory with permission.

    Raises
    ------
    RunDirError
        If ``out`` is not a directory, holds files but is not a dmpbench run
        directory, or is a run directory and neither ``resume`` nor
        ``overwrite`` is given.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RunDirError(f"--out {out} is not a directory")
    if not out.exists():
        return
    entries = [p.name for p in out.iterdir() if p.name != LOCK_FILE]
    if not entries:
        return
    if not is_run_dir(out):
        shown = ", ".join(sorted(entries)[:5]) + (", ..." if len(entries) > 5 else "")
        raise RunDirError(
            f"{out} is not empty and not a dmpbench run directory (it holds {shown}); "
            "dmpbench writes only into a new or empty directory or into its own run directory"
        )
    if not (resume or overwrite):
        raise RunDirError(
            f"{out} already holds a dmpbench run: continue it with --resume, "
            "replace it with --overwrite, or write to another directory"
        )


def write_marker(out: Path) -> None:
    """Create the marker file (:data:`MARKER_FILE`) if it is missing."""
    path = Path(out) / MARKER_FILE
    if not path.is_file():
        write_json(path, {"format": "dmpbench run directory", "see": "docs/run-directory.md"})


class RunLock:
    """An exclusive ``fcntl.flock`` on ``out/.dmpbench-lock``, held while a sweep writes ``out``.

    The operating system releases it when the process ends, however it ends,
    so a lock file left by a crashed sweep is stale and taken over.  The file
    records the holder (``pid``, ``host``, ``started``) for the message of a
    refused second run.

    Raises
    ------
    RunDirError
        If another process holds the lock.
    """

    def __init__(self, out: str | Path) -> None:
        import fcntl

        self.path = Path(out) / LOCK_FILE
        self._fd: int | None = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = self._holder()
            os.close(self._fd)
            self._fd = None
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise
            raise RunDirError(
                f"{Path(out)} is in use by another dmpbench run ({holder}); "
                "wait for it to end or write to another directory"
            ) from None
        info = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        }
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, json.dumps(info).encode(), 0)

    def _holder(self) -> str:
        try:
            info = json.loads(self.path.read_text() or "{}")
        except (OSError, ValueError):
            info = {}
        if not isinstance(info, dict) or not info:
            return "holder unknown"
        return f"pid {info.get('pid')} on host {info.get('host')}, started {info.get('started')}"

    def fileno(self) -> int | None:
        """The lock's file descriptor (None once released); forked workers close their copy."""
        return self._fd

    def release(self) -> None:
        """Release the lock (the file stays: removing it would race with a new holder)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RunLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def remove_torn_writes(out: Path) -> None:
    """Delete temporary files a killed sweep left behind (see :func:`atomic_write`)."""
    out = Path(out)
    candidates = [*out.glob(".*.tmp")]
    for sub in (CELLS_DIR, TRAJECTORIES_DIR, STEP_TIMES_DIR):
        if (out / sub).is_dir():
            candidates += (out / sub).rglob(".*.tmp")
    for f in candidates:
        if f.is_file():
            f.unlink()
