"""DMP++'s via-point event cycle in one compiled call (docs/performance.md §4.2).

An event cycle (one via-point group without phases set or moved, no goal move, no measured
state) is, in Python, a removal, the cycle's state constraints, the weight-space map of the
new points, the search and placement, and the integration: five compiled calls with about
30 array arguments, each converted by numba's wrapper, and numpy's temporaries between
them.  :func:`via_event_cycle` makes the same calls, in the same order, from compiled code:

1. :func:`~.via_event.remove_group` for the group it replaces (its packed arrays, below);
2. :func:`~.dmp_pp_cycle.state_update` and :func:`~.dmp_pp_cycle.remember_phase`;
3. ``zw = (z - y0) K_s^-T + yhat_d0``, summed over the coordinates in order from 0.0, as
   numpy's product does for ``K_s = I`` (every term but one is an exact zero); for any
   other ``K_s`` the caller maps the points with numpy (OpenBLAS may fuse that product's
   multiply-adds) and passes them as mapped;
4. :func:`~.via_event.add_searched_group`;
5. :func:`~.dmp_pp_cycle.advance` when every point is placed (else the caller warns of
   the points left out before it integrates, as the interpreted path does).

A group is kept in one packed vector (:func:`packed_group_size` entries): a header (the
number of points ``L``, the number placed ``k``, the offsets of the sections), then the
searched phases (L), the points' flags "inside" (L), the placed points' phases (k of L),
their ε (k of L), the points in weight space (L, n), the placed ones' (k, n) and their
regressors ``phi(s_l)`` (N, k) in ``N L`` entries.  The removal of a group reads its
``H``, ``Z`` and ``r`` there, as the group's own arrays were read before.
"""

from __future__ import annotations

from ..interface import FloatArray
from .dmp_pp_cycle import R_CENTERS, V_KS, V_Y0, V_YD0, advance, remember_phase, state_update
from .entry_points import ARRAY1, ARRAY2, BOOL, FLOAT, INT, signature
from .jit import jit
from .layout import Layout, rows_view
from .phase import PHASE_S, PHASE_SDOT_D
from .via_event import REFUSED, add_searched_group, remove_group

#: The header of a packed group: its number of points ``L`` and of placed points ``k``,
#: then the first entry of each section.
GROUP = Layout(
    "group", ("points", "placed", "phases", "inside", "placed_phases", "r", "zw", "z", "h"), "G_"
)
(G_POINTS, G_PLACED, G_PHASES, G_INSIDE, G_PLACED_PHASES, G_R, G_ZW, G_Z, G_H) = GROUP.indices
#: Entries of the header (the sections follow it).
G_SIZE = len(GROUP)


def packed_group_size(n_points: int, n: int, n_kernels: int) -> int:
    """Entries of the packed vector of a group of ``n_points`` points (``n`` DoF, ``N`` kernels)."""
    return G_SIZE + n_points * (4 + 2 * n + n_kernels)


@jit
def _pack_header(group: FloatArray, L: int, n: int, N: int) -> None:
    """Write the header of a group of ``L`` points; refuse a vector of another size."""
    at = G_SIZE
    group[G_POINTS] = L
    group[G_PLACED] = 0.0
    for field in range(G_PHASES, G_ZW):  # four sections of L entries
        group[field] = at
        at += L
    group[G_ZW] = at
    group[G_Z] = at + L * n
    group[G_H] = at + 2 * L * n
    if group.shape[0] != at + 2 * L * n + N * L:
        raise ValueError("via_event_cycle: the packed group has the wrong number of entries")


@jit
def _weight_space(points: FloatArray, vec: FloatArray, zw: FloatArray) -> None:
    """``zw = (points - y0) K_s^-T + yhat_d0`` (``K_s^-T``: the last ``n`` rows of ``vec``)."""
    L, n = points.shape
    y0, yd0 = vec[V_Y0], vec[V_YD0]
    inv = vec[V_KS + n : V_KS + 2 * n]
    for ell in range(L):
        for j in range(n):
            acc = 0.0
            for i in range(n):
                acc += (points[ell, i] - y0[i]) * inv[i, j]
            zw[ell, j] = acc + yd0[j]


@jit(
    signatures=(
        signature(
            ARRAY2,
            ARRAY2,
            ARRAY2,
            ARRAY2,
            ARRAY1,
            ARRAY1,
            ARRAY1,
            ARRAY2,
            ARRAY1,
            ARRAY2,
            ARRAY2,
            ARRAY2,
            BOOL,
            INT,
            FLOAT,
            FLOAT,
            BOOL,
            FLOAT,
        ),
    )
)
def via_event_cycle(
    W: FloatArray,
    P: FloatArray,
    kern: FloatArray,
    vec: FloatArray,
    cfg: FloatArray,
    phase: FloatArray,
    old: FloatArray,
    points: FloatArray,
    group: FloatArray,
    table: FloatArray,
    scratch: FloatArray,
    out: FloatArray,
    mapped: bool,
    clip: int,
    eps_via: float,
    limit: float,
    acc_valid: bool,
    dt: float,
) -> int:
    """One event cycle: the old group out, state constraints, the new group in, eq. (1).

    ``old`` is the packed group replaced (empty for a new name), ``points`` (L, n) the new
    group's points (in weight space when ``mapped``, else in task space with ``K_s = I``),
    ``group`` the new group's packed vector (:func:`packed_group_size` entries, written
    here).  ``table``, ``scratch``, ``clip``, ``eps_via`` and ``limit`` are
    :func:`~.via_event.add_searched_group`'s, ``out`` (3, n), ``acc_valid`` and ``dt``
    :func:`~.dmp_pp_cycle.advance`'s.

    Returns
    -------
    int
        ``k = L`` (every point placed): done and advanced; ``0 <= k < L`` (points placed)
        or :data:`~.via_event.REFUSED`: done, not advanced; :data:`~.via_event.UNDECIDED`:
        the points searched and mapped (``phases``, ``zw`` of ``group``), nothing placed
        and not advanced (the caller decides); ``-(info + 2)`` of a singular innovation
        matrix (in the removal, the state constraints or the group's batch; not advanced).
    """
    N, n = W.shape
    L = points.shape[0]
    if points.shape[1] != n or vec.shape[1] != n:
        raise ValueError("via_event_cycle: the points have another number of coordinates than W")
    _pack_header(group, L, n, N)
    if old.shape[0] != 0:
        k_old = int(old[G_PLACED])
        if k_old > 0:
            at_r = int(old[G_R])
            info = remove_group(
                W,
                P,
                rows_view(old, int(old[G_H]), N, k_old),
                rows_view(old, int(old[G_Z]), k_old, n),
                old[at_r : at_r + k_old],
            )
            if info != 0:
                return -(info + 2)
            acc_valid = False
    info = state_update(P, kern, cfg, phase)
    if info != 0:
        return -(info + 2)
    remember_phase(kern, phase, cfg)
    zw = rows_view(group, int(group[G_ZW]), L, n)
    if mapped:
        for ell in range(L):
            for j in range(n):
                zw[ell, j] = points[ell, j]
    else:
        _weight_space(points, vec, zw)
    at_phases, at_inside = int(group[G_PHASES]), int(group[G_INSIDE])
    phases = group[at_phases : at_phases + L]
    inside = group[at_inside : at_inside + L]
    at_h = int(group[G_H])
    status = add_searched_group(
        W,
        P,
        kern[R_CENTERS],
        cfg,
        vec[V_KS : V_KS + n],
        zw,
        table,
        scratch,
        phases,
        inside,
        group[at_h : at_h + N * L],
        phase[PHASE_S],
        clip,
        eps_via,
        phase[PHASE_SDOT_D],
        limit,
    )
    if status < REFUSED:  # UNDECIDED, or a singular batch: the caller goes on
        return status
    if status > 0:
        at_placed, at_r = int(group[G_PLACED_PHASES]), int(group[G_R])
        Z = rows_view(group, int(group[G_Z]), status, n)
        c = 0
        for ell in range(L):
            if inside[ell] != 0.0:
                group[at_placed + c] = phases[ell]
                group[at_r + c] = eps_via
                for j in range(n):
                    Z[c, j] = zw[ell, j]
                c += 1
        group[G_PLACED] = status
        acc_valid = False
    if status == L:  # else the caller warns of the points left out first, then advances
        advance(W, kern, vec, cfg, phase, out, acc_valid, dt)
    return status
