"""The compiled per-step work of the variants: numba's ``njit`` behind a sealed cache.

:mod:`.jit` is the one compiler (and the cache's key), :mod:`.cache` verifies the
machine code before it is used, and the control cycles compiled whole live here
(:mod:`.dmp_pp_cycle`, :mod:`.forcing_step`, :mod:`.vmp_step`); the quaternion maps
(:mod:`.quaternion_maps`) and their row-wise application (:mod:`.quaternion_rows`).
"""
