"""Cartesian poses (position + unit quaternion) for the position variants (paper eq. (9))."""

from .data import PoseDemo, PoseState, PoseTrajectory
from .primitive import ClassicalDMPPose, DMPPlusPlusPose, PoseVariant, position_stopping

__all__ = [
    "ClassicalDMPPose",
    "DMPPlusPlusPose",
    "PoseDemo",
    "PoseState",
    "PoseTrajectory",
    "PoseVariant",
    "position_stopping",
]
