"""Cartesian poses (position + unit quaternion) for the position variants (paper eq. (9))."""

from .primitive import ClassicalDMPPose, DMPPlusPlusPose, PoseDemo, PoseState, PoseTrajectory

__all__ = ["ClassicalDMPPose", "DMPPlusPlusPose", "PoseDemo", "PoseState", "PoseTrajectory"]
