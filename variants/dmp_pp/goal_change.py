"""DMP++'s goal changes: the paper's final-position update or a re-timed remainder.

docs/method.md §5.9 (the final-position downdate and update, eqs. (12)-(15)) and §5.13
(a goal move the paper's update cannot follow, ``late_goal="retime"``): the compiled
cycle predicts the update's effect; :class:`GoalChange` records a followed change, or
plans the rest of the motion anew (:func:`.late_goal.plan_remainder`).  Called only on
goal events, never on the plain step path.
"""

from __future__ import annotations

import warnings

from ..compiled.dmp_pp_cycle import VEC, change_goal
from ..compiled.late_goal import FOLLOWS
from ..core.canonical import CanonicalSystem
from ..core.rls import replace_values
from ..interface import FloatArray
from .constraints import ConstraintSet
from .late_goal import plan_remainder
from .via_groups import VIA_ACCELERATION_LIMIT, PackedGroup, ViaPointGroup, ViaPointsLeftOut

__all__ = ["GoalChange"]


class GoalChange(ConstraintSet):
    """The goal-change events of DMP++: followed by the paper's update, or re-timed."""

    def _change_goal(self, goal: FloatArray) -> None:
        """The paper's final-position update, or a re-timed remainder when it cannot follow.

        docs/method.md §5.13: with ``late_goal="retime"`` the update's effect is
        predicted first (:func:`~dmpbench.variants.dmp_pp.late_goal.paper_update_effect`);
        if it would leave more than ``late_goal_tol`` of the goal moves undelivered, or
        jolt the acceleration, the rest of the motion is re-timed instead.
        """
        self._vec[VEC.goal] = goal
        verdict = change_goal(
            self.W,
            self.P,
            self._kern,
            self._vec,
            self._cfg,
            self._phase.x,
        )
        self._after_goal_change(verdict)

    def _after_goal_change(self, verdict: int) -> None:
        """Record a followed goal change, or re-time the remainder (``verdict`` != FOLLOWS)."""
        if verdict != FOLLOWS:
            self._retime_remainder(self._vec[VEC.gw_new].copy())
            return
        self._acc_valid = False
        if self._ledger is not None:
            self._ledger["final_p"] = (
                self._phi1.copy(),
                self._vec[VEC.gw].copy(),
                self.tol.final[0],
            )

    def _move_final_position(self, gw: FloatArray, Ph: FloatArray | None = None) -> None:
        """Downdate the old final position and add the new one ``gw`` (eqs. (12)-(15)).

        Done as the exact rank-1 value replacement of
        :func:`dmpbench.variants.core.rls.replace_values` (P is unchanged by the pair);
        ``gw`` is the goal in weight space, ``Ph`` is ``P phi(1)`` when the caller has it.
        """
        rf = self.tol.final[0]
        replace_values(self.W, self.P, self._phi1, gw - self._vec[VEC.gw], rf, Ph)
        self._acc_valid = False
        self._vec[VEC.gw] = gw
        if self._ledger is not None:
            self._ledger["final_p"] = (self._phi1.copy(), gw.copy(), rf)

    def _retime_remainder(self, gw: FloatArray) -> None:
        """Re-time the rest of the motion towards the goal ``gw`` (docs/method.md §5.13).

        The prior reference on ``[s, 1]`` (the execution's prior: ``W_0``, the previous
        remainder's prior, or with ``warm_start`` the previous execution's adapted weights)
        becomes the prior ``W_r`` of a new execution over the whole phase
        (:func:`.late_goal.plan_remainder`), with
        ``P = P_0``; the init batch pins the current state at ``s = 0`` and the
        new goal at ``s = 1``, and the via-points not yet passed are re-added at
        their phases mapped onto the new execution.  Its duration is the time
        left, lengthened until the plan's peak acceleration is within the
        reference's own (at most the whole duration).
        """
        assert isinstance(self._phase, CanonicalSystem)  # re-timing is online-only
        s_now = min(max(self._phase.s, 0.0), 1.0)
        T_left = (1.0 - s_now) / self._phase.sdot_d
        yw = self._to_weight_space(self._y)
        acc = self._acc_row.copy() if self._acc_valid else self._acceleration()
        vw, aw = self._dy @ self._KsinvT, acc @ self._KsinvT
        stretch = 1.0 / (1.0 - s_now) if s_now < 1.0 else None
        groups: dict[str, ViaPointGroup | PackedGroup] = {
            name: g.future(s_now, stretch, self.basis_) for name, g in self._groups.items()
        }
        # The un-adapted prior's remainder, not the adapted W's: the adapted weights carry
        # the goals and via-points of the past, which would outlive their removal and
        # accumulate over repeated re-timings (docs/method.md §5.13, "Long executions").
        W_r, W, P, T, via_kept = plan_remainder(
            self.basis_,
            self._W_prior,
            self.P0_,
            s_now,
            self._grid,
            lambda sd: self._endpoint_batch(yw, vw, aw, gw, sd)[:3],
            [(g.H, g.Z, g.r) for g in groups.values() if g.r.size],
            self._ddphi_grid,
            self._scaling_T(),
            (T_left, self.duration, self._a_ref, self._phase.shortest_duration()),
            VIA_ACCELERATION_LIMIT * self._a_ref,
        )
        if not via_kept:  # the plan cannot meet them (docs/method.md §5.10): left out
            if any(g.index.size for g in groups.values()):
                warnings.warn(
                    f"dmp_pp: the re-timed remainder leaves out the via-points of "
                    f"{sorted(groups)}: meeting them would exceed {VIA_ACCELERATION_LIMIT:g} "
                    "times the demo's peak acceleration (docs/method.md §5.10)",
                    ViaPointsLeftOut,
                    stacklevel=4,
                )
            groups = {name: g.future(s_now, None, self.basis_) for name, g in groups.items()}
        if self._W_whole is None:
            self._W_whole = self.W.copy()
        self.W, self.P = W, P
        self._W_prior = W_r
        self._groups = groups
        self._vec[VEC.gw] = gw
        self._retimed = True
        self._phase = CanonicalSystem(*self._canonical_gains)
        self._phase.reset(T)
        sd = self._phase.sdot
        self._set_acceleration_rows(sd)
        self._restart_phase()
        if self._ledger is not None:
            self._ledger.clear()
            self._record(*self._endpoint_batch(yw, vw, aw, gw, sd))
            for name, g in groups.items():
                self._record(g.H, g.Z, g.r, [("via", name, j) for j in g.index])
