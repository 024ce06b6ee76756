"""Reports: tables and figures made from metrics."""
