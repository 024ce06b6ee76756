"""The peer libraries' primitives as variants (the optional extra ``peers``).

Each adapter is one small module wrapping one class of an independent Python
library behind the :class:`~dmpbench.variants.interface.Variant` interface:

========================  ==============================================  ===================
variant                   what it runs                                    library
========================  ==============================================  ===================
``mp_dmp``                ``movement_primitives.dmp.DMP``                 movement_primitives
``mp_cartesian_dmp``      ``movement_primitives.dmp.CartesianDMP`` (pose) movement_primitives
``mp_promp``              ``movement_primitives.promp.ProMP``,            movement_primitives
                          via-points and goals by conditioning
``pydmps_dmp``            ``pydmps.dmp_discrete.DMPs_discrete``           pydmps
========================  ==============================================  ===================

Each runs with the grid's basis size (docs/method-scenarios.md §5).  The three
movement_primitives adapters have a second entry, ``NAME@defaults``, with the
library's default configuration (10 weights per dimension): shown in the full
tables, not ranked (:func:`dmpbench.variants.registry.is_ranked`).  pydmps has no
default number of kernels, hence no such entry.

Importing this package imports none of the libraries.  :func:`register_peers`
is a lazy source of the variant registry (:meth:`dmpbench.registry.Registry.add_source`):
it registers an adapter only when every module its library needs can be found
(:func:`importlib.util.find_spec`, which does not import it); the adapters
import their library on first use (``fit``).  Without the extra nothing is
registered and ``dmpbench list`` prints :data:`INSTALL_HINT`.  docs/peers.md
describes the adapters and where their numbers differ from ours.

>>> from dmpbench.variants import peers
>>> [p.name for p in peers.PEERS if "@" not in p.name]
['mp_cartesian_dmp', 'mp_dmp', 'mp_promp', 'pydmps_dmp']
>>> [p.name for p in peers.PEERS if "@" in p.name]
['mp_cartesian_dmp@defaults', 'mp_dmp@defaults', 'mp_promp@defaults']
>>> peers.INSTALL_HINT
"pip install 'dmpbench[peers]'"
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from importlib import metadata

from ..interface import Variant
from ..registry import VARIANTS

#: How to install the peer libraries (the optional extra of ``pyproject.toml``).
INSTALL_HINT = "pip install 'dmpbench[peers]'"


@dataclass(frozen=True)
class Peer:
    """One adapter: the variant name, its module and class, and what it needs.

    Attributes
    ----------
    name : str
        Registry name of the variant.
    module : str
        Module of this package holding the adapter.
    cls : str
        Class name of the adapter in ``module``.
    distribution : str
        The library's distribution name on PyPI (its version goes into the label).
    imports : tuple of str
        Top-level modules that must be importable (the library and what it imports).
    """

    name: str
    module: str
    cls: str
    distribution: str
    imports: tuple[str, ...]

    @property
    def installed(self) -> bool:
        """True when every module of :attr:`imports` can be found (none is imported)."""
        return all(_findable(m) for m in self.imports)

    def load(self) -> type[Variant]:
        """Import the adapter module (not the library) and return the adapter class."""
        mod = importlib.import_module(f"{__name__}.{self.module}")
        cls: type[Variant] = getattr(mod, self.cls)
        return cls


_MP = ("movement_primitives", "pytransform3d")  # movement_primitives.dmp imports pytransform3d
_MPP = ("movement_primitives",)  # movement_primitives.promp

#: Every adapter, by variant name.
PEERS: tuple[Peer, ...] = (
    Peer("mp_cartesian_dmp", "mp_cartesian_dmp", "MPCartesianDMP", "movement-primitives", _MP),
    Peer(
        "mp_cartesian_dmp@defaults",
        "mp_cartesian_dmp",
        "MPCartesianDMPDefaults",
        "movement-primitives",
        _MP,
    ),
    Peer("mp_dmp", "mp_dmp", "MPDMP", "movement-primitives", _MP),
    Peer("mp_dmp@defaults", "mp_dmp", "MPDMPDefaults", "movement-primitives", _MP),
    Peer("mp_promp", "mp_promp", "MPProMP", "movement-primitives", _MPP),
    Peer("mp_promp@defaults", "mp_promp", "MPProMPDefaults", "movement-primitives", _MPP),
    Peer("pydmps_dmp", "pydmps_dmp", "PyDMPsDMP", "pydmps", ("pydmps",)),
)


def _findable(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):  # a broken parent package, or __spec__ unset
        return False


def library_version(distribution: str) -> str:
    """The installed version of ``distribution``, ``"(not installed)"`` without it."""
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return "(not installed)"


def installed_peers() -> list[Peer]:
    """The adapters whose libraries are installed."""
    return [p for p in PEERS if p.installed]


def missing_peers() -> list[Peer]:
    """The adapters whose libraries are not installed (``dmpbench list`` names them)."""
    return [p for p in PEERS if not p.installed]


def register_peers(name: str | None = None) -> None:
    """Registry source: register the installed adapters (all, or the one called ``name``).

    A lookup of another name does nothing; an adapter whose library is missing
    is not registered (so it is not listed and ``create`` names the available ones).
    """
    for peer in PEERS:
        if (name is None or name == peer.name) and peer.name not in VARIANTS and peer.installed:
            VARIANTS.register(peer.load())


VARIANTS.add_source(register_peers)

__all__ = [
    "INSTALL_HINT",
    "PEERS",
    "Peer",
    "installed_peers",
    "library_version",
    "missing_peers",
    "register_peers",
]
