"""dmpbench: DMP variants behind one interface, a scenario grid, metrics and reports.

The import package ``dmpbench`` is assembled from the repository's top-level
folders (``pyproject.toml`` maps them with setuptools' ``package-dir``)::

    dmpbench            <- dmpbench/   (this file: version, the generic registry)
    dmpbench.variants   <- variants/   (the Variant interface, the variants, building blocks)
    dmpbench.scenarios  <- scenarios/  (declarative scenarios, demos)
    dmpbench.engine     <- engine/     (one cell's execution, the sweep, the run directory)
    dmpbench.metrics    <- metrics/    (metrics of executed cells)
    dmpbench.reports    <- reports/    (tables, figures, the ``dmpbench`` command line)

Imports point one way: variants <- scenarios <- engine <- metrics <- reports.  Import the
layers as ``dmpbench.variants`` etc.; the folders refuse to load under their
bare names (``import variants``), so no second copy can shadow the package.

>>> import dmpbench
>>> dmpbench.__version__
'0.2.0'
"""

from dmpbench import blas

blas.pin_kernels()  # before anything imports numpy: the same BLAS kernels on every CPU

__version__ = "0.2.0"

__all__ = ["__version__"]
