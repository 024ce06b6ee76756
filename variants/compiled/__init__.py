"""The compiled core: every numba function of the package, behind a sealed cache.

:mod:`.jit` is the one compiler (its :func:`~.jit.key_sources` are this package's
compiled modules), :mod:`.cache` verifies the machine code before it is used,
:mod:`.entry_points` registers the functions Python calls with their signatures
(``dmpbench compile`` and the variants' ``fit``/``start`` load them), and
:mod:`.layout` declares the packed arrays' rows.  The compiled modules are named by what
they compute: kernel values (:mod:`.basis`), the phase law (:mod:`.phase`), gatings,
recursive least squares, the phase search, DMP++'s late-goal prediction, the curve
similarity recursions, the quaternion maps (:mod:`.quaternion_maps`) and their
row-wise application (:mod:`.quaternion_rows`), and the control cycles compiled whole
(:mod:`.dmp_pp_cycle`, :mod:`.forcing_step`, :mod:`.vmp_step`, :mod:`.mpc_qp`).  Python
code calls them through the building blocks' classes (``variants/core``) and the variants.
"""
