"""Shared pieces of the report figures: line styles per variant, the written-figure record, saving.

Figures are drawn on :class:`matplotlib.figure.Figure` objects (no pyplot, no
backend switch) and saved with :func:`save_figure`.  :class:`FigureVariants` is the
choice of variants a report's figures draw (``--figure-variants``) and how the
variants without a built-in style (plug-ins) look: each gets its own label and
a colour and line style of :data:`EXTRA_COLOURS` x :data:`EXTRA_LINESTYLES`
that no built-in uses.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

#: Line styles per variant (paper colours where it has them).
STYLES: dict[str, dict[str, Any]] = {
    "dmp_pp": {"color": "tab:blue", "lw": 1.8, "label": "DMP++"},
    "dmp": {"color": "#d4a017", "lw": 1.4, "ls": ":", "label": "DMP"},
    "dmp_rot": {"color": "tab:purple", "lw": 1.4, "ls": "--", "label": "DMP-rot"},
    "dmp_bio_plus": {"color": "tab:red", "lw": 1.2, "ls": "-.", "label": "DMP-bio+"},
    "vmp": {"color": "tab:orange", "lw": 1.6, "label": "VMP"},
    # the peer libraries' variants (the ``peers`` extra; docs/peers.md)
    "mp_dmp": {"color": "tab:gray", "lw": 1.2, "ls": "--", "label": "movement_primitives DMP"},
    "mp_cartesian_dmp": {
        "color": "tab:gray",
        "lw": 1.2,
        "ls": "--",
        "label": "movement_primitives CartesianDMP",
    },
    "mp_promp": {"color": "tab:brown", "lw": 1.2, "ls": ":", "label": "movement_primitives ProMP"},
    "pydmps_dmp": {"color": "tab:olive", "lw": 1.2, "ls": "-.", "label": "pydmps DMP"},
}
#: Colours of the variants :data:`STYLES` does not know, in order of appearance in the run;
#: none is a built-in's colour or the demo's (``tab:green``).
EXTRA_COLOURS: tuple[str, ...] = (
    "black",
    "tab:cyan",
    "tab:pink",
    "darkgreen",
    "navy",
    "crimson",
    "teal",
    "darkgoldenrod",
)
#: Their line styles: the first :data:`EXTRA_COLOURS` round solid, the next dashed, ...
EXTRA_LINESTYLES: tuple[str, ...] = ("-", "--", "-.", ":")


def builtin_label(variant: str) -> str:
    """The label :data:`STYLES` gives ``variant``, or its name (no run's labels known)."""
    return str(STYLES.get(variant, {}).get("label", variant))


DEMO_STYLE: dict[str, Any] = {"color": "tab:green", "ls": "-.", "lw": 1.4, "label": "demo"}
DPI = 110


@dataclass(frozen=True)
class FigureResult:
    """A written figure."""

    path: Path
    title: str
    reading: str


def line_style(variant: str, **over: Any) -> dict[str, Any]:
    """Matplotlib line keywords of ``variant`` (:data:`STYLES`), updated by ``over``."""
    st = dict(STYLES.get(variant, {"lw": 1.2, "label": variant}))
    st.update(over)
    return st


def save_figure(fig: Figure, path: Path) -> Path:
    """Save ``fig`` as ``path`` (folders created) at :data:`DPI`; return ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    return path


def extra_style(k: int) -> dict[str, Any]:
    """The style of the ``k``-th variant (from 0) without a built-in style."""
    if k < 0:
        raise ValueError(f"extra style index must be >= 0, got {k}")
    n = len(EXTRA_COLOURS)
    ls = EXTRA_LINESTYLES[(k // n) % len(EXTRA_LINESTYLES)]
    return {"color": EXTRA_COLOURS[k % n], "lw": 1.6, "ls": ls}


def _split(names: Sequence[str]) -> list[str]:
    return [part.strip() for name in names for part in str(name).split(",") if part.strip()]


@dataclass(frozen=True)
class FigureVariants:
    """Which variants the figures draw, with their labels and styles.

    Parameters
    ----------
    replace : tuple of str, optional
        Draw exactly these (where a figure's scenario has their trajectory)
        instead of each figure's built-in default list.
    add : tuple of str
        Draw these after each figure's default list.
    labels : mapping
        Label per variant (the run's ``meta.json``); a variant of :data:`STYLES`
        keeps its built-in label, so the default figures do not change.
    others : tuple of str
        The variants without a built-in style, in run order: the ``k``-th gets
        :func:`extra_style` ``(k)``, the same in every figure of a report.

    Examples
    --------
    >>> sel = FigureVariants.parse(["+linear"]).bind(["dmp", "dmp_pp", "linear"], {})
    >>> sel.pick(("dmp_pp", "dmp"))
    ('dmp_pp', 'dmp', 'linear')
    >>> sel.style("linear")["color"]
    'black'
    """

    replace: tuple[str, ...] | None = None
    add: tuple[str, ...] = ()
    labels: Mapping[str, str] = field(default_factory=dict)
    others: tuple[str, ...] = ()

    @classmethod
    def parse(cls, names: Sequence[str] | None) -> FigureVariants:
        """From ``--figure-variants`` words: ``a b`` or ``a,b`` replace the defaults,
        ``+a`` adds to them (None or empty: the defaults)."""
        words = _split(names or ())
        added = tuple(w[1:] for w in words if w.startswith("+"))
        chosen = tuple(w for w in words if not w.startswith("+"))
        if any(not w for w in added):
            raise ValueError("--figure-variants: '+' must be followed by a variant name")
        if chosen and added:
            raise ValueError(
                "--figure-variants: give either the variants to draw (a b) or the ones to add "
                f"to the defaults (+a +b), not both: {' '.join(words)}"
            )
        return cls(chosen or None, added)

    def named(self) -> tuple[str, ...]:
        """The variants named explicitly (replaced or added)."""
        return (self.replace or ()) + self.add

    def bind(self, run_variants: Sequence[str], labels: Mapping[str, str]) -> FigureVariants:
        """This choice for a run of ``run_variants`` (their labels): checks the names.

        Raises
        ------
        ValueError
            Naming a variant the run does not hold, with the closest of its variants.
        """
        known = list(run_variants)
        for name in self.named():
            if name not in known:
                close = difflib.get_close_matches(name, known, n=3, cutoff=0.4)
                hint = f"; did you mean {', '.join(close)}?" if close else ""
                raise ValueError(
                    f"--figure-variants: '{name}' is not a variant of this run "
                    f"(it has {len(known)}: {', '.join(known)}){hint}"
                )
        others = tuple(v for v in dict.fromkeys([*known, *self.named()]) if v not in STYLES)
        return FigureVariants(self.replace, self.add, dict(labels), others)

    def pick(self, defaults: Sequence[str]) -> tuple[str, ...]:
        """The variants a figure whose built-in list is ``defaults`` draws, in order."""
        chosen = self.replace if self.replace is not None else tuple(defaults)
        return tuple(dict.fromkeys([*chosen, *self.add]))

    def label(self, variant: str) -> str:
        """The legend label of ``variant``."""
        if variant in STYLES:
            return str(STYLES[variant]["label"])
        return str(self.labels.get(variant) or variant)

    def style(self, variant: str, **over: Any) -> dict[str, Any]:
        """Line keywords of ``variant`` (its label included), updated with ``over``."""
        if variant in STYLES:
            st = dict(STYLES[variant])
        else:
            k = self.others.index(variant) if variant in self.others else len(self.others)
            st = {**extra_style(k), "label": self.label(variant)}
        st.update(over)
        return st


def variant_labels(meta: Mapping[str, Any]) -> dict[str, str]:
    """Label per variant from a run's ``meta.json`` (``variants.<name>.label``)."""
    out = {}
    for name, info in (meta.get("variants") or {}).items():
        label = info.get("label") if isinstance(info, Mapping) else None
        if label:
            out[str(name)] = str(label)
    return out
