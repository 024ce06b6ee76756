"""DMP variants behind one interface.

>>> import variants
>>> sorted(variants.available())[:2]
['dmp', 'dmp_pp']
"""

from variants.base import (
    CAPABILITIES,
    CONVERGE,
    FIXED_DURATION,
    Changes,
    Demo,
    State,
    StoppingRule,
    Trajectory,
    UnsupportedFeature,
    Variant,
)
from variants.check import check_variant
from variants.dmp import ClassicalDMP, ForcingTermDMP
from variants.dmp_bio_plus import DMPBioPlus
from variants.dmp_pp import PAPER_TOLERANCES, SIMULATION_TOLERANCES, DMPPlusPlus, Tolerances
from variants.dmp_rot import DMPRot
from variants.limits import MPCClassical, MPCDMPPlusPlus
from variants.pose import ClassicalDMPPose, DMPPlusPlusPose
from variants.registry import available, create, get, register, unregister
from variants.vmp import VMP

for _cls in (ClassicalDMP, DMPPlusPlus, DMPRot, DMPBioPlus, VMP):
    register(_cls)
for _cls in (DMPPlusPlusPose, ClassicalDMPPose, MPCDMPPlusPlus, MPCClassical):  # pose, limits
    register(_cls)

__all__ = [
    "CAPABILITIES",
    "CONVERGE",
    "FIXED_DURATION",
    "PAPER_TOLERANCES",
    "SIMULATION_TOLERANCES",
    "VMP",
    "Changes",
    "ClassicalDMP",
    "DMPBioPlus",
    "DMPPlusPlus",
    "DMPRot",
    "Demo",
    "ForcingTermDMP",
    "State",
    "StoppingRule",
    "Tolerances",
    "Trajectory",
    "UnsupportedFeature",
    "Variant",
    "available",
    "check_variant",
    "create",
    "get",
    "register",
    "unregister",
]
