"""Callgrind client requests from Python: switch counting on and off around the timed calls.

valgrind's client requests are special instruction sequences compiled from its header
``valgrind/callgrind.h``.  This module compiles the six requests the counter needs
(``_client.c`` beside it) into a small shared library with the machine's C compiler,
once per machine (the library is cached under a name that hashes the source and the
compiler), and loads it with :mod:`ctypes`.  Outside valgrind every request is a no-op.

The library needs a C compiler (``cc``, or ``$CC``) and valgrind's headers (Debian's
``valgrind`` package installs them in ``/usr/include/valgrind``; ``$VALGRIND_INCLUDE``
names another directory).  :class:`ClientUnavailable` says which one is missing.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from functools import cache
from pathlib import Path

SOURCE = Path(__file__).with_name("_client.c")
#: Where valgrind's headers are looked for, in order (``$VALGRIND_INCLUDE`` first).
INCLUDE_DIRS = ("/usr/include", "/usr/local/include")


class ClientUnavailable(RuntimeError):
    """The client-request library cannot be built here (no compiler or no valgrind headers)."""


def cache_dir() -> Path:
    """dmpbench's per-user cache directory (``$XDG_CACHE_HOME/dmpbench``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "dmpbench"


def _include_dir() -> str:
    candidates = [os.environ["VALGRIND_INCLUDE"]] if os.environ.get("VALGRIND_INCLUDE") else []
    for d in [*candidates, *INCLUDE_DIRS]:
        if (Path(d) / "valgrind" / "callgrind.h").is_file():
            return d
    raise ClientUnavailable(
        "valgrind's header valgrind/callgrind.h was not found in "
        f"{', '.join([*candidates, *INCLUDE_DIRS])}: install valgrind "
        "(Debian: apt-get install valgrind) or set VALGRIND_INCLUDE"
    )


def build(dest_dir: Path | None = None) -> Path:
    """Compile the client-request library if it is not cached; return its path.

    Raises
    ------
    ClientUnavailable
        If there is no C compiler or no valgrind header, or the compiler fails.
    """
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise ClientUnavailable("no C compiler (cc or $CC) to build the callgrind client library")
    include = _include_dir()
    source = SOURCE.read_bytes()
    key = hashlib.sha256(source + cc.encode() + include.encode() + sys.platform.encode())
    out_dir = dest_dir or cache_dir()
    out = out_dir / f"callgrind-client-{key.hexdigest()[:16]}.so"
    if out.is_file():
        return out
    out_dir.mkdir(parents=True, exist_ok=True)
    # compile beside the target and rename: two processes building at once both succeed
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=out_dir)
    os.close(fd)
    cmd = [cc, "-O2", "-shared", "-fPIC", "-I", include, str(SOURCE), "-o", tmp]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        Path(tmp).unlink(missing_ok=True)
        raise ClientUnavailable(
            f"building the callgrind client library failed ({' '.join(cmd)}):\n{proc.stderr}"
        )
    os.replace(tmp, out)
    return out


class Client:
    """The client requests, bound to the compiled library.

    Parameters
    ----------
    path : pathlib.Path, optional
        The library (default: :func:`build`).
    """

    def __init__(self, path: Path | None = None) -> None:
        lib = ctypes.CDLL(str(path or build()))
        self._running = lib.dmpbench_running_on_valgrind
        self._running.restype = ctypes.c_int
        self.start_instrumentation = lib.dmpbench_start_instrumentation
        self.stop_instrumentation = lib.dmpbench_stop_instrumentation
        self.zero_stats = lib.dmpbench_zero_stats
        self.toggle_collect = lib.dmpbench_toggle_collect
        self._dump = lib.dmpbench_dump_stats_at
        self._dump.argtypes = [ctypes.c_char_p]
        for fn in (self.start_instrumentation, self.stop_instrumentation, self.zero_stats):
            fn.restype = None
        self.toggle_collect.restype = None
        self._dump.restype = None

    def running_on_valgrind(self) -> bool:
        """Whether this process runs under valgrind."""
        return bool(self._running())

    def dump_stats_at(self, label: str) -> None:
        """Write the counts so far as one dump whose trigger names ``label`` (ASCII)."""
        self._dump(label.encode("ascii"))


@cache
def client() -> Client:
    """The process's :class:`Client` (built and loaded once)."""
    return Client()
