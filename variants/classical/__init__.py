"""The classical DMP family: DMP (Ijspeert et al. 2013), DMP-rot, DMP-bio+ (docs/method.md §2-4)."""

from .dmp import ClassicalDMP, ForcingTermDMP
from .dmp_bio_plus import DMPBioPlus
from .dmp_rot import DMPRot

__all__ = ["ClassicalDMP", "DMPBioPlus", "DMPRot", "ForcingTermDMP"]
