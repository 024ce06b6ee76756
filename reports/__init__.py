"""Reports: tables and figures made from metrics."""

if __name__ != "dmpbench.reports":  # pragma: no cover - only a wrong import path gets here
    raise ImportError(
        "import this package as 'dmpbench.reports', not as '" + __name__ + "' "
        "(a second copy from the repository root would shadow the installed package)"
    )
