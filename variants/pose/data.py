"""Pose arrays, demonstrations, states and trajectories (docs/method-pose.md §1, §3).

Array convention (the variant interface and the runner's CSV carry arrays only)
----------------------------------------------------------------------------
* A **pose** is the 7-vector ``[x, y, z, q_w, q_x, q_y, q_z]`` (scalar-first
  quaternion).  :meth:`Variant.start`, :meth:`Variant.set_goal` and
  :meth:`Variant.set_via_points` of the pose variants take poses (via-points
  ``(L, 7)``); quaternions are normalised and sign-aligned, a wrong length or a
  (near) zero quaternion raises ``ValueError``.
* ``State.y`` is the pose; ``State.dy`` and ``State.ddy`` are the 6-vectors
  ``[ṗ, ω]`` and ``[p̈, ω̇]`` with the spatial angular velocity ``ω`` [rad/s] and
  acceleration ``ω̇`` [rad/s²], as movement_primitives' ``CartesianDMP`` reports
  them.  The quaternion's time derivatives ``Q̇ = ½ [0, ω] * Q`` and ``Q̈`` are the
  :class:`PoseState` fields ``dq`` and ``ddq``.
* :class:`OrientationVariant` alone uses ``y = Q`` (4,), ``dy = ω``, ``ddy = ω̇`` (3,).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ..core import quaternion as qt
from ..interface import Demo, FloatArray, State, Trajectory, as_finite_array

#: Entries of a pose ``[x, y, z, q_w, q_x, q_y, q_z]``.
POSE_DIM = 7
#: Entries of a pose's velocity and acceleration ``[ṗ, ω]``, ``[p̈, ω̇]``.
POSE_RATE_DIM = 6


# --------------------------------------------------------------------------- #
# pose arrays
# --------------------------------------------------------------------------- #
def as_poses(value: ArrayLike, name: str, ref: ArrayLike | None = None) -> FloatArray:
    """Validate pose(s) ``(..., 7)``: finite, unit quaternion (normalised), optionally sign-aligned.

    Parameters
    ----------
    value : array_like, shape (7,) or (L, 7)
        ``[x, y, z, q_w, q_x, q_y, q_z]``.
    name : str
        Used in error messages.
    ref : array_like, shape (4,), optional
        Quaternions are flipped to the hemisphere of ``ref``.
    """
    arr = as_finite_array(value, name)
    if arr.shape[-1:] != (POSE_DIM,):
        raise ValueError(
            f"{name} must be pose 7-vectors [x, y, z, qw, qx, qy, qz], got shape {arr.shape}"
        )
    q = qt.normalize(arr[..., 3:], f"quaternion of {name}")
    if ref is not None:
        q = qt.align(q, ref)
    return np.concatenate([arr[..., :3], q], axis=-1)


# init=False: Demo's __init__ (the same fields; it runs this class's __post_init__), whose
# declared signature takes array_like arguments.
@dataclass(frozen=True, eq=False, init=False)
class PoseDemo(Demo):
    """A demonstration whose ``y`` is the pose ``(m, 7)`` (positions then quaternions).

    The quaternion columns are normalised and made sign-continuous
    (:func:`dmpbench.variants.core.quaternion.unwrap`) before the derivatives are taken.
    Build one with :meth:`from_arrays`.
    """

    def __post_init__(self) -> None:
        y = as_finite_array(self.y, "PoseDemo.y", ndim=2)
        if y.shape[1] != POSE_DIM:
            raise ValueError(f"PoseDemo.y must have shape (m, 7), got {y.shape}")
        q = qt.unwrap(qt.normalize(y[:, 3:], "PoseDemo quaternions"))
        object.__setattr__(self, "y", np.column_stack([y[:, :3], q]))
        super().__post_init__()

    @classmethod
    def from_arrays(
        cls, t: ArrayLike, position: ArrayLike, quaternion: ArrayLike, derivative: str = "central"
    ) -> PoseDemo:
        """Build from times ``(m,)``, positions ``(m, 3)`` and quaternions ``(m, 4)``."""
        p = as_finite_array(position, "PoseDemo position", ndim=2)
        q = as_finite_array(quaternion, "PoseDemo quaternion", ndim=2)
        if p.shape[1] != 3 or q.shape[1] != 4 or p.shape[0] != q.shape[0]:
            raise ValueError(
                f"need positions (m, 3) and quaternions (m, 4), got {p.shape}, {q.shape}"
            )
        return cls(t, np.column_stack([p, q]), derivative=derivative)

    @property
    def position(self) -> FloatArray:
        """Positions ``(m, 3)``."""
        return self.y[:, :3]

    @property
    def quaternion(self) -> FloatArray:
        """Unit quaternions ``(m, 4)`` (sign-continuous)."""
        return self.y[:, 3:]


@dataclass
class PoseState(State):
    """The :class:`State` of a pose or orientation variant (module docstring).

    ``y = [p, Q]``, ``dy = [ṗ, ω]``, ``ddy = [p̈, ω̇]`` (``p`` empty for an orientation).

    Attributes
    ----------
    dq, ddq : numpy.ndarray, shape (4,)
        The quaternion's time derivatives ``Q̇ = ½ [0, ω] * Q`` and
        ``Q̈ = ½ [0, ω̇] * Q + ½ [0, ω] * Q̇`` (docs/method-pose.md §1).
    """

    dq: FloatArray = field(default_factory=lambda: np.zeros(4))
    ddq: FloatArray = field(default_factory=lambda: np.zeros(4))

    @property
    def position(self) -> FloatArray:
        """Position part (empty for an orientation-only state)."""
        return self.y[:-4]

    @property
    def quaternion(self) -> FloatArray:
        """Unit quaternion ``[w, x, y, z]``."""
        return self.y[-4:]

    @property
    def omega(self) -> FloatArray:
        """Spatial angular velocity ``ω`` [rad/s] (the last three entries of ``dy``)."""
        return self.dy[-3:]

    @property
    def domega(self) -> FloatArray:
        """Spatial angular acceleration ``ω̇`` [rad/s²] (the last three entries of ``ddy``)."""
        return self.ddy[-3:]


@dataclass
class PoseTrajectory:
    """Named views of a pose :class:`Trajectory` (columns as in the module docstring)."""

    t: FloatArray
    s: FloatArray
    position: FloatArray
    quaternion: FloatArray
    velocity: FloatArray
    omega: FloatArray
    acceleration: FloatArray
    domega: FloatArray

    @classmethod
    def from_trajectory(cls, traj: Trajectory) -> PoseTrajectory:
        """Split a trajectory whose ``y`` is ``(M, 7)`` poses and ``dy``, ``ddy`` ``(M, 6)``.

        Raises
        ------
        ValueError
            For other column counts.
        """
        if traj.y.shape[1] != POSE_DIM:
            raise ValueError(f"a pose trajectory has 7 columns in y, got {traj.y.shape[1]}")
        for name in ("dy", "ddy"):
            if getattr(traj, name).shape[1] != POSE_RATE_DIM:
                raise ValueError(
                    f"a pose trajectory has 6 columns [velocity, angular rate] in {name}, "
                    f"got {getattr(traj, name).shape[1]}"
                )
        y, dy, ddy = traj.y, traj.dy, traj.ddy
        return cls(traj.t, traj.s, y[:, :3], y[:, 3:], dy[:, :3], dy[:, 3:], ddy[:, :3], ddy[:, 3:])
