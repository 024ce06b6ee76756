"""The ``dmpbench list`` subcommand: the registered variants, scenarios, suites and metrics."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from .check import add_plugin_argument, load_plugins
from .common import load_registries

if TYPE_CHECKING:
    from ...metrics.registry import Metric

#: Suites with more members than this are summarised in one line by ``list``.
LIST_SUITE_LIMIT = 50


def metric_declaration(m: Metric) -> str:
    """``units: ...; better: ...`` (sub-rows' own directions in parentheses; ``timing``)."""
    better = str(m.better)
    if m.sub_better:
        better += " (" + ", ".join(f"{k}: {v}" for k, v in m.sub_better.items()) + ")"
    timing = "; timing (wall time, left out of comparisons)" if m.timing else ""
    return f"units: {m.units or '-'}; better: {better}{timing}"


def list_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``dmpbench list``."""
    p.add_argument(
        "what",
        nargs="?",
        default="all",
        choices=("all", "variants", "scenarios", "suites", "metrics"),
    )
    p.add_argument(
        "--all",
        action="store_true",
        help=f"list every scenario of large suites (over {LIST_SUITE_LIMIT} members) too",
    )
    add_plugin_argument(p)


def run_list(args: argparse.Namespace) -> int:
    """``dmpbench list``: print the registries (and plug-ins that failed to load)."""
    load_registries()
    broken = load_plugins(args)
    from ... import variants
    from ...metrics import registry as mreg
    from ...scenarios import scenario as sc
    from ...variants import peers

    out: list[str] = []
    if args.what in ("all", "variants"):
        out.append("variants:")
        names = variants.available()
        configured = {n: variants.configured(n) for n in names}  # the default parameters
        width = max([30, *(len(v.label) for v in configured.values())])
        for name, v in configured.items():
            caps = ", ".join(sorted(v.capabilities)) or "-"
            out.append(f"  {name:<16} {v.label:<{width}} capabilities: {caps}")
        missing = peers.missing_peers()
        if missing:
            absent = ", ".join(p.name for p in missing)
            libraries = ", ".join(dict.fromkeys(p.distribution for p in missing))
            out.append(f"  ({absent}: the peer libraries' primitives ({libraries}), not installed;")
            out.append(f"   get them with: {peers.INSTALL_HINT})")
    members: dict[str, list[str]] = {}
    unavailable: dict[str, str] = {}
    for name in sc.suites():
        try:
            members[name] = sc.suite(name)
        except ValueError as exc:  # e.g. an optional data package is not installed
            unavailable[name] = str(exc)
    large = {n: m for n, m in members.items() if len(m) > LIST_SUITE_LIMIT and not args.all}
    hidden = {x for m in large.values() for x in m}
    if args.what in ("all", "scenarios"):
        out.append("scenarios:")
        for name in sc.available():
            if name in hidden:
                continue
            s = sc.get(name)
            needs = ", ".join(sorted(s.capabilities)) or "-"
            fig = f"[{s.figure}] " if s.figure else ""
            out.append(f"  {name:<22} {fig}{s.description} (needs: {needs})")
        for name, m in large.items():
            out.append(f"  ({len(m)} scenarios of suite '{name}': dmpbench list scenarios --all)")
    if args.what in ("all", "suites"):
        out.append("suites:")
        for name, m in members.items():
            shown = ", ".join(m) if name not in large else f"{len(m)} scenarios ({m[0]}, ...)"
            out.append(f"  {name:<16} {shown}")
        for name, why in unavailable.items():
            out.append(f"  {name:<16} (unavailable: {why})")
    if args.what in ("all", "metrics"):
        out.append("metrics:")
        for name in mreg.available():
            declared = mreg.get(name)
            first = declared.description.splitlines()[0] if declared.description else ""
            out.append(f"  {name:<28} {first}")
            out.append(f"  {'':<28} {metric_declaration(declared)}")
    if broken:
        out += ["broken plug-ins:", *(f"  {line}" for line in broken)]
    print("\n".join(out))
    return 0
