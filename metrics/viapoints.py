"""Via-point passing errors (docs/method-metrics.md §1.3, M9).

Schedule.  Scenario events define when each via-point is *active*: a
``via_points`` event for group ``G`` at ``t_e`` activates its points from ``t_e``
and deactivates the points ``G`` had before; ``clear_via_points`` deactivates
them.  Points never replaced stay active until the end of the run.

Path error.  The distance from the point to the executed path's polyline
(linear interpolation between samples) over the part of the run during which
the point was active (from the sample at or before activation).  With one DoF
it only says that the value was crossed; the phase error below is then the
informative one.

Reached.  A point counts (M9: "via-points that were displaced before being
reached are not counted") when it is *reached while active*:

1. it stays active until the end of the run; otherwise
2. with a known phase ``s_v`` that the logged phase reaches: ``s(t) = s_v``
   happens before the deactivation (the variant's own notion of passing it);
3. otherwise, geometrically: the closest approach over the rest of the run
   (activation to end) happens before the deactivation, and is not the last
   active sample.  The second condition rejects a point that the robot was
   still approaching when it moved; the first one rejects a far point whose
   distance merely has a local minimum while it is active.

Phase error.  With a known phase ``s_v`` (explicit in the event, or the
one the variant assigned) and a logged phase that starts below it,
``e_phase = ||y(t_v) − y_v||`` with ``t_v`` the first time ``s(t) = s_v``
(linear interpolation), provided the point is active at ``t_v``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..variants.interface import FloatArray
from .alignment import as_samples, dedupe

#: M9 pass criterion [m].
PASS_TOL = 1e-3


@dataclass(frozen=True)
class ViaPoint:
    """One via-point and the time interval during which it is active."""

    group: str
    index: int
    point: tuple[float, ...]
    phase: float | None
    t_on: float
    t_off: float = math.inf


@dataclass(frozen=True)
class ViaPointError:
    """Errors of one via-point.

    Attributes
    ----------
    via : ViaPoint
    distance : float
        Path error (closest approach while active) [m].
    t_closest : float
        Time of the closest approach [s].
    counted : bool
        Reached while active (see the module notes).
    phase_error : float or None
        ``||y(t_v) − y_v||`` when a phase is known and reached, else None.
    """

    via: ViaPoint
    distance: float
    t_closest: float
    counted: bool
    phase_error: float | None


def schedule(events: Iterable[Any]) -> list[ViaPoint]:
    """Active intervals of every via-point from scenario events (time-ordered).

    ``events`` are :class:`dmpbench.scenarios.scenario.Event`-like objects with ``t``,
    ``kind``, ``group``, ``points``, ``phases``; goal events are ignored.
    """
    out: list[ViaPoint] = []
    open_: dict[str, list[int]] = {}
    for e in sorted(events, key=lambda ev: ev.t):
        if e.kind not in ("via_points", "clear_via_points"):
            continue
        for i in open_.pop(e.group, []):
            out[i] = replace(out[i], t_off=float(e.t))
        if e.kind == "via_points":
            idx = []
            for j, p in enumerate(e.points):
                ph = None if e.phases is None else float(e.phases[j])
                out.append(ViaPoint(e.group, j, tuple(float(v) for v in p), ph, float(e.t)))
                idx.append(len(out) - 1)
            open_[e.group] = idx
    return out


def closest_approach(t: ArrayLike, y: ArrayLike, point: ArrayLike) -> tuple[float, float, bool]:
    """Distance from ``point`` to the polyline through ``y`` and where it is attained.

    Returns
    -------
    distance : float
    t_closest : float
        Interpolated time of the closest point.
    at_end : bool
        True when the closest point is the polyline's last vertex.
    """
    t, y = as_samples(t, y, "y")
    v = np.asarray(point, dtype=float).reshape(-1)
    if v.shape != (y.shape[1],):
        raise ValueError(f"via-point must have shape ({y.shape[1]},), got {v.shape}")
    if y.shape[0] == 1:
        return float(np.linalg.norm(y[0] - v)), float(t[0]), True
    a, d = y[:-1], np.diff(y, axis=0)
    dd = (d**2).sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(dd > 0, ((v - a) * d).sum(axis=1) / np.where(dd > 0, dd, 1.0), 0.0)
    lam = np.clip(lam, 0.0, 1.0)
    dist = np.linalg.norm(a + lam[:, None] * d - v, axis=1)
    k = int(np.argmin(dist))
    # ties: prefer the earliest segment; the last vertex only when strictly closest
    at_end = k == dist.size - 1 and lam[k] == 1.0
    tk = float(t[k] + lam[k] * (t[k + 1] - t[k]))
    return float(dist[k]), tk, bool(at_end)


def phase_time(t: FloatArray, s: FloatArray, phase: float) -> float | None:
    """First time the phase log ``s`` reaches ``phase`` (linear interpolation).

    None when ``s`` starts above ``phase`` (e.g. a decaying phase variable) or
    never reaches it.
    """
    if s.size == 0 or s[0] > phase:
        return None
    above = np.flatnonzero(s >= phase)
    if above.size == 0:
        return None
    k = int(above[0])
    if k == 0:
        return float(t[0])
    s0, s1 = s[k - 1], s[k]
    lam = (phase - s0) / (s1 - s0)
    return float(t[k - 1] + lam * (t[k] - t[k - 1]))


def phase_error(
    t: FloatArray, y: FloatArray, s: FloatArray, via: ViaPoint, phase: float | None = None
) -> float | None:
    """``||y(t_v) − y_v||`` with ``s(t_v) = phase`` (default ``via.phase``) while active.

    None when there is no phase, the phase log never reaches it, or ``t_v``
    falls outside the via-point's active interval.
    """
    ph = via.phase if phase is None else phase
    if ph is None:
        return None
    tv = phase_time(t, s, ph)
    tol = 1e-9 * max(1.0, float(abs(t[-1])))
    if tv is None or not (via.t_on - tol <= tv <= via.t_off + tol):
        return None
    yv = np.array([np.interp(tv, t, y[:, i]) for i in range(y.shape[1])])
    return float(np.linalg.norm(yv - np.asarray(via.point)))


def via_point_errors(
    t: ArrayLike, y: ArrayLike, vias: Iterable[ViaPoint], s: ArrayLike | None = None
) -> list[ViaPointError]:
    """Path (and phase) errors of ``vias`` along the executed path ``(t, y)`` (M9)."""
    t, y = as_samples(t, y, "y")
    sv = None if s is None else np.asarray(s, dtype=float).reshape(-1)
    if sv is not None and sv.shape != t.shape:
        raise ValueError(f"s has {sv.shape[0]} samples but t has {t.shape[0]}")
    if sv is None:
        t, y = dedupe(t, y)
    else:
        t, y, sv = dedupe(t, y, sv)
    tol = 1e-9 * max(1.0, float(abs(t[-1])))
    out: list[ViaPointError] = []
    for via in vias:
        sel = (t >= via.t_on - tol) & (t <= via.t_off + tol)
        k = np.flatnonzero(sel)
        if k.size == 0:
            continue  # activated after the run ended
        # include the sample just before activation so the first segment is whole
        k0 = max(int(k[0]) - 1, 0) if t[k[0]] > via.t_on + tol else int(k[0])
        seg = slice(k0, int(k[-1]) + 1)
        dist, tc, at_end = closest_approach(t[seg], y[seg], via.point)
        tv = None if via.phase is None or sv is None else phase_time(t, sv, via.phase)
        if math.isinf(via.t_off):
            counted = True
        elif tv is not None:
            counted = tv <= via.t_off + tol
        else:
            _, t_global, _ = closest_approach(t[k0:], y[k0:], via.point)
            counted = not at_end and t_global < via.t_off - tol
        phase_err = None
        if tv is not None and sv is not None:
            phase_err = phase_error(t, y, sv, via)
        out.append(ViaPointError(via, dist, tc, counted, phase_err))
    return out
