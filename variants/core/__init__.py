"""The building blocks every variant is made of, each written once.

Phase systems (:mod:`.canonical`), kernel bases (:mod:`.kernels`), gating
(:mod:`.gating`), the GMP regressor (:mod:`.gmp`), spatial scaling
(:mod:`.scaling`), recursive least squares (:mod:`.rls`), the via-point phase
search (:mod:`.phase_search`), the time-domain reference (:mod:`.reference`),
unit-quaternion maps (:mod:`.quaternion`), input validation (:mod:`.inputs`)
and the transformation system's gains and Euler sub-steps (:mod:`.dynamics`).
"""
