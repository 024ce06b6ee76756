"""The quaternion maps of :mod:`.quaternion_maps` applied row-wise, and the pose decoding.

* :func:`apply` (Python) broadcasts the leading axes of its arrays and runs one map of
  :data:`MAPS` over the rows with the one compiled row loop :func:`_apply_rows`;
* :func:`decode_pose` composes the maps into one pose state per control cycle.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..core.inputs import FloatArray
from .entry_points import ARRAY1, ARRAY2, INT, signature
from .jit import jit
from .quaternion_maps import (
    m_jacobian,
    m_jacobian_dot,
    m_jacobian_inv,
    m_jacobian_inv_dot,
    m_skew,
    put,
    q_align,
    q_conjugate,
    q_derivatives,
    q_diff,
    q_exp,
    q_inverse,
    q_log,
    q_log_to_quat_state,
    q_logdiff,
    q_product,
    q_quat_to_log_state,
    q_rate,
    r3,
    r4,
    s_coefficients,
)


@jit(signatures=(signature(*[ARRAY1] * 8),))
def decode_pose(
    p: FloatArray,
    dp: FloatArray,
    ddp: FloatArray,
    e: FloatArray,
    de: FloatArray,
    dde: FloatArray,
    q0: FloatArray,
    out: FloatArray,
) -> None:
    """One pose state from the position state ``(p, ṗ, p̈)`` (k,) and the log state ``(η, η̇, η̈)``.

    ``out`` (3 k + 18,) receives ``[p, Q | ṗ, ω | p̈, ω̇ | Q̇ | Q̈]`` with
    ``Q = exp(η) * Q_0``, ``ω = J_η η̇``, ``ω̇ = J_η η̈ + J̇_η η̇`` (eqs. (20), (21),
    (25)), ``Q̇ = ½ [0, ω] * Q`` and ``Q̈ = ½ [0, ω̇] * Q + ½ [0, ω] * Q̇``
    (docs/method-pose.md §3); ``k = 0`` decodes an orientation alone.

    Parameters
    ----------
    p, dp, ddp : numpy.ndarray, shape (k,)
        Position, velocity and acceleration of the position part.
    e, de, dde : numpy.ndarray, shape (3,)
        ``η = log(Q * Q̄_0)`` and its time derivatives.
    q0 : numpy.ndarray, shape (4,)
        The reference orientation ``Q_0``.
    out : numpy.ndarray, shape (3 k + 18,)
        Receives the pose state (C-contiguous float64; not checked).
    """
    k = p.shape[0]
    q, w, dw = q_log_to_quat_state(r3(e), r3(de), r3(dde), r4(q0))
    dq, ddq = q_derivatives(q, w, dw)
    for i in range(k):
        out[i] = p[i]
        out[k + 4 + i] = dp[i]
        out[2 * k + 7 + i] = ddp[i]
    put(out[k : k + 4], q)
    put(out[2 * k + 4 : 2 * k + 7], w)
    put(out[3 * k + 7 : 3 * k + 10], dw)
    put(out[3 * k + 10 : 3 * k + 14], dq)
    put(out[3 * k + 14 : 3 * k + 18], ddq)


# ------------------------------------------------------------------ row-wise application
class RowMap(NamedTuple):
    """A map of :data:`MAPS`: its code in :func:`_apply_rows` and its row widths."""

    code: int
    inputs: tuple[int, ...]
    outputs: tuple[int, ...]


#: The maps :func:`apply` runs: name -> code, input and output row widths (3x3 matrices
#: are rows of 9).  The codes are the branches of :func:`_apply_rows`, in this order.
MAPS: dict[str, RowMap] = {
    name: RowMap(code, ins, outs)
    for code, (name, ins, outs) in enumerate(
        [
            ("product", (4, 4), (4,)),
            ("conjugate", (4,), (4,)),
            ("inverse", (4,), (4,)),
            ("align", (4, 4), (4,)),
            ("diff", (4, 4), (4,)),
            ("logdiff", (4, 4), (3,)),
            ("log", (4,), (3,)),
            ("exp", (3,), (4,)),
            ("coefficients", (1,), (5,)),
            ("skew", (3,), (9,)),
            ("jacobian", (3,), (9,)),
            ("jacobian_inv", (3,), (9,)),
            ("jacobian_dot", (3, 3), (9,)),
            ("jacobian_inv_dot", (3, 3), (9,)),
            ("log_to_quat_state", (3, 3, 3, 4), (4, 3, 3)),
            ("quat_to_log_state", (4, 3, 3, 4), (3, 3, 3)),
            ("quat_derivatives", (4, 3, 3), (4, 4)),
            ("rate", (4, 4), (3,)),
        ]
    )
}


@jit(signatures=(signature(INT, *[ARRAY2] * 7),))
def _apply_rows(
    code: int,
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    x: FloatArray,
    y: FloatArray,
    z: FloatArray,
) -> None:
    """Row ``m`` of the outputs ``x, y, z`` = map ``code`` of row ``m`` of ``a, b, c, d``."""
    for m in range(x.shape[0]):
        if code == 0:
            put(x[m], q_product(r4(a[m]), r4(b[m])))
        elif code == 1:
            put(x[m], q_conjugate(r4(a[m])))
        elif code == 2:
            put(x[m], q_inverse(r4(a[m])))
        elif code == 3:
            put(x[m], q_align(r4(a[m]), r4(b[m])))
        elif code == 4:
            put(x[m], q_diff(r4(a[m]), r4(b[m])))
        elif code == 5:
            put(x[m], q_logdiff(r4(a[m]), r4(b[m])))
        elif code == 6:
            put(x[m], q_log(r4(a[m])))
        elif code == 7:
            put(x[m], q_exp(r3(a[m])))
        elif code == 8:
            put(x[m], s_coefficients(a[m, 0]))
        elif code == 9:
            put(x[m], m_skew(r3(a[m])))
        elif code == 10:
            put(x[m], m_jacobian(r3(a[m])))
        elif code == 11:
            put(x[m], m_jacobian_inv(r3(a[m])))
        elif code == 12:
            put(x[m], m_jacobian_dot(r3(a[m]), r3(b[m])))
        elif code == 13:
            put(x[m], m_jacobian_inv_dot(r3(a[m]), r3(b[m])))
        elif code == 14:
            q, w, dw = q_log_to_quat_state(r3(a[m]), r3(b[m]), r3(c[m]), r4(d[m]))
            put(x[m], q)
            put(y[m], w)
            put(z[m], dw)
        elif code == 15:
            e, de, dde = q_quat_to_log_state(r4(a[m]), r3(b[m]), r3(c[m]), r4(d[m]))
            put(x[m], e)
            put(y[m], de)
            put(z[m], dde)
        elif code == 16:
            dq, ddq = q_derivatives(r4(a[m]), r3(b[m]), r3(c[m]))
            put(x[m], dq)
            put(y[m], ddq)
        else:
            put(x[m], q_rate(r4(a[m]), r4(b[m])))


#: The placeholder of an unused row argument of :func:`_apply_rows`.
_UNUSED = np.zeros((0, 0))


def apply(name: str, *arrays: FloatArray) -> tuple[FloatArray, ...]:
    """Map ``name`` of :data:`MAPS` applied to every row of ``arrays``.

    Parameters
    ----------
    name : str
        A key of :data:`MAPS`.
    *arrays : numpy.ndarray, shape (..., width)
        Float arrays whose last axes have the map's input widths (checked by the caller);
        their leading axes broadcast as in numpy.

    Returns
    -------
    tuple of numpy.ndarray
        The outputs, each of the common leading shape and its output width.
    """
    spec = MAPS[name]
    lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    rows = []
    for a in arrays:
        if a.shape[:-1] != lead:
            a = np.broadcast_to(a, lead + a.shape[-1:])
        if not (a.flags.c_contiguous and a.flags.writeable):
            a = np.array(a, order="C")
        rows.append(a.reshape(-1, a.shape[-1]))
    outs = [np.empty(lead + (width,)) for width in spec.outputs]
    a, b, c, d = rows + [_UNUSED] * (4 - len(rows))
    views = [o.reshape(-1, w) for o, w in zip(outs, spec.outputs, strict=True)]
    x, y, z = views + [_UNUSED] * (3 - len(outs))
    _apply_rows(spec.code, a, b, c, d, x, y, z)
    return tuple(outs)
