"""Conformance checks for variants, in the spirit of scikit-learn's ``check_estimator``.

:func:`check_variant` runs a variant through the :class:`~dmpbench.variants.interface.Variant`
contract on small synthetic demos (1-D and 2-D; a 7-D pose demo for variants
claiming ``orientation``) and returns a
:class:`CheckReport` listing every check by name with pass / fail / skip and
why.  It checks the *contract*, not the quality: a crude but honest baseline
(e.g. a straight minimum-jerk line that ignores the demo's shape) passes.

The checks, in order:

``interface.*``
    Class attributes (``name``, ``label``, ``capabilities``, ``stopping``),
    construction with defaults, ``fit`` returning ``self``, ``start`` returning
    a :class:`~dmpbench.variants.interface.State` at ``t = 0`` and ``y = y0`` with shapes
    ``(n,)``, ``step(dt)`` advancing ``t`` by exactly ``dt``, ``rollout``
    returning a consistent :class:`~dmpbench.variants.interface.Trajectory`, inputs
    left as they were (``fit`` must not write to its demo, whatever way it
    tries: the message names the array), and the phase ``State.s`` within
    ``[0, max(1, t/T_f)]`` (:func:`~dmpbench.variants.checks.interface.phase_bound`).
``capabilities.*``
    Each optional call (``set_goal``, ``set_via_points``/``clear_via_points``,
    ``reverse``) raises :class:`~dmpbench.variants.interface.UnsupportedFeature` when the
    capability is not declared, and works when it is.
``validation.*``
    NaN or wrongly shaped ``y0``/``goal``, ``duration <= 0``, ``dt <= 0`` or
    beyond :attr:`~dmpbench.variants.interface.Variant.max_step`,
    bad online goals and via-points of the wrong dimension raise ``ValueError``.
``behaviour.*``
    Determinism (two fresh instances give identical rollouts), the parameter
    round trip (``type(v)(**v.get_params())`` rebuilds a variant that takes
    the same steps, goal and via-point changes included), no state leaking
    between executions, results that converge as ``dt`` is halved, the goal
    reached (within :data:`GOAL_TOL` of the motion size, :data:`GOAL_TOL_FIXED`
    for fixed-duration variants), a changed goal reached, via-points met
    within :data:`VIA_TOL` and a reverse motion that returns to the start.
``closed_loop.*``
    Closed-loop steps (``step(dt, y_measured, dy_measured)``): a variant that
    does not declare ``measured_state`` gives identical output with and without
    the measurements; one that declares it is deterministic under them; bad
    measurements raise ``ValueError`` (``validation.measured_state``).

A check that fails on an exception it does not expect (a bug in the variant,
not a contract violation) shows the last frames of its traceback
(``file:line``); the same error in later checks is named, not repeated
(:mod:`dmpbench.variants.checks.errors`).

Every check runs under its own time limit (:data:`CHECK_TIME_LIMIT`,
``check_timeout``; ``dmpbench check --check-timeout``): a check over it fails
with "timed out after X s" and the remaining checks still run.  The limit is
a ``SIGALRM`` watchdog (:mod:`dmpbench.watchdog`), enforced in the main thread.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Any, Literal

from ...watchdog import TimeLimitExceeded, call_with_time_limit
from ..interface import Variant
from . import behaviour as check_behaviour
from . import closed_loop as check_closed_loop
from . import errors
from . import interface as check_interface
from .support import (
    DT,
    DT_TOL,
    DURATION,
    GOAL_TOL,
    GOAL_TOL_FIXED,
    IDENTICAL_TOL,
    VIA_TOL,
    CheckContext,
    CheckFailed,
    CheckSkipped,
)
from .tasks import POSE_DOF, synthetic_demo, synthetic_pose_demo, task_for

__all__ = [
    "CHECK_TIME_LIMIT",
    "DT",
    "DT_TOL",
    "DURATION",
    "GOAL_TOL",
    "GOAL_TOL_FIXED",
    "IDENTICAL_TOL",
    "POSE_DOF",
    "VIA_TOL",
    "CheckFailed",
    "CheckReport",
    "CheckResult",
    "CheckSkipped",
    "ConformanceError",
    "check_names",
    "check_variant",
    "synthetic_demo",
    "synthetic_pose_demo",
]

Status = Literal["pass", "fail", "skip"]

#: Default time limit [s] of each check (every built-in check takes well under a second).
CHECK_TIME_LIMIT = 30.0

#: Every check, in the order :func:`check_variant` runs them.
_CHECKS = [*check_interface.CHECKS, *check_behaviour.CHECKS, *check_closed_loop.CHECKS]


def check_names() -> list[str]:
    """Names of all checks, in the order :func:`check_variant` runs them."""
    return [name for name, _ in _CHECKS]


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check.

    Attributes
    ----------
    name : str
        Check id, e.g. ``"behaviour.determinism"``.
    status : {"pass", "fail", "skip"}
        ``"skip"`` means not applicable (a capability the variant does not claim).
    message : str
        What was measured, or why it failed / does not apply.
    frames : tuple of str
        For a check that failed on an unexpected exception (a bug in the
        variant rather than a contract violation), the last frames of its
        traceback, ``"path:line in function: source"``, outermost first
        (:func:`dmpbench.variants.checks.errors.last_frames`); empty
        otherwise, and for a later check failing with the same error (its
        message names the check that shows them).
    """

    name: str
    status: Status
    message: str = ""
    frames: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        """True unless the check failed."""
        return self.status != "fail"


class ConformanceError(AssertionError):
    """Raised by :meth:`CheckReport.raise_for_failures` when a check failed."""


@dataclass
class CheckReport:
    """All check results for one variant.

    Attributes
    ----------
    variant : str
        Variant name (or class name when it has none).
    capabilities : frozenset of str
        The capabilities it declares.
    results : list of CheckResult
        One per check, in the order they ran.
    """

    variant: str
    capabilities: frozenset[str] = frozenset()
    results: list[CheckResult] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """True when no check failed."""
        return all(r.passed for r in self.results)

    @property
    def failures(self) -> list[CheckResult]:
        """The failed checks."""
        return [r for r in self.results if r.status == "fail"]

    @property
    def failed_names(self) -> set[str]:
        """Names of the failed checks."""
        return {r.name for r in self.failures}

    def __getitem__(self, name: str) -> CheckResult:
        for r in self.results:
            if r.name == name:
                return r
        raise KeyError(f"no check named '{name}'")

    def __iter__(self) -> Iterator[CheckResult]:
        return iter(self.results)

    def format(self, failures_only: bool = False) -> str:
        """A human-readable table, one line per check, and a summary line.

        Parameters
        ----------
        failures_only : bool
            List only the failed checks (``dmpbench check --quiet``).

        Each failure on an unexpected exception is followed by the last
        frames of its traceback, indented, one line each.
        """
        caps = ", ".join(sorted(self.capabilities)) or "none"
        lines = [f"conformance of variant '{self.variant}' (capabilities: {caps})"]
        width = max((len(r.name) for r in self.results), default=10)
        for r in self.results:
            if failures_only and r.status != "fail":
                continue
            lines.append(f"  {r.status.upper():4}  {r.name:<{width}}  {r.message}")
            lines += [f"        at {frame}" for frame in r.frames]
        n = {s: sum(r.status == s for r in self.results) for s in ("pass", "fail", "skip")}
        verdict = "CONFORMS" if self.passed else "DOES NOT CONFORM"
        lines.append(
            f"{verdict}: {n['pass']} checks passed, {n['fail']} failed, {n['skip']} not applicable"
        )
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.format()

    def raise_for_failures(self) -> None:
        """Raise :class:`ConformanceError` listing the failed checks, if any."""
        if not self.passed:
            details = "; ".join(
                f"{r.name}: {r.message}" + (f" (at {r.frames[-1]})" if r.frames else "")
                for r in self.failures
            )
            raise ConformanceError(f"variant '{self.variant}' fails {details}")


# entry point
# --------------------------------------------------------------------------- #
#: The untimed warm-up before the checks may take this many per-check time limits.
WARM_UP_LIMITS = 10


def _warm_up(ctx: CheckContext) -> None:
    """One untimed ``fit``/``start``/``step`` before the timed checks.

    A compiled variant's machine code is compiled (or loaded from the on-disk cache)
    on its first run, which is no check's time (docs/performance.md §2).  Any
    error is left for the checks to report.
    """
    task = ctx.main
    try:
        v = ctx.new(max(ctx.tasks))
        v.start(task.y0, task.goal, 1.0)
        v.step(0.01)
    except Exception:
        pass  # the checks below report what is wrong


def _unexpected(
    name: str, exc: Exception, first_seen: dict[tuple[str, str, str], str]
) -> CheckResult:
    """The failure of check ``name`` on an exception it did not expect.

    The first check to hit a given error (:func:`~.errors.error_key`) shows it
    with its traceback's last frames; later ones name that check.
    """
    key = errors.error_key(exc)
    first = first_seen.setdefault(key, name)
    if first != name:
        return CheckResult(name, "fail", errors.same_as_message(exc, first))
    return CheckResult(name, "fail", errors.describe(exc), errors.last_frames(exc))


def check_variant(
    cls_or_name: type[Variant] | str,
    params: Mapping[str, Any] | None = None,
    check_timeout: float | None = CHECK_TIME_LIMIT,
) -> CheckReport:
    """Run the conformance checks on a variant.

    Parameters
    ----------
    cls_or_name : type or str
        A :class:`~dmpbench.variants.interface.Variant` subclass, or a registered name
        (plug-ins included).
    params : mapping, optional
        Constructor keywords (default: the variant's defaults).
    check_timeout : float or None
        Time limit [s] of each check (default :data:`CHECK_TIME_LIMIT`; None:
        none).  A check over it fails with "timed out after X s" and the next
        check runs.  Enforced only in the main thread
        (:func:`dmpbench.watchdog.can_limit`); a call that ignores ``SIGALRM``
        or never returns to the interpreter is not stopped.

    Returns
    -------
    CheckReport
        Every check with pass / fail / skip and why; ``report.passed`` is the
        verdict and :meth:`CheckReport.raise_for_failures` turns it into an
        exception (for use in a plug-in's own test suite).

    Raises
    ------
    TypeError
        If ``cls_or_name`` is neither a Variant subclass nor a name.
    ValueError
        If the name is not registered, or ``check_timeout`` is not a positive
        finite number.

    Examples
    --------
    >>> from dmpbench.variants import check_variant
    >>> check_variant("dmp").passed
    True
    """
    if isinstance(cls_or_name, str):
        from ..registry import get

        cls = get(cls_or_name)
    elif isinstance(cls_or_name, type) and issubclass(cls_or_name, Variant):
        cls = cls_or_name
    else:
        raise TypeError(
            f"check_variant() expects a Variant subclass or a name, got {cls_or_name!r}"
        )
    if check_timeout is not None and not (0 < check_timeout < math.inf):
        raise ValueError(f"check_timeout must be a positive finite number, got {check_timeout!r}")
    probe = CheckContext.build(cls, dict(params or {}), {})
    caps = probe.capabilities
    report = CheckReport(cls.name or cls.__name__, caps)
    dofs = (POSE_DOF,) if "orientation" in caps else (1, 2)
    ctx = CheckContext(cls, probe.params, {n: task_for(n) for n in dofs}, probe.probe)
    warm_limit = None if check_timeout is None else WARM_UP_LIMITS * check_timeout
    try:  # compiling may take several times a check's limit; a variant that hangs still stops
        call_with_time_limit(partial(_warm_up, ctx), warm_limit)
    except TimeLimitExceeded:
        pass  # each check then runs (and fails) under its own limit
    first_seen: dict[tuple[str, str, str], str] = {}  # unexpected error -> first check
    for name, fn in _CHECKS:
        try:
            message = call_with_time_limit(partial(fn, ctx), check_timeout)
            result = CheckResult(name, "pass", message)
        except TimeLimitExceeded as exc:
            result = CheckResult(name, "fail", f"{exc} (the per-check time limit)")
        except CheckSkipped as exc:
            result = CheckResult(name, "skip", str(exc))
        except CheckFailed as exc:
            result = CheckResult(name, "fail", str(exc))
        except Exception as exc:
            result = _unexpected(name, exc, first_seen)
        report.results.append(result)
    return report
