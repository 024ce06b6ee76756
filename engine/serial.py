"""JSON form of run data: numpy/dataclass conversion and scenarios to and from JSON.

:func:`jsonable` turns numpy scalars and arrays, tuples, sets, dataclasses and
mappings into JSON types; a non-finite float becomes its ``repr`` (``"inf"``,
``"-inf"``, ``"nan"``), since JSON has no such numbers.
:func:`scenario_to_dict` / :func:`scenario_from_dict` store a
:class:`~dmpbench.scenarios.scenario.Scenario` in ``meta.json`` and rebuild it,
with its :class:`Event` s and :class:`StoppingRule`, from there.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..scenarios.plant import Plant
from ..scenarios.scenario import Event, Scenario
from ..variants import StoppingRule

#: How :func:`jsonable` writes non-finite floats (read back by :func:`restore_floats`).
NON_FINITE = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}
#: Scenario fields holding text (never converted back to floats).
_TEXT_FIELDS = frozenset({"name", "demo", "description", "figure", "demo_derivative"})


def jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, tuples, sets, dataclasses and mappings to JSON types.

    Parameters
    ----------
    obj : object
        Anything; objects of other types become their ``repr``.

    Returns
    -------
    object
        Nested dicts, lists, str, int, float (finite), bool and None.
    """
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: jsonable(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        items = sorted(obj) if isinstance(obj, (set, frozenset)) else obj
        return [jsonable(v) for v in items]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return repr(obj)
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    return repr(obj)


def restore_floats(obj: Any) -> Any:
    """Inverse of :func:`jsonable`'s non-finite floats: ``"inf"``/``"-inf"``/``"nan"`` to floats."""
    if isinstance(obj, str):
        return NON_FINITE.get(obj, obj)
    if isinstance(obj, Mapping):
        return {k: restore_floats(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [restore_floats(v) for v in obj]
    return obj


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """A JSON-ready description of ``scenario`` (stored in ``meta.json``)."""
    return jsonable(scenario)


def _tuple(value: Any) -> Any:
    """Nested lists as nested tuples (how scenarios hold vectors and point lists)."""
    if isinstance(value, list):
        return tuple(_tuple(v) for v in value)
    return value


def _event(data: Mapping[str, Any]) -> Event:
    names = {f.name for f in dataclasses.fields(Event)}
    kw = {k: v for k, v in data.items() if k in names}
    for key in ("goal", "points", "phases"):
        if kw.get(key) is not None:
            kw[key] = _tuple(restore_floats(kw[key]))
    kw["t"] = float(restore_floats(kw["t"]))
    return Event(**kw)


def scenario_from_dict(data: Mapping[str, Any]) -> Scenario:
    """Rebuild the :class:`Scenario` that :func:`scenario_to_dict` stored.

    Vectors and point lists become tuples, events :class:`Event` objects, the
    stopping rule a :class:`StoppingRule`, ``requires`` a frozenset and the
    strings of non-finite floats floats again; ``extras`` and
    ``variant_params`` stay (JSON) mappings.  Fields unknown to
    :class:`Scenario` (e.g. of a subclass in a plug-in) are ignored.

    Raises
    ------
    ValueError
        If a required field is missing or invalid.
    """
    names = {f.name for f in dataclasses.fields(Scenario)}
    kw: dict[str, Any] = {}
    for key, value in data.items():
        if key not in names:
            continue
        kw[key] = value if key in _TEXT_FIELDS else restore_floats(value)
    try:
        for key in ("goal", "y0"):
            if kw.get(key) is not None:
                kw[key] = _tuple(kw[key])
        kw["events"] = tuple(_event(e) for e in kw.get("events") or ())
        if kw.get("stopping") is not None:
            kw["stopping"] = StoppingRule(**kw["stopping"])
        kw["requires"] = frozenset(kw.get("requires") or ())
        if kw.get("plant") is not None:
            plant = dict(kw["plant"])
            for key in ("push_times", "push_offset"):
                if plant.get(key) is not None:
                    plant[key] = tuple(plant[key])
            kw["plant"] = Plant(**plant)
        return Scenario(**kw)
    except (KeyError, TypeError) as exc:
        raise ValueError(f"not a stored scenario ({exc}): {dict(data)!r:.200}") from exc
