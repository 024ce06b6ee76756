"""numba's on-disk cache, sealed: machine code is verified before it is used.

numba writes one index file (``.nbi``: which signature is in which data file) and one
data file (``.nbc``: the object code of one signature) per compiled function, and loads
them with :mod:`pickle`, unchecked: a truncated file raises in whichever call first
needs it, and a changed byte of a data file is executed as it is.  The cache of this
package (:func:`sealed_njit`, used by :func:`dmpbench.variants.compiled.jit.jit`) writes the same
files through :class:`SealedCacheFile` instead, which

* **seals** every file: the file starts with :data:`MAGIC` and the SHA-256 of the rest,
  checked before anything of it is unpickled (so a file is verified in every process
  that loads it, at the cost of one hash of its bytes);
* stores each data file's **index key** (signature, CPU, bytecode hash) inside it, so a
  data file written for another signature (two processes numbering their data files
  alike) is not loaded in place of the right one;
* **discards** an entry that does not verify or load: the function is recompiled and the
  entry rewritten; the first such entry of a process is reported by one
  :class:`CompiledCacheWarning` naming the entry point, later ones are only recorded in
  :data:`DISCARDED`;
* **locks** the cache directory (``fcntl.flock`` on ``.lock``, where available) while
  it rewrites a function's index and data file, on top of numba's write-to-temporary-
  then-rename, so processes compiling into one cache at once do not lose or mix entries.

:func:`verify_cache` checks every file of a cache directory and :func:`repair_cache`
removes those that fail (``dmpbench compile`` runs it before compiling); see
docs/performance.md §2.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import itertools
import os
import pickle
import threading
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
from numba.core import config as numba_config
from numba.core.caching import FunctionCache, IndexDataCacheFile

try:  # POSIX; elsewhere the cache relies on numba's atomic renames alone
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

#: The first bytes of every sealed cache file; the SHA-256 of the rest follows.
MAGIC = b"dmpbench sealed numba cache 1\n"
_DIGEST_SIZE = hashlib.sha256().digest_size
#: The lock file each cache directory gets (held while a function's files are rewritten).
LOCK_NAME = ".lock"


class CompiledCacheWarning(UserWarning):
    """A cached entry of compiled code did not verify or load and is being recompiled."""


class DamagedCacheFile(Exception):
    """A cache file that fails verification (truncated, changed, of another format).

    Attributes
    ----------
    path : str
        The file.
    reason : str
        What is wrong with it.
    entry_point : str
        The compiled function it belongs to (``module.qualname``), or ``""`` when
        found by :func:`verify_cache`.
    """

    def __init__(self, path: str, reason: str, entry_point: str = "") -> None:
        self.path, self.reason, self.entry_point = path, reason, entry_point
        super().__init__(str(self))

    def __str__(self) -> str:
        who = f"the compiled code of {self.entry_point}: " if self.entry_point else ""
        return f"{who}{self.path} {self.reason}"


#: Every entry this process discarded, in order (the first one was warned about).
DISCARDED: list[DamagedCacheFile] = []


def _discard(damage: DamagedCacheFile) -> None:
    DISCARDED.append(damage)
    if len(DISCARDED) == 1:
        warnings.warn(
            CompiledCacheWarning(
                f"{damage}: discarded, recompiling (any other damaged entry of this process "
                "is recompiled without a further warning; `dmpbench compile` repairs the "
                "whole cache)"
            ),
            stacklevel=2,
        )


def seal(payload: bytes) -> bytes:
    """``payload`` prefixed by :data:`MAGIC` and its SHA-256."""
    return MAGIC + hashlib.sha256(payload).digest() + payload


def unseal(blob: bytes, path: str) -> bytes:
    """The payload of a sealed file's bytes ``blob``.

    Raises
    ------
    DamagedCacheFile
        If ``blob`` does not start with :data:`MAGIC`, is shorter than its header, or its
        payload's SHA-256 differs from the one it was written with.
    """
    header = len(MAGIC) + _DIGEST_SIZE
    if not blob.startswith(MAGIC):
        what = "is empty" if not blob else "is not a sealed cache file (truncated or foreign)"
        raise DamagedCacheFile(path, what)
    if len(blob) < header:
        raise DamagedCacheFile(path, "is truncated (shorter than its header)")
    payload = blob[header:]
    if hashlib.sha256(payload).digest() != blob[len(MAGIC) : header]:
        raise DamagedCacheFile(path, "does not match its checksum (changed or truncated)")
    return payload


def _read_sealed(path: str) -> bytes:
    with open(path, "rb") as f:
        return unseal(f.read(), path)


_HELD: dict[str, int] = {}  # lock files this process holds, with their nesting depth
_HELD_GUARD = threading.RLock()


@contextlib.contextmanager
def _locked(directory: str) -> Iterator[None]:
    """Hold the exclusive lock of the cache directory ``directory`` (re-entrant within a
    process: ``flock`` would block on a second open of the same file by its holder)."""
    if fcntl is None:  # pragma: no cover
        yield
        return
    path = os.path.join(directory, LOCK_NAME)
    with _HELD_GUARD:
        if _HELD.get(path):
            _HELD[path] += 1
            try:
                yield
            finally:
                _HELD[path] -= 1
            return
        os.makedirs(directory, exist_ok=True)
        with open(path, "a+b") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            _HELD[path] = 1
            try:
                yield
            finally:
                _HELD.pop(path, None)
                fcntl.flock(f, fcntl.LOCK_UN)


class SealedCacheFile(IndexDataCacheFile):  # type: ignore[misc]
    """numba's index and data files of one function, sealed (see the module docstring).

    Loading raises :class:`DamagedCacheFile` for a file that does not verify; a missing
    or stale (other source stamp) entry is a plain miss (None), as in numba.
    """

    def __init__(
        self, cache_path: str, filename_base: str, source_stamp: Any, entry_point: str
    ) -> None:
        super().__init__(cache_path, filename_base, source_stamp)
        self.entry_point = entry_point

    def _damaged(self, path: str, reason: str) -> DamagedCacheFile:
        return DamagedCacheFile(path, reason, self.entry_point)

    # ---- index ---------------------------------------------------------------
    def _load_index(self) -> dict[Any, str]:
        try:
            payload = _read_sealed(self._index_path)
        except FileNotFoundError:
            return {}
        except DamagedCacheFile as exc:
            raise self._damaged(exc.path, exc.reason) from None
        f = io.BytesIO(payload)
        try:
            version = pickle.load(f)
            if version != self._version:  # written by another numba: a miss, as in numba
                return {}
            stamp, overloads = pickle.loads(f.read())
        except Exception as exc:  # sealed, yet unreadable: written by other code
            raise self._damaged(self._index_path, f"does not unpickle ({exc!r})") from None
        return overloads if stamp == self._source_stamp else {}

    def _save_index(self, overloads: dict[Any, str]) -> None:
        payload = pickle.dumps(self._version, protocol=-1) + self._dump(
            (self._source_stamp, overloads)
        )
        with self._open_for_write(self._index_path) as f:
            f.write(seal(payload))

    # ---- data ----------------------------------------------------------------
    def _load_data(self, name: str) -> tuple[Any, Any]:
        path = self._data_path(name)
        try:
            payload = _read_sealed(path)
        except DamagedCacheFile as exc:
            raise self._damaged(exc.path, exc.reason) from None
        f = io.BytesIO(payload)
        try:
            return pickle.load(f), pickle.load(f)  # the key, then the entry
        except Exception as exc:
            raise self._damaged(path, f"does not unpickle ({exc!r})") from None

    def _save_data(self, name: str, data: tuple[Any, Any]) -> None:
        key, entry = data
        with self._open_for_write(self._data_path(name)) as f:
            f.write(seal(self._dump(key) + self._dump(entry)))

    # ---- entries -------------------------------------------------------------
    def load(self, key: Any) -> Any:
        """The cached data of ``key``, or None (not cached, stale, or its file was removed).

        Raises
        ------
        DamagedCacheFile
            If the index or the data file of ``key`` does not verify, or the data file
            holds another key's entry.
        """
        data_name = self._load_index().get(key)
        if data_name is None:
            return None
        try:
            stored_key, data = self._load_data(data_name)
        except FileNotFoundError:
            return None
        if stored_key != key:
            raise self._damaged(self._data_path(data_name), "holds another signature's entry")
        return data

    def save(self, key: Any, data: Any) -> None:
        """Write ``data`` as the entry of ``key`` (data file first, then the index), locked."""
        with _locked(self._cache_path):
            try:
                overloads = self._load_index()
            except DamagedCacheFile:
                overloads = {}  # rewritten below
            data_name = overloads.get(key)
            if data_name is None:
                taken = set(overloads.values())
                numbers = itertools.count(1)
                data_name = next(n for n in map(self._data_name, numbers) if n not in taken)
                overloads[key] = data_name
            self._save_data(data_name, (key, data))
            self._save_index(overloads)

    def flush(self) -> None:
        """Empty the index (numba's ``recompile``)."""
        with _locked(self._cache_path):
            self._save_index({})


class SealedFunctionCache(FunctionCache):  # type: ignore[misc]
    """numba's per-function cache with :class:`SealedCacheFile` for its files.

    An entry that does not verify or does not rebuild is discarded (:func:`_discard`)
    and reported as a miss, so the dispatcher compiles the function and saves it anew.
    """

    def __init__(self, py_func: Callable[..., Any]) -> None:
        super().__init__(py_func)
        self.entry_point = f"{py_func.__module__}.{py_func.__qualname__}"
        self._cache_file = SealedCacheFile(
            cache_path=self._cache_path,
            filename_base=self._impl.filename_base,
            source_stamp=self._impl.locator.get_source_stamp(),
            entry_point=self.entry_point,
        )

    def _load_overload(self, sig: Any, target_context: Any) -> Any:
        if not self._enabled:
            return None
        key = self._index_key(sig, target_context.codegen())
        try:
            data = self._cache_file.load(key)
            return None if data is None else self._impl.rebuild(target_context, data)
        except DamagedCacheFile as damage:
            _discard(damage)
        except Exception as exc:  # verified bytes that numba cannot rebuild
            path = os.path.join(self._cache_path, self._impl.filename_base)
            _discard(DamagedCacheFile(path, f"does not load ({exc!r})", self.entry_point))
        return None


def sealed_njit(func: Callable[..., Any], cache_dir: str, options: dict[str, Any]) -> Any:
    """``numba.njit(**options)(func)`` with its machine code cached in ``cache_dir``, sealed.

    ``options["cache"]`` is ignored: the function always gets a :class:`SealedFunctionCache`
    (numba's own cache, with the files under ``cache_dir``).
    """
    dispatcher = numba.njit(**{**options, "cache": False})(func)
    config: Any = numba_config  # its settings are set at run time (no static attributes)
    previous = config.CACHE_DIR
    config.CACHE_DIR = cache_dir  # read by numba's locator when the cache is set up
    try:
        dispatcher._cache = SealedFunctionCache(func)
    finally:
        config.CACHE_DIR = previous
    return dispatcher


# --------------------------------------------------------------------------- #
# whole-directory verification and repair
# --------------------------------------------------------------------------- #
@dataclass(frozen=True)
class CacheReport:
    """What :func:`verify_cache` found in a cache directory.

    Attributes
    ----------
    checked : int
        Cache files (``.nbi`` and ``.nbc``) verified.
    damaged : tuple of DamagedCacheFile
        Those that failed, each with its path and reason.
    """

    checked: int
    damaged: tuple[DamagedCacheFile, ...]


def _verify_index(path: Path) -> dict[str, Any]:
    """The data file name -> key map of a sealed index (raises DamagedCacheFile)."""
    f = io.BytesIO(_read_sealed(str(path)))
    try:
        pickle.load(f)  # numba's version
        _stamp, overloads = pickle.loads(f.read())
    except Exception as exc:
        raise DamagedCacheFile(str(path), f"does not unpickle ({exc!r})") from None
    return {name: key for key, name in overloads.items()}


def verify_cache(directory: str | os.PathLike[str]) -> CacheReport:
    """Verify every ``.nbi`` and ``.nbc`` file under ``directory`` (a cache directory).

    A file verifies when its seal holds and its index (the index file's table, the
    data file's key) unpickles; a data file named by an index must hold that index's
    key for it.  A directory that does not exist verifies empty.
    """
    root = Path(directory)
    damaged: list[DamagedCacheFile] = []
    checked = 0
    owners: dict[Path, Any] = {}  # data file -> the key its index files it under
    for index in sorted(root.rglob("*.nbi")):
        checked += 1
        try:
            owners.update({index.parent / n: k for n, k in _verify_index(index).items()})
        except DamagedCacheFile as exc:
            damaged.append(exc)
    for data in sorted(root.rglob("*.nbc")):
        checked += 1
        try:
            # the key only: unpickling the entry could import (and run) the modules it names
            key = pickle.load(io.BytesIO(_read_sealed(str(data))))
        except DamagedCacheFile as exc:
            damaged.append(exc)
            continue
        except Exception as exc:
            damaged.append(DamagedCacheFile(str(data), f"does not unpickle ({exc!r})"))
            continue
        if data in owners and owners[data] != key:
            damaged.append(DamagedCacheFile(str(data), "holds another signature's entry"))
    return CacheReport(checked, tuple(damaged))


def repair_cache(directory: str | os.PathLike[str]) -> CacheReport:
    """Remove the files of ``directory`` that fail :func:`verify_cache` (and numba's
    leftover temporary files); the functions they held are recompiled when next used.

    Returns
    -------
    CacheReport
        The verification before the removal (its ``damaged`` files are gone).
    """
    root = Path(directory)
    with contextlib.ExitStack() as stack:
        for sub in sorted(p for p in root.glob("*") if p.is_dir()):
            stack.enter_context(_locked(str(sub)))  # no writer mid-rewrite while we judge
        report = verify_cache(root)
        for damage in report.damaged:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(damage.path)
        for tmp in root.rglob("*.tmp.*"):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
    return report
