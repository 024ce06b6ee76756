"""The deferred-change protocol of :class:`dmpbench.variants.interface.Variant`.

Goal and via-point requests (:meth:`ChangeRequests.set_goal`,
:meth:`~ChangeRequests.set_via_points`, :meth:`~ChangeRequests.clear_via_points`)
are checked at the call and kept pending; the next step hands them to the
variant's hook as one :class:`~dmpbench.variants.data.Changes` and records them
as applied once the hook succeeded, so the result does not depend on the order
of the calls.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from .core.inputs import FLOAT64, FloatArray, all_finite_vector, as_finite_array, vector_shape
from .data import NO_CHANGES, Changes, State
from .hooks import UnsupportedFeature, VariantHooks

#: The default hook that keeps a start or goal as given (a class without its own mapping).
_KEEP_POINT = VariantHooks.__dict__["_normalize_point"]
#: The default hook that accepts every request.
_ACCEPT_ALL = VariantHooks.__dict__["_check_change_allowed"]
#: The default hook that keeps via-points as given.
_KEEP_VIA_POINTS = VariantHooks.__dict__["_normalize_via_points"]
#: The attribute :func:`refuses_goals_only_without_plain_goal` sets on a hook.
_MARK = "refuses_goals_only_without_plain_goal"

_Check = TypeVar("_Check", bound=Callable[..., Any])


def refuses_goals_only_without_plain_goal(check: _Check) -> _Check:
    """Mark a ``_check_change_allowed`` that refuses no goal while ``_plain_goal`` is True.

    A class whose hook refuses requests in some mode (DMP++ while reversing) and clears
    the instance's ``_plain_goal`` on entering it marks its hook so:
    :meth:`ChangeRequests.set_goal`'s shortcut, taken only while ``_plain_goal`` is True,
    then needs no call of the hook (the generic path calls it and raises its error).  The
    mark is the function's own: an override in a subclass, or on an instance, is called.
    """
    setattr(check, _MARK, True)
    return check


class ChangeRequests(VariantHooks):
    """The goal and via-point requests of a variant, pending until the next step.

    Notes
    -----
    Changes requested between two steps (:meth:`set_goal`,
    :meth:`set_via_points`, :meth:`clear_via_points`) are collected and handed
    to the next ``_step`` as one :class:`~dmpbench.variants.data.Changes`, so the
    result does not depend on the order of the calls.  A variant applies them in
    this order: take out removed or replaced groups, run its per-cycle update with
    the current goal, add new groups (their phases searched against the updated
    reference).
    """

    capabilities: frozenset[str] = frozenset()
    _state: State | None
    _goal: FloatArray | None
    _y0: FloatArray | None
    _active_groups: set[str]
    _pending_goal: FloatArray | None
    _pending_groups: dict[str, tuple[FloatArray, FloatArray | None] | None]
    _plain_goal: bool
    _asks_goal_check: bool
    _plain_via: bool
    _via_width: int
    _regular: Any  # the variant's regular step (a state_pool.RegularStep), or None

    @property
    @abstractmethod
    def n_dof(self) -> int:
        """Number of DoFs of the fitted demo."""

    def _forget_changes(self) -> None:
        """No active via-point group and nothing pending (a new fit or execution)."""
        # set_goal's shortcut: a goal is kept as given (no _normalize_point of the class's or
        # the instance's own, read at each start); an instance attribute loads fastest
        self._plain_goal = (
            self._y0 is not None
            and getattr(self._normalize_point, "__func__", None) is _KEEP_POINT
            and "online_goal" in self.capabilities
        )
        # ... and calls _check_change_allowed unless it is the default or marked as needing none
        # (the class's or the instance's own hook, read at each start too)
        check = getattr(self._check_change_allowed, "__func__", None)
        self._asks_goal_check = check is not _ACCEPT_ALL and not getattr(check, _MARK, False)
        # set_via_points' shortcut: the class takes via-points and keeps them as given (read at
        # each start too); the points' width, n_dof, kept with it
        self._plain_via = (
            self._y0 is not None
            and getattr(self._normalize_via_points, "__func__", None) is _KEEP_VIA_POINTS
            and "via_points" in self.capabilities
        )
        self._via_width = self.n_dof if self._plain_via else -1
        self._active_groups = set()
        self._pending_goal = None
        self._pending_groups = {}

    def _require(self, feature: str) -> None:
        if feature not in self.capabilities:
            raise UnsupportedFeature(self.name or type(self).__name__, feature)

    def _require_started(self) -> None:
        if self._state is None:
            raise RuntimeError(f"{self.name}: call start(y0, goal, duration) first")

    def set_goal(self, goal: ArrayLike) -> None:
        """Change the goal; takes effect at the next :meth:`step`."""
        y0 = self._y0
        if (
            self._plain_goal  # set with y0: the class keeps goals as given, and moves them
            and type(goal) is np.ndarray
            and goal.dtype is FLOAT64
            and goal.ndim == 1  # shape (n_dof,), y0's: two ints, not two new tuples compared
            and goal.size == y0.size  # type: ignore[union-attr]
            and self._state is not None
        ):  # a float64 vector of the right shape, kept as given: the checks below, fewer steps
            if self._asks_goal_check:  # a hook that may refuse while _plain_goal is True
                self._check_change_allowed("set_goal")
            copy = goal.copy()  # private, as np.array(goal) of the generic path
            if not all_finite_vector(copy):
                raise ValueError("goal contains NaN or infinite values")
            self._pending_goal = copy
            return
        if "online_goal" not in self.capabilities:
            self._require("online_goal")
        if self._state is None or y0 is None:
            self._require_started()
            assert y0 is not None  # Variant.start sets both
        self._check_change_allowed("set_goal")
        given = as_finite_array(goal, "goal")
        goal = self._normalize_point(given, "goal", y0)
        if goal is not given:  # a subclass's mapping: check what it made of the goal
            goal = as_finite_array(goal, "goal")
        self._pending_goal = vector_shape(goal, "goal", y0.shape[0])  # y0: (n_dof,)

    def set_via_points(
        self, group: str, points: ArrayLike, phases: ArrayLike | None = None
    ) -> None:
        """Set (replace) the via-point group ``group``; takes effect at the next step.

        Parameters
        ----------
        group : str
            Group name (e.g. ``"obstacle"``).
        points : array_like, shape (L, n)
            Via-points in traversal order.  An empty array removes the group (a
            no-op for a group that does not exist).
        phases : array_like, shape (L,), optional
            Phases of the points; searched against the reference when omitted.
        """
        if (
            self._plain_via  # set with the start: the class takes via-points, keeps them as given
            and phases is None
            and type(points) is np.ndarray
            and points.dtype is FLOAT64
            and points.ndim == 2
            and points.size
            and points.shape[1] == self._via_width
            and type(group) is str
            and group
            and self._state is not None
        ):  # a float64 (L, n) array without phases: the checks below, in their order, fewer steps
            self._check_change_allowed("set_via_points")
            pts = np.array(points)  # a private copy in the given memory order, as below
            if not all_finite_vector(pts.ravel()):
                raise ValueError(f"via-points of group '{group}' contains NaN or infinite values")
            self._pending_groups[group] = (pts, None)
            return
        self._require("via_points")
        self._require_started()
        self._check_change_allowed("set_via_points")
        if not isinstance(group, str) or not group:
            raise ValueError(f"via-point group name must be a non-empty string, got {group!r}")
        n = self.n_dof
        pts = as_finite_array(points, f"via-points of group '{group}'")
        if pts.size == 0:  # removes the group; a no-op for a group that does not exist
            if group in self._active_groups or group in self._pending_groups:
                self.clear_via_points(group)
            return
        pts = self._normalize_via_points(pts, group)
        if pts.ndim == 1 and n == 1:
            pts = pts[:, None]
        if pts.ndim != 2 or pts.shape[1] != n:
            raise ValueError(
                f"via-points of group '{group}' must have shape (L, {n}), got {pts.shape}"
            )
        ph = None
        if phases is not None:
            ph = as_finite_array(phases, f"phases of group '{group}'", ndim=1)
            if ph.shape[0] != pts.shape[0]:
                raise ValueError(
                    f"group '{group}': {ph.shape[0]} phases for {pts.shape[0]} via-points"
                )
            if np.any(ph < 0) or np.any(ph > 1) or np.any(np.diff(ph) < 0):
                raise ValueError(
                    f"phases of group '{group}' must be non-decreasing and within [0, 1]"
                )
            self._check_via_phases(ph, group)
        self._pending_groups[group] = (pts, ph)

    def clear_via_points(self, group: str) -> None:
        """Remove the via-point group ``group`` at the next step."""
        self._require("via_points")
        self._require_started()
        self._check_change_allowed("clear_via_points")
        if group not in self._active_groups and group not in self._pending_groups:
            raise KeyError(f"no via-point group named '{group}'")
        if group in self._active_groups:
            self._pending_groups[group] = None
        else:
            del self._pending_groups[group]

    @property
    def via_point_groups(self) -> tuple[str, ...]:
        """Names of the active via-point groups."""
        return tuple(sorted(self._active_groups))

    def _event_step(self, dt: float) -> State | None:
        """The step with the pending via-point change made by the regular step's ``event``.

        A regular step may have ``event(variant, dt)`` (DMP++'s via-point event cycle,
        docs/performance.md §4.2): it makes the change as ``_step`` would, commits it and
        returns the new state, or returns None with nothing changed when it cannot.  None
        too without such an event or for a ``dt`` that is not a float in ``(0, max_step]``:
        then :meth:`Variant.step <dmpbench.variants.interface.Variant.step>` goes on as
        without it.
        """
        run = self._regular
        event = None if run is None else getattr(run, "event", None)
        if event is None or type(dt) is not float or not 0.0 < dt <= run.limit:
            return None
        state: State | None = event(self, dt)
        if state is not None:
            self._state = state
        return state

    def _peek_changes(self) -> Changes:
        """The pending changes as one :class:`Changes`, not yet committed."""
        goal = self._pending_goal
        if not self._pending_groups:
            return NO_CHANGES if goal is None else Changes(goal=goal)
        removed: list[str] = []
        added: dict[str, tuple[FloatArray, FloatArray | None]] = {}
        for name, spec in self._pending_groups.items():
            if name in self._active_groups:
                removed.append(name)
            if spec is not None:
                added[name] = spec
        return Changes(goal=goal, removed=tuple(removed), added=added)

    def _commit_changes(self, changes: Changes) -> None:
        """Record ``changes`` as applied (after the hook succeeded)."""
        if changes.removed or changes.added:
            self._active_groups.difference_update(changes.removed)
            self._active_groups.update(changes.added)
        self._pending_goal = None
        self._pending_groups = {}
        if changes.goal is not None:
            self._goal = changes.goal
