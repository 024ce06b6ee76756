"""Unexpected exceptions in a variant under check: where they come from, and which repeat.

A check that hits an exception it does not expect (a bug in the variant, not a
contract violation it tests for) fails with the exception's message and the
last frames of its traceback (``file:line in function``), so that the report
points at the line to fix.  The same error raised by several checks (the same
type, message and raising line) is shown in full once; the later checks name
the first one instead of repeating it.
"""

from __future__ import annotations

import traceback
from pathlib import Path

#: Traceback frames shown per unexpected exception (the innermost ones).
N_FRAMES = 3


def _short_path(filename: str) -> str:
    """``filename`` relative to the working directory when it lies below it."""
    try:
        return Path(filename).resolve().relative_to(Path.cwd().resolve()).as_posix()
    except (ValueError, OSError):
        return filename


def last_frames(exc: BaseException, n: int = N_FRAMES) -> tuple[str, ...]:
    """The innermost ``n`` frames of ``exc``'s traceback, outermost first.

    Parameters
    ----------
    exc : BaseException
        A caught exception (its ``__traceback__`` is read).
    n : int
        How many frames to keep (the last ``n``).

    Returns
    -------
    tuple of str
        ``"path:line in function: source line"`` per frame (the source line
        left out when it cannot be read); empty without a traceback.

    Examples
    --------
    >>> try:
    ...     {}["missing"]
    ... except KeyError as exc:
    ...     frames = last_frames(exc)
    >>> len(frames), "in <module>" in frames[-1]
    (1, True)
    """
    if n < 1:
        raise ValueError(f"n must be a positive number of frames, got {n}")
    frames = traceback.extract_tb(exc.__traceback__)[-n:]
    out = []
    for fr in frames:
        where = f"{_short_path(fr.filename)}:{fr.lineno} in {fr.name}"
        code = (fr.line or "").strip()
        out.append(f"{where}: {code}" if code else where)
    return tuple(out)


def error_key(exc: BaseException) -> tuple[str, str, str]:
    """What makes two unexpected exceptions the same error: type, message, raising line."""
    tb = traceback.extract_tb(exc.__traceback__)
    origin = f"{tb[-1].filename}:{tb[-1].lineno}" if tb else ""
    return (type(exc).__qualname__, str(exc), origin)


def describe(exc: BaseException) -> str:
    """``"unexpected TypeName: message"`` (the type alone when the message is empty)."""
    text = str(exc)
    return f"unexpected {type(exc).__name__}" + (f": {text}" if text else "")


def same_as_message(exc: BaseException, first_check: str) -> str:
    """The message of a later check failing with the error ``first_check`` already showed."""
    return f"unexpected {type(exc).__name__}, the same error as {first_check} (shown there)"


__all__ = ["N_FRAMES", "describe", "error_key", "last_frames", "same_as_message"]
