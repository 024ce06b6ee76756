"""Kinematic limits: a reference variant under a velocity-tracking MPC (docs/method.md §7).

:mod:`.bounds` declares the limits, :mod:`.mpc` is the QP, :mod:`.variants` the
registered ``mpc_*`` variants.
"""

from .bounds import KinematicLimits, MPCFailure
from .variants import MPCClassical, MPCDMPPlusPlus

__all__ = ["KinematicLimits", "MPCClassical", "MPCDMPPlusPlus", "MPCFailure"]
