"""Writing a run directory's files atomically, reading JSON back, and file checksums."""

from __future__ import annotations

import hashlib
import io
import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np


def atomic_write(path: Path, write: Callable[[Path], object]) -> None:
    """Write ``path`` through ``write(tmp)`` on a temporary name, then :func:`os.replace` it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(path: Path, text: str) -> None:
    """Atomically write ``text`` to ``path`` (UTF-8, newlines as given)."""
    atomic_write(path, lambda p: p.write_bytes(text.encode()))


def read_text(path: str | Path) -> str:
    """The text of ``path`` exactly as written (UTF-8, no newline translation).

    :meth:`pathlib.Path.read_text` turns a carriage return (in a quoted CSV field, e.g.
    a note) into a newline, so the text would no longer match its checksum.

    Raises
    ------
    OSError
        If the file cannot be read.
    UnicodeDecodeError
        If it is not UTF-8.
    """
    return Path(path).read_bytes().decode()


def write_bytes(path: Path, data: bytes) -> None:
    """Atomically write ``data`` to ``path``, as :func:`atomic_write` does.

    The directory is made when the temporary file cannot be created without
    it, and the temporary file removed only after a failure: three system
    calls fewer per file than :func:`atomic_write` (a sweep writes four per cell).
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        try:
            fh = tmp.open("wb")
        except FileNotFoundError:  # the first file of its directory
            path.parent.mkdir(parents=True, exist_ok=True)
            fh = tmp.open("wb")
        with fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def npy_bytes(arr: np.ndarray) -> bytes:
    """``arr`` in NumPy's ``.npy`` format: the bytes :func:`save_npy` writes."""
    buf = io.BytesIO()
    np.save(buf, arr)
    return buf.getvalue()


def save_npy(path: Path, arr: np.ndarray) -> None:
    """Write ``arr`` to ``path`` in NumPy's ``.npy`` format, the name kept as given."""
    with path.open("wb") as fh:  # a file object: np.save must not append ".npy"
        np.save(fh, arr)


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    """Atomically write ``data`` as indented JSON."""
    write_text(path, json.dumps(dict(data), indent=1))


def read_json(path: Path) -> dict[str, Any] | None:
    """A JSON file as a dict, or None if it is absent or unreadable."""
    try:
        return dict(json.loads(Path(path).read_text()))
    except (OSError, json.JSONDecodeError, TypeError, ValueError):
        return None


def sha256_text(text: str) -> str:
    """SHA-256 hex digest of ``text`` (UTF-8)."""
    return hashlib.sha256(text.encode()).hexdigest()


def sha256_bytes(data: bytes) -> str:
    """SHA-256 hex digest of ``data``."""
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: Path) -> str:
    """SHA-256 hex digest of the bytes of ``path``."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
