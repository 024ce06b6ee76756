"""DMP variants behind one interface.

>>> from dmpbench import variants
>>> {"dmp", "dmp_pp", "vmp"} <= set(variants.available())  # plus any plug-ins installed
True
"""

if __name__ != "dmpbench.variants":  # pragma: no cover - only a wrong import path gets here
    raise ImportError(
        "import this package as 'dmpbench.variants', not as '" + __name__ + "' "
        "(a second copy from the repository root would shadow the installed package)"
    )


from . import peers  # noqa: F401  (registers the peer adapters lazily, when installed)
from .checks.suite import check_variant
from .classical.dmp import ClassicalDMP, ForcingTermDMP
from .classical.dmp_bio_plus import DMPBioPlus
from .classical.dmp_rot import DMPRot
from .dmp_pp.primitive import DMPPlusPlus
from .dmp_pp.tolerances import PAPER_TOLERANCES, SIMULATION_TOLERANCES, Tolerances
from .interface import (
    CAPABILITIES,
    CONVERGE,
    FIXED_DURATION,
    NO_CHANGES,
    Changes,
    Demo,
    FloatArray,
    State,
    StoppingRule,
    Trajectory,
    UnsupportedFeature,
    Variant,
)
from .kinematic_limits.variants import MPCClassical, MPCDMPPlusPlus
from .pose.primitive import ClassicalDMPPose, DMPPlusPlusPose
from .registry import available, configured, create, get, is_ranked, register, unregister
from .vmp.primitive import VMP

for _cls in (ClassicalDMP, DMPPlusPlus, DMPRot, DMPBioPlus, VMP):
    register(_cls)
for _other in (DMPPlusPlusPose, ClassicalDMPPose, MPCDMPPlusPlus, MPCClassical):  # pose, limits
    register(_other)

__all__ = [
    "CAPABILITIES",
    "CONVERGE",
    "FIXED_DURATION",
    "NO_CHANGES",
    "PAPER_TOLERANCES",
    "SIMULATION_TOLERANCES",
    "VMP",
    "Changes",
    "ClassicalDMP",
    "DMPBioPlus",
    "DMPPlusPlus",
    "DMPRot",
    "Demo",
    "FloatArray",
    "ForcingTermDMP",
    "State",
    "StoppingRule",
    "Tolerances",
    "Trajectory",
    "UnsupportedFeature",
    "Variant",
    "available",
    "check_variant",
    "configured",
    "create",
    "get",
    "is_ranked",
    "register",
    "unregister",
]
