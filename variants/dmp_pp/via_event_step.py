"""DMP++'s via-point event cycle as a regular step (docs/method.md §5.10; docs/performance.md §4.2).

The common event (one via-point group without phases set or moved, no goal move, no
measured state, online execution without a ledger) is :meth:`ViaEventStep._regular_event`:
one compiled call (:func:`~dmpbench.variants.compiled.via_cycle.via_event_cycle`) removes
the group it replaces, applies the cycle's state constraints, maps, searches, places and
adds the new points and integrates, where ``_step`` made five calls with numpy between
them; the group is kept in its packed vector (:class:`~.via_groups.PackedGroup`).
:meth:`Variant.step <dmpbench.variants.interface.Variant.step>` calls it through the
regular step's ``event`` (:class:`EventMethodStep`); it answers None, with nothing
changed, for every other change, which then takes ``_step``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..compiled.dmp_pp_cycle import CFG
from ..compiled.entry_points import NativeCall
from ..compiled.via_cycle import GROUP, packed_group_size, via_event_cycle
from ..compiled.via_event import REFUSED, UNDECIDED
from ..core.inputs import FLOAT64
from ..interface import FloatArray, State
from . import via_placement
from .online_step import OnlineStep
from .via_groups import PackedGroup, ViaPointGroup
from .via_placement import ViaPointPlacement, singular_error, warn_left_out

__all__ = ["VIA_EVENT_CYCLE", "EventMethodStep", "ViaEventStep"]

#: ``old`` of :func:`~dmpbench.variants.compiled.via_cycle.via_event_cycle` for a new group.
_NO_GROUP = np.zeros(0)
#: The event cycle's machine code, called without the dispatcher's type lookup (its arguments
#: are the execution's own arrays and the caller's checked points).
VIA_EVENT_CYCLE = NativeCall(via_event_cycle)
#: The time's entry of ``cfg``, and the number of placed points' of a packed group.
_T, _PLACED = CFG.t, GROUP.placed


class EventMethodStep:
    """:class:`~dmpbench.variants.state_pool.MethodStep` with a via-point event cycle.

    A :class:`~dmpbench.variants.state_pool.RegularStep` of its own, not a subclass: an
    attribute of a subclass's slot counted about 24 instructions more per regular cycle.

    Parameters
    ----------
    step, moved : callable
        As :class:`~dmpbench.variants.state_pool.MethodStep`'s.
    event : callable or None
        ``event(variant, dt) -> State | None``: the step with the pending via-point
        change applied, or None (nothing changed) when the change needs the hook; None
        when every change needs it.
    limit : float
        The longest ``dt`` (set by the variant, 0 before).
    """

    __slots__ = ("event", "limit", "moved", "step")

    def __init__(
        self,
        step: Callable[[Any, float], State],
        moved: Callable[[Any, float, FloatArray], State | None],
        event: Callable[[Any, float], State | None] | None,
        limit: float = 0.0,
    ) -> None:
        self.step, self.moved, self.event, self.limit = step, moved, event, limit

    def __reduce__(self) -> tuple[type[EventMethodStep], tuple[Any, ...]]:
        return (EventMethodStep, (self.step, self.moved, self.event, self.limit))


class ViaEventStep(OnlineStep, ViaPointPlacement):
    """DMP++'s regular step for a via-point event."""

    #: :meth:`_regular_event`'s constant arguments (:meth:`_prepare_events`).
    _event_setup: tuple[FloatArray, FloatArray, int, int, int]

    def _prepare_events(self, n: int) -> None:
        """The event cycle's constant arguments for ``n`` DoFs, made with the start.

        The kernel table and search scratch (:meth:`_event_arrays`), the packed group's
        size as ``head + L per_point`` and whether the search clips its phases.
        """
        N = self.basis_.n_kernels
        head = packed_group_size(0, n, N)
        table, scratch = self._event_arrays(n)
        clip = int(self.basis_.truncate is None)
        self._event_setup = (table, scratch, head, packed_group_size(1, n, N) - head, clip)

    def _regular_event(self, dt: float) -> State | None:
        """The step after one group without phases was set or moved, or None (then ``_step``).

        ``_step``'s path for that change alone, in one compiled call: the replaced group's
        removal, the state constraints, the new group's search, placement and batch, then
        eq. (1), Euler and phase.  Points left out are warned of (naming the user's call
        of ``step``) before the integration, as from ``_step``; a verdict the compiled sum
        leaves open is decided as there.  The change is committed when it succeeded.
        """
        pending = self._pending_groups
        if len(pending) != 1 or self._pending_goal is not None or self._measured is not None:
            return None
        name = next(iter(pending))  # the one group
        spec = pending[name]
        if spec is None or spec[1] is not None:  # a removal, or phases given
            return None
        points = spec[0]
        if type(points) is not np.ndarray or points.dtype is not FLOAT64:
            return None
        if not points.flags.c_contiguous:
            return None
        groups = self._groups
        old = _NO_GROUP
        kept = None  # a packed group replaced: its object holds the new group when placed
        if name in self._active_groups:
            replaced = groups[name]
            if type(replaced) is PackedGroup:
                del groups[name]
                old, kept = replaced.packed, replaced
            else:
                self._remove_group(name)
        L = points.shape[0]
        table, scratch, head, per_point, clip = self._event_setup
        packed = np.empty(head + L * per_point)
        mapped = not self._identity_scaling  # numpy's product for K_s != I (its bits)
        pool = self._pool
        state = pool.take(0.0, 0.0)
        ph = self._phase
        status = VIA_EVENT_CYCLE.call(
            self.W,
            self.P,
            self._kern,
            self._vec,
            self._cfg,
            ph.x,
            old,
            self._to_weight_space(points) if mapped else points,
            packed,
            table,
            scratch,
            pool.rows,
            mapped,
            clip,
            self.tol.via,
            via_placement.VIA_ACCELERATION_LIMIT * self._a_ref,  # the placement's own limit
            self._acc_valid,
            dt,
        )
        if status == L:  # every point placed, and advanced
            if kept is None:
                kept = PackedGroup(packed)
            else:  # only the variant's groups refer to it
                kept.packed = packed
            self._commit_event(name, kept)
            self._acc_valid = True
            state.t = self._cfg.item(_T)
            state.s = ph.x.item(0)
            return state
        if status > 0 or (old.size and old.item(_PLACED) != 0.0):
            self._acc_valid = False  # the placement or the removal changed W
        group: PackedGroup | ViaPointGroup
        if status >= REFUSED:  # placed in part or not at all: warned, then advanced
            group = PackedGroup(packed)
            warn_left_out(name, L, group.index, 4)  # _event_step, _checked_step, Variant.step
        elif status == UNDECIDED:
            view = PackedGroup(packed)
            phases, zw = view.searched_phases, view.searched_points
            index, H = self._place_near_limit(phases, zw)
            group = self._searched_group(name, phases, index, H, zw, 4)  # as above
        else:
            raise singular_error(-status - 2)
        self._commit_event(name, group)
        return self._advance(dt)

    def _commit_event(self, name: str, group: PackedGroup | ViaPointGroup) -> None:
        """The event's change committed: ``group`` is ``name``'s, nothing is pending."""
        self._groups[name] = group
        self._active_groups.add(name)
        self._pending_groups = {}
