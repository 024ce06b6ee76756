"""Time limits for code running in the main thread: a ``SIGALRM`` watchdog that nests.

:func:`call_with_time_limit` runs a function under a limit and raises
:class:`TimeLimitExceeded` when it runs over.  Limits nest: a check's limit
inside its variant's limit (``dmpbench check``), a cell's inside an outer one.
The process has one real-time timer, so every active limit is kept on a stack
and the timer is armed for the earliest deadline; when it fires, the
*outermost* expired limit wins (its caller asked to stop everything inside it),
and leaving an inner limit re-arms the timer for the outer one.

The watchdog interrupts Python code between byte codes.  Code that never
returns to the interpreter (a long C call) or that replaces or ignores
``SIGALRM`` is not stopped: run such code in a process that can be killed
(the sweep's worker processes, :mod:`dmpbench.engine.workers`).

>>> import time
>>> try:
...     call_with_time_limit(lambda: time.sleep(5), 0.05)
... except TimeLimitExceeded as exc:
...     print(exc)
timed out after 0.05 s
>>> call_with_time_limit(lambda: 42, 1.0)
42
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")

__all__ = ["TimeLimitExceeded", "call_with_time_limit", "can_limit"]


class TimeLimitExceeded(Exception):
    """A call ran over its time limit (raised by :func:`call_with_time_limit`).

    Parameters
    ----------
    seconds : float
        The limit that was exceeded.
    """

    def __init__(self, seconds: float) -> None:
        super().__init__(f"timed out after {seconds:g} s")
        self.seconds = seconds


class _Expired(BaseException):
    """Raised inside the limited call by the handler (a BaseException: ``except Exception``
    handlers in the limited code do not swallow it)."""

    def __init__(self, token: object) -> None:
        super().__init__()
        self.token = token


#: Active limits, outermost first: (token, deadline on the monotonic clock).
_STACK: list[tuple[object, float]] = []


def can_limit() -> bool:
    """True when a limit can be enforced here (POSIX ``setitimer``, in the main thread)."""
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


def _arm() -> None:
    """Arm the timer for the earliest active deadline (or disarm it)."""
    pending = [d for _, d in _STACK if d < math.inf]
    if not pending:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        return
    signal.setitimer(signal.ITIMER_REAL, max(min(pending) - time.monotonic(), 1e-4))


def _on_alarm(_signum: int, _frame: Any) -> None:
    now = time.monotonic()
    for i, (token, deadline) in enumerate(_STACK):  # outermost first
        if deadline <= now + 1e-4:
            _STACK[i] = (token, math.inf)  # raised once: it propagates to its own call
            raise _Expired(token)
    _arm()  # early (clock granularity): wait for the rest


def call_with_time_limit(fn: Callable[[], T], seconds: float | None) -> T:
    """``fn()``, stopped when it runs longer than ``seconds``.

    Parameters
    ----------
    fn : callable
        Called without arguments.
    seconds : float or None
        The limit (> 0, finite).  None, or a place where no limit can be
        enforced (:func:`can_limit` false: a thread other than the main one,
        no ``setitimer``), calls ``fn`` without one.

    Returns
    -------
    object
        What ``fn`` returned.

    Raises
    ------
    TimeLimitExceeded
        If ``fn`` ran over ``seconds``; an enclosing limit that expired
        meanwhile propagates to its own call instead.
    ValueError
        If ``seconds`` is not a positive finite number.
    """
    if seconds is None or not can_limit():
        return fn()
    if not (seconds > 0 and math.isfinite(seconds)):
        raise ValueError(f"a time limit must be a positive finite number, got {seconds!r}")
    token = object()
    outermost = not _STACK
    previous = signal.getsignal(signal.SIGALRM) if outermost else None
    if outermost:
        signal.signal(signal.SIGALRM, _on_alarm)
    _STACK.append((token, time.monotonic() + seconds))
    try:
        _arm()
        return fn()
    except _Expired as exc:
        if exc.token is not token:
            raise
        raise TimeLimitExceeded(seconds) from None
    finally:
        # no alarm between taking this limit off the stack and re-arming for the others
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGALRM})
        try:
            _STACK[:] = [entry for entry in _STACK if entry[0] is not token]
            _arm()
            if outermost:
                signal.signal(signal.SIGALRM, previous)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
