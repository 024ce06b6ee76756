"""The bound on explicit Euler sub-steps that every compiled control cycle shares.

A constant read by compiled code is frozen into its machine code, so it lives in this
package (in the cache key); :mod:`dmpbench.variants.core.dynamics` re-exports it for the
Python side (``Variant.max_step``, docs/plugins.md §2.1).
"""

#: The most equal sub-steps one ``Variant.step`` may take: a variant that sub-steps with
#: ``h`` accepts ``dt <= MAX_SUBSTEPS * h``.
MAX_SUBSTEPS = 10_000
