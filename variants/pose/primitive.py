"""Cartesian pose (position + unit quaternion) for any position variant (paper Sec. 2, eq. (9)).

Orientation is encoded as a 3-D "position" ``η = log(Q * Q̄_0)`` (paper Sec. 2,
docs/method-pose.md §3) and run by an unchanged position variant; the result
is decoded with ``Q = exp(η) * Q_0``, ``ω = J_η η̇`` and ``ω̇ = J_η η̈ + J̇_η η̇``
(eqs. (20), (21), (25)).  The paper's alternative, integrating eq. (9)
``ω̇ = ω̇_s - D(ω - ω_s) - K log(Q * Q̄_s)`` on S³, is equivalent for a
velocity-resolved robot and is not implemented (docs/method-pose.md §3 (b)).

The arrays, demonstrations and states are those of :mod:`.data`.

Variants
--------
``dmp_pp_pose`` (DMP++) and ``dmp_pose`` (classical DMP, for a fair comparison)
run one position instance and one orientation instance of the same variant with
identical phase laws.  Via-point phases found by the position instance's
search are given to the orientation instance (docs/method-pose.md §5.6, the
default it suggests).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ..classical.dmp import ClassicalDMP
from ..core import quaternion as qt
from ..dmp_pp.primitive import DMPPlusPlus
from ..interface import (
    CONVERGE,
    Changes,
    Demo,
    FloatArray,
    State,
    StoppingRule,
    Variant,
    per_instance,
)
from .data import POSE_DIM, PoseState, as_poses

_PASSED = frozenset({"online_goal", "via_points"})
#: The (empty) position part of an orientation-only decoding.
_NO_POSITION = np.zeros(0)


def _decoded_size(k: int) -> int:
    """Length of a :func:`~.quaternion.decode_pose` result for ``k`` position coordinates."""
    return 3 * k + 18


def _pose_state(t: float, s: float, out: FloatArray, k: int) -> PoseState:
    """A :class:`PoseState` of views of a :func:`~.quaternion.decode_pose` result ``out``.

    ``k`` is the number of position coordinates (3 for a pose, 0 for an orientation);
    ``out`` is ``[p, Q | ṗ, ω | p̈, ω̇ | Q̇ | Q̈]``.
    """
    y, dy = k + 4, 2 * k + 7
    ddy = 3 * k + 10
    return PoseState(
        t,
        s,
        out[:y],
        out[y:dy],
        out[dy:ddy],
        dq=out[ddy : ddy + 4],
        ddq=out[ddy + 4 : ddy + 8],
    )


# --------------------------------------------------------------------------- #
# orientation through any position variant
# --------------------------------------------------------------------------- #
class OrientationVariant(Variant):
    """Run a 3-DoF position variant on ``η = log(Q * Q̄_0)`` (paper Sec. 2).

    ``y`` is the unit quaternion ``Q`` (4,), ``dy = ω`` and ``ddy = ω̇`` (3,), the
    spatial angular velocity and acceleration (``Q̇``, ``Q̈``: :class:`PoseState`).  The demo
    (``Demo`` with ``y`` of shape ``(m, 4)``) is encoded relative to its first
    sample with :func:`dmpbench.variants.core.quaternion.log_sequence`; an execution from
    ``Q_0`` towards ``Q_g`` runs the inner variant from ``0`` to
    ``logdiff(Q_g, Q_0)``; via-points map the same way (docs/method-pose.md §3).

    Parameters
    ----------
    inner : Variant
        An unfitted 3-DoF position variant.
    """

    name = "orientation"

    @per_instance("orientation")
    def label(self) -> str:
        """The inner variant's label, marked ``(orientation)``."""
        return f"{self.inner.label or self.inner.name} (orientation)"

    @per_instance(frozenset({"orientation"}))
    def capabilities(self) -> frozenset[str]:
        """``orientation`` and the inner variant's ``online_goal`` and ``via_points``."""
        return frozenset(self.inner.capabilities & _PASSED) | {"orientation"}

    @per_instance(CONVERGE)
    def stopping(self) -> StoppingRule:
        """The inner variant's stopping rule."""
        return self.inner.stopping

    def __init__(self, inner: Variant) -> None:
        super().__init__()
        if not isinstance(inner, Variant):
            raise TypeError(f"inner must be a Variant, got {type(inner).__name__}")
        self.inner = inner

    # ------------------------------------------------------------ validation
    def _normalize_point(
        self, value: FloatArray, name: str, start: FloatArray | None
    ) -> FloatArray:
        """Unit quaternion; a goal is sign-aligned with the start ``Q_0``."""
        q = qt.normalize(value, name)
        return q if start is None else qt.align(q, start)

    def _normalize_via_points(self, points: FloatArray, group: str) -> FloatArray:
        """Via-point orientations ``(L, 4)``, normalised and sign-aligned with ``Q_0``."""
        return qt.align(qt.normalize(points, f"via-point quaternions of '{group}'"), self._q0)

    # ---------------------------------------------------------------- hooks
    def _fit(self, demo: Demo) -> None:
        if demo.n_dof != 4:
            raise ValueError(f"orientation demo must have quaternions (m, 4), got n = {demo.n_dof}")
        q = qt.normalize(demo.y, "demo quaternions")
        eta = qt.log_sequence(q, q[0])
        self.inner.fit(Demo(demo.t, eta, derivative=demo.derivative))

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        self._q0 = y0
        st = self.inner.start(np.zeros(3), qt.logdiff(goal, y0), duration)
        return self._decode(st)

    def _step_limit(self) -> float:
        """The inner variant's longest step."""
        return self.inner.max_step

    def encode(self, q: ArrayLike) -> FloatArray:
        """``logdiff(Q, Q_0)`` of orientation(s) ``(..., 4)`` for the running execution."""
        return qt.logdiff(q, self._q0)

    def _step(self, dt: float, changes: Changes) -> State:
        inner = self.inner
        if changes.goal is not None:
            inner.set_goal(self.encode(changes.goal))
        for name in changes.removed:
            if name not in changes.added:
                inner.clear_via_points(name)
        for name, (pts, ph) in changes.added.items():
            inner.set_via_points(name, self.encode(pts), ph)
        return self._decode(inner.step(dt))

    def _decode(self, st: State) -> PoseState:
        """The orientation state of the inner state ``st`` (:func:`~.quaternion.decode_pose`)."""
        out = np.empty(_decoded_size(0))
        qt.decode_pose(_NO_POSITION, _NO_POSITION, _NO_POSITION, st.y, st.dy, st.ddy, self._q0, out)
        return _pose_state(st.t, st.s, out, 0)

    @property
    def reference(self) -> FloatArray:
        """The start orientation ``Q_0`` (4,) of the running execution, the encoding's reference."""
        self._require_started()
        return self._q0.copy()

    def advance(self, dt: float) -> State:
        """Advance by ``dt`` without decoding; return the inner variant's new state.

        With nothing pending (the usual cycle) only the inner variant steps;
        pending goal or via-point changes take the full :meth:`step`.  The
        caller decodes it with :meth:`pose_state`, which also sets :attr:`state`
        (:class:`PoseVariant` decodes its position part in the same call).
        """
        if self._pending_goal is not None or self._pending_groups:
            self.step(dt)
        else:
            self.inner.step(dt)
        return self.inner.state

    def pose_state(self, sp: State, si: State) -> PoseState:
        """The pose state of a position state ``sp`` and this variant's inner state ``si``.

        One compiled call decodes the orientation and stacks the pose ``[p, Q]``
        (:func:`~.quaternion.decode_pose`); this variant's :attr:`~Variant.state`
        is set to views of the orientation part of the same result.
        """
        out = np.empty(_decoded_size(3))
        qt.decode_pose(sp.y, sp.dy, sp.ddy, si.y, si.dy, si.ddy, self._q0, out)
        st = _pose_state(sp.t, sp.s, out, 3)
        self._state = PoseState(si.t, si.s, st.y[3:], st.dy[3:], st.ddy[3:], dq=st.dq, ddq=st.ddq)
        return st


def _position_stopping(variant: PoseVariant) -> StoppingRule:
    """The stopping rule of a pose variant's position variant."""
    return variant.position_variant.stopping


def position_stopping(position_class: type[Variant]) -> per_instance[StoppingRule]:
    """A pose variant's ``stopping``: its position variant's, declared as ``position_class``'s.

    Set it in the class body beside :attr:`PoseVariant.position_class`.
    """
    return per_instance(position_class.stopping)(_position_stopping)


# --------------------------------------------------------------------------- #
# position + orientation
# --------------------------------------------------------------------------- #
class PoseVariant(Variant):
    """Position and orientation together: 7-vector poses through one interface.

    Subclasses set :attr:`position_class` and declare its stopping rule,
    ``stopping = position_stopping(position_class)``; both the position and the
    orientation instance are built from it with the constructor keywords
    (``orientation_params`` overrides them for the orientation).

    Parameters
    ----------
    orientation_params : dict, optional
        Keywords overriding ``params`` for the orientation instance.
    **params
        Hyper-parameters of the underlying position variant.
    """

    position_class: ClassVar[type[Variant]]
    #: The keyword reaches both position-variant instances through ``**params``.
    basis_parameter = "n_kernels"

    #: The position variant's stopping rule; a subclass declares its position class's
    #: (:func:`position_stopping`), which :meth:`__init_subclass__` checks, so that the
    #: class reports what its instances run.
    stopping = per_instance(CONVERGE)(_position_stopping)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Refuse a subclass whose declared :attr:`stopping` is not its position class's."""
        super().__init_subclass__(**kwargs)
        position = cls.__dict__.get("position_class")
        if position is not None and cls.stopping != position.stopping:
            raise TypeError(
                f"{cls.__name__} declares the stopping rule {cls.stopping!r}, but its "
                f"instances run {position.__name__}'s {position.stopping!r}: declare "
                f"stopping = position_stopping({position.__name__}) in the class"
            )

    #: Pose variants run on pose scenarios only (7-vector goals and via-points).
    requires: ClassVar[frozenset[str]] = frozenset({"orientation"})

    def __init__(self, orientation_params: dict[str, Any] | None = None, **params: Any) -> None:
        super().__init__()
        self.orientation_params = orientation_params
        self.params = dict(params)
        self.position_variant = self.position_class(**params)
        self.orientation_variant = OrientationVariant(
            self.position_class(**{**params, **(orientation_params or {})})
        )

    @property
    def basis_size(self) -> int | None:
        """The position variant's basis size (the orientation's may be overridden)."""
        return self.position_variant.basis_size

    # ------------------------------------------------------------ validation
    def _normalize_point(
        self, value: FloatArray, name: str, start: FloatArray | None
    ) -> FloatArray:
        """A pose 7-vector (unit quaternion); a goal's is sign-aligned with the start's."""
        return as_poses(value, name, ref=None if start is None else start[3:])

    def _normalize_via_points(self, points: FloatArray, group: str) -> FloatArray:
        """Via-point poses ``(L, 7)`` (one 7-vector is one point), sign-aligned with the start."""
        assert self._y0 is not None  # set_via_points() requires start(), which sets it
        return as_poses(np.atleast_2d(points), f"via-points of group '{group}'", self._y0[3:])

    @property
    def via_point_phases(self) -> dict[str, FloatArray]:
        """Assigned via-point phases (of the position instance, shared by orientation)."""
        return dict(getattr(self.position_variant, "via_point_phases", {}))

    # ---------------------------------------------------------------- hooks
    def _fit(self, demo: Demo) -> None:
        if demo.n_dof != POSE_DIM:
            raise ValueError(f"pose demo must have y of shape (m, 7), got n = {demo.n_dof}")
        self.position_variant.fit(
            Demo(demo.t, demo.y[:, :3], demo.dy[:, :3], demo.ddy[:, :3], demo.derivative)
        )
        self.orientation_variant.fit(Demo(demo.t, demo.y[:, 3:], derivative=demo.derivative))

    def _start(self, y0: FloatArray, goal: FloatArray, duration: float) -> State:
        ori = self.orientation_variant
        sp = self.position_variant.start(y0[:3], goal[:3], duration)
        ori.start(y0[3:], goal[3:], duration)
        return ori.pose_state(sp, ori.inner.state)

    def _step_limit(self) -> float:
        """The shorter of the position and orientation variants' longest steps."""
        return min(self.position_variant.max_step, self.orientation_variant.max_step)

    def _step(self, dt: float, changes: Changes) -> State:
        pos, ori = self.position_variant, self.orientation_variant
        if changes:
            if changes.goal is not None:
                pos.set_goal(changes.goal[:3])
            for name in changes.removed:
                if name not in changes.added:
                    pos.clear_via_points(name)
            for name, (pts, ph) in changes.added.items():
                pos.set_via_points(name, pts[:, :3], ph)
        sp = pos.step(dt)
        if changes:
            # Orientation after position, so that searched phases can be shared
            # (docs/method-pose.md §5.6).
            found = getattr(pos, "via_point_phases", None) or {}
            used = getattr(pos, "via_point_indices", None) or {}
            if changes.goal is not None:
                ori.set_goal(changes.goal[3:])
            for name in changes.removed:
                # a group whose points were all refused is not in the orientation instance
                if name not in changes.added and name in ori.via_point_groups:
                    ori.clear_via_points(name)
            for name, (pts, ph) in changes.added.items():
                if ph is None and name in used:
                    # only the points the position instance placed (docs/method.md §5.10)
                    pts, ph = pts[used[name]], found[name]
                ori.set_via_points(name, pts[:, 3:], ph)
        return ori.pose_state(sp, ori.advance(dt))


class DMPPlusPlusPose(PoseVariant):
    """DMP++ on Cartesian pose (paper Sec. 5): position and ``log(Q * Q̄_0)`` orientation."""

    name = "dmp_pp_pose"
    label = "DMP++ (pose)"
    capabilities = frozenset({"online_goal", "via_points", "orientation"})
    position_class = DMPPlusPlus
    stopping = position_stopping(DMPPlusPlus)


class ClassicalDMPPose(PoseVariant):
    """The classical DMP on Cartesian pose, orientation in ``log(Q * Q̄_0)`` (for comparison)."""

    name = "dmp_pose"
    label = "DMP (pose)"
    capabilities = frozenset({"online_goal", "orientation"})
    position_class = ClassicalDMP
    stopping = position_stopping(ClassicalDMP)
