"""Who may write a run directory: its marker, the sweep's lock, and what dmpbench may delete.

A run directory is written by one sweep at a time (:class:`RunLock`, an OS
lock that dies with its process), only if it is new, empty or marked as a
dmpbench run (:data:`~dmpbench.engine.store.MARKER_FILE`), and dmpbench
only ever deletes the files a sweep listed in the directory's manifest before
writing them (:data:`~dmpbench.engine.store.MANIFEST_FILE`), with their
temporary files, and its summary files (docs/run-directory.md §4).
"""

from __future__ import annotations

import datetime as _dt
import errno
import json
import os
import socket
from collections.abc import Iterable
from pathlib import Path

from .store import (
    CELLS_DIR,
    CODE_FILE,
    LOCK_FILE,
    MANIFEST_FILE,
    MARKER_FILE,
    META_FILE,
    RESULTS_FILE,
    STEP_TIMES_DIR,
    TRAJECTORIES_DIR,
    read_json,
    write_json,
)

#: The subdirectories whose files a sweep lists in its manifest.
_CELL_DIRS = (CELLS_DIR, TRAJECTORIES_DIR, STEP_TIMES_DIR)


def record_files(out: Path, paths: Iterable[Path]) -> None:
    """Add ``paths`` (files about to be written in run directory ``out``) to its manifest.

    Called *before* the files are written, so that a sweep killed while
    writing them leaves them listed.  The manifest (:data:`MANIFEST_FILE`)
    holds one path a line, relative to ``out``; a line is added once, and
    appending keeps a killed sweep's earlier lines intact.
    """
    out = Path(out)
    path = out / MANIFEST_FILE
    try:
        data = path.read_bytes()
    except OSError:
        data = b""
    # the manifest's complete lines as written: checking each as listed_files does (for
    # deleting) would make every cell of a sweep cost in proportion to the cells before it
    have = set(data.decode(errors="replace").split("\n")[:-1])
    new = [Path(p).relative_to(out).as_posix() for p in paths]
    new = [rel for rel in dict.fromkeys(new) if rel not in have]
    if not new:
        return
    torn = bool(data) and not data.endswith(b"\n")
    with path.open("a") as fh:  # after a line cut by a kill, a new line: the cut one is ignored
        fh.write(("\n" if torn else "") + "".join(f"{rel}\n" for rel in new))
        fh.flush()
        os.fsync(fh.fileno())


def listed_files(out: Path) -> list[str]:
    """The paths in the manifest of ``out`` that dmpbench may delete, as written.

    Kept: complete lines (a line cut by a kill has no newline: its file was
    not written yet) naming a file below ``cells/``, ``trajectories/`` or
    ``step_times/`` of ``out`` itself (no ``..``, no absolute path, no
    symbolic link on the way out of the directory); anything else in the
    manifest is ignored, so an edited manifest cannot make dmpbench delete
    outside its own subdirectories.
    """
    out = Path(out)
    try:
        text = (out / MANIFEST_FILE).read_text()
    except (OSError, UnicodeDecodeError):
        return []
    lines = text.split("\n")[:-1]  # the last piece has no newline: cut or empty
    root = out.resolve()
    kept = []
    for rel in dict.fromkeys(lines):
        parts = Path(rel).parts
        if not rel or Path(rel).is_absolute() or ".." in parts or len(parts) < 2:
            continue
        if parts[0] not in _CELL_DIRS:
            continue
        try:
            (out / rel).resolve().relative_to(root / parts[0])
        except (ValueError, OSError):
            continue
        kept.append(rel)
    return kept


def _temporaries(path: Path) -> list[Path]:
    """Temporary files :func:`~dmpbench.engine.store.atomic_write` leaves for ``path``
    when it is killed (``.<name>.<pid>.tmp``)."""
    if not path.parent.is_dir():
        return []
    prefix = f".{path.name}."
    return [
        f
        for f in path.parent.iterdir()
        if f.name.startswith(prefix) and f.name.endswith(".tmp")
        and f.name[len(prefix) : -len(".tmp")].isdigit()
    ]  # fmt: skip


def clear_outputs(out: Path) -> None:
    """Remove the files of an earlier sweep: those its manifest lists, ``results.csv``,
    ``meta.json`` and ``code.json``.

    The cell, trajectory and step-time files removed are exactly those the
    manifest lists (:func:`listed_files`) with their temporary files, never
    files found by their names; directories they leave empty go too; the
    manifest then starts again.  Call it on a recognised run directory only
    (:func:`check_run_dir`).
    """
    out = Path(out)
    parents: set[Path] = set()
    for rel in listed_files(out):
        path = out / rel
        for f in [path, *_temporaries(path)]:
            if f.is_file() or f.is_symlink():
                f.unlink()
        parents.update(p for p in path.parents if p != out and out in p.parents)
    for d in sorted(parents, key=lambda p: len(p.parts), reverse=True):
        if d.is_dir() and not d.is_symlink() and not any(d.iterdir()):
            d.rmdir()
    for name in (RESULTS_FILE, META_FILE, CODE_FILE, MANIFEST_FILE):
        path = out / name
        for f in [path, *_temporaries(path)]:
            f.unlink(missing_ok=True)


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
    """Delete the temporary files a killed sweep left behind (see :func:`atomic_write`):
    those of the files its manifest lists and of the directory's own summary files."""
    out = Path(out)
    own = [out / n for n in (RESULTS_FILE, META_FILE, CODE_FILE, MARKER_FILE)]
    for path in [*own, *(out / rel for rel in listed_files(out))]:
        for f in _temporaries(path):
            if f.is_file():
                f.unlink()
