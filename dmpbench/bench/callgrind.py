"""Read callgrind's dump files: the trigger label, the total and the cost of each function.

Only what the gate needs of the callgrind format (valgrind's manual, "Callgrind Format
Specification"): the ``desc: Trigger:`` header naming the client request that wrote the
dump, the ``summary:`` total and, for the blame table, each function's *exclusive*
cost (cost lines of ``fn=`` blocks, not the inclusive cost lines that follow a
``calls=`` line).  Counted events: ``Ir`` (instructions executed) only, callgrind's
default without cache simulation.

Functions without a symbol (JIT-compiled code, loaded from a cache without an ELF symbol
table, or a stripped library's) have names like ``0x000000000c2f6a40``; their addresses
change from run to run, so they are summed under :data:`UNSYMBOLIZED`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

#: The name under which the costs of functions without a symbol are summed.
UNSYMBOLIZED = "[code without symbols: JIT-compiled or stripped]"
_TRIGGER = "desc: Trigger: Client Request: "
_NAME = re.compile(r"^\((\d+)\)(?: (.*))?$")
_HEX = re.compile(r"^0x[0-9a-fA-F]+$")


@dataclass
class Dump:
    """One callgrind dump.

    Attributes
    ----------
    label : str or None
        The label of the ``CALLGRIND_DUMP_STATS_AT`` request that wrote it (None for
        other triggers, e.g. program termination).
    total : int
        Instructions counted in the dump.
    functions : dict of str to int
        Exclusive instructions per function (``object:function``).
    """

    label: str | None
    total: int
    functions: dict[str, int] = field(default_factory=dict)


def read_dump(path: str | Path) -> Dump:
    """Parse one dump file (``--compress-strings`` and ``--compress-pos`` either way).

    Raises
    ------
    ValueError
        If the file is not a callgrind dump with ``Ir`` as its first event.
    """
    p = Path(path)
    label: str | None = None
    total: int | None = None
    names: dict[str, dict[str, str]] = {"ob": {}, "fn": {}}
    current_ob = current_fn = ""
    functions: dict[tuple[str, str], int] = {}
    after_calls = False
    events_ok = False
    with p.open(encoding="utf-8", errors="replace") as fh:
        for raw in fh:
            line = raw.rstrip("\n")
            if not line:
                continue
            head = line[0]
            if head.isdigit() or head in "+-*":
                if after_calls:  # the inclusive cost of a call: not the caller's own
                    after_calls = False
                    continue
                parts = line.split()
                if len(parts) >= 2:
                    key = (current_ob, current_fn)
                    functions[key] = functions.get(key, 0) + int(parts[1])
                continue
            if line.startswith("calls="):
                after_calls = True
                continue
            if line.startswith(_TRIGGER):
                label = line[len(_TRIGGER) :]
            elif line.startswith("events:"):
                events_ok = line.split()[1:2] == ["Ir"]
            elif line.startswith("positions:") and line.split()[1:] != ["line"]:
                raise ValueError(f"{p}: positions {line.split()[1:]}: counted with --dump-instr?")
            elif line.startswith("summary:"):
                total = int(line.split()[1])
            elif line.startswith(("ob=", "fn=")):
                kind, value = line[:2], line[3:]
                resolved = _resolve(names[kind], value)
                if kind == "ob":
                    current_ob = resolved
                else:
                    current_fn = resolved
            elif line.startswith(("cob=", "cfn=", "cfi=", "cfl=")):
                kind = line[1:3]
                if kind in names:
                    _resolve(names[kind], line[4:])  # defines a compressed name for later
    if not events_ok or total is None:
        raise ValueError(f"{p}: not a callgrind dump of instructions (events: Ir, summary:)")
    return Dump(label, total, _group(functions))


def _resolve(table: dict[str, str], value: str) -> str:
    m = _NAME.match(value)
    if m is None:
        return value
    ident, name = m.groups()
    if name is not None:
        table[ident] = name
        return name
    return table.get(ident, f"({ident})")


def _group(functions: dict[tuple[str, str], int]) -> dict[str, int]:
    out: dict[str, int] = {}
    for (ob, fn), cost in functions.items():
        name = UNSYMBOLIZED if _HEX.match(fn) else f"{Path(ob).name}:{fn}" if ob else fn
        out[name] = out.get(name, 0) + cost
    return out


def read_dumps(directory: str | Path, prefix: str = "callgrind.out") -> dict[str, Dump]:
    """Every labelled dump in ``directory``, by label.

    Raises
    ------
    ValueError
        If two dumps carry the same label.
    """
    out: dict[str, Dump] = {}
    for path in sorted(Path(directory).glob(f"{prefix}*")):
        dump = read_dump(path)
        if dump.label is None:
            continue
        if dump.label in out:
            raise ValueError(f"{directory}: two dumps are labelled {dump.label!r}")
        out[dump.label] = dump
    return out
