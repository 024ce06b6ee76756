"""The hooks a variant implements behind :class:`dmpbench.variants.interface.Variant`.

:class:`VariantHooks` declares them with their defaults; the public methods of
``Variant`` call them with checked inputs (docs/plugins.md §2).  A variant must
implement :meth:`~VariantHooks._fit`, :meth:`~VariantHooks._start` and
:meth:`~VariantHooks._step`; the others are optional.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar

from .core.inputs import FloatArray
from .data import Changes, Demo, State


class VariantWarning(UserWarning):
    """A variant met a request only in part and says so (e.g. via-points it left out).

    The run engine records every such warning of a cell in its record
    (``info["warnings"]``, docs/run-directory.md), so that no sweep loses it.
    """


class UnsupportedFeature(NotImplementedError):
    """Raised when a variant is asked for a feature it does not declare."""

    def __init__(self, variant: str, feature: str) -> None:
        super().__init__(f"variant '{variant}' does not support '{feature}'")
        self.variant = variant
        self.feature = feature


class VariantHooks(ABC):
    """The hooks of a variant, with the defaults of the optional ones."""

    name: ClassVar[str] = ""

    @abstractmethod
    def _fit(self, demo: Demo) -> None:
        """Learn from ``demo`` (validated)."""

    @abstractmethod
    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        """Initialise an execution; return the initial state."""

    @abstractmethod
    def _step(self, dt: float, changes: Changes) -> State:
        """Apply ``changes``, advance by ``dt`` and return the new state.

        ``changes`` is read-only: without pending changes it is the shared
        :data:`~dmpbench.variants.data.NO_CHANGES`.
        """

    def _measure(self, y: FloatArray, dy: FloatArray | None) -> None:  # noqa: B027
        """Take the measured state before the next :meth:`_step` (``measured_state`` only).

        Called by ``Variant.step`` with the checked measurement, only on a variant
        that declares ``measured_state``; ``dy`` is None when no velocity was
        measured.  Default: nothing (docs/plugins.md §2.2).
        """

    def _reverse(self, duration: float) -> State:  # pragma: no cover - capability-guarded
        raise UnsupportedFeature(self.name, "reverse")

    def _step_limit(self) -> float:
        """The variant's own bound on ``dt`` [s] in the execution just started (default: none).

        Called after :meth:`_start`.  A variant that integrates a step in
        sub-steps of at most ``h`` returns
        :func:`~dmpbench.variants.core.dynamics.substep_limit` ``(h)``, so that no
        step takes more than :data:`~dmpbench.variants.core.dynamics.MAX_SUBSTEPS`
        of them; ``Variant.max_step`` is the smaller of this and
        ``MAX_STEP_DURATIONS`` commanded durations.
        """
        return math.inf

    def _normalize_point(
        self, value: FloatArray, name: str, start: FloatArray | None
    ) -> FloatArray:
        """Map a start or goal onto the variant's coordinates before the shape checks.

        Parameters
        ----------
        value : numpy.ndarray
            The finite input as given (``y0`` or a goal, any shape).
        name : str
            ``"y0"`` or ``"goal"``, for error messages.
        start : numpy.ndarray or None
            The execution's (normalised) start when ``value`` is a goal, None
            for the start itself.

        Returns
        -------
        numpy.ndarray
            The point; the base class then checks it has shape ``(n,)``.
            Default: unchanged.
        """
        return value

    def _normalize_via_points(self, points: FloatArray, group: str) -> FloatArray:
        """Map the (finite, non-empty) via-points of ``group`` onto the variant's coordinates.

        Called after ``start`` (``self._y0`` is the normalised start); the
        base class then checks the shape ``(L, n)``.  Default: unchanged.
        """
        return points

    def _check_change_allowed(self, request: str) -> None:  # noqa: B027 (optional hook)
        """Refuse a goal or via-point request at the call (default: every request is accepted).

        A variant that cannot apply a change in its current mode (e.g. while
        reversing) raises here, so that nothing is left pending that a later
        step would have to reject.
        """

    def _check_via_phases(self, phases: FloatArray, group: str) -> None:  # noqa: B027
        """Refuse given via-point phases the variant cannot meet (default: all of [0, 1])."""
