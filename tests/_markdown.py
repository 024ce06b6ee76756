"""Reading the generated Markdown tables back, and the rules every one of them keeps."""

from __future__ import annotations

import re

#: What a value column's header must hold: its direction (dmpbench.reports.verdict.ARROWS).
DIRECTION = re.compile(r"(↓|↑|→1|\(info\))")
NA = "n/a"


def _cells(line: str) -> list[str]:
    return [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]


Table = tuple[list[str], list[str], list[list[str]]]


def markdown_tables(text: str) -> list[Table]:
    """Every table of ``text`` as ``(header, alignments, rows)``."""
    tables: list[Table] = []
    block: list[str] = []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            block.append(line)
            continue
        if len(block) >= 2:
            tables.append((_cells(block[0]), _cells(block[1]), [_cells(b) for b in block[2:]]))
        block = []
    return tables


def check_tables(tables: list[Table], where: str = "") -> None:
    """Every right-aligned (value) column states its direction; no row is all ``n/a``."""
    for head, align, rows in tables:
        values = [j for j, a in enumerate(align) if a == "---:"]
        if not values:
            continue  # a status or text table (no value columns)
        for j in values:
            assert DIRECTION.search(head[j]), f"{where}: column {head[j]!r} states no direction"
        for row in rows:
            shown = [row[j].strip("*") for j in values]
            assert any(c != NA for c in shown), f"{where}: row {row[:3]} is entirely n/a"
