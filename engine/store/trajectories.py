"""Trajectory CSV files: the columns of an executed motion, written and read back exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...variants import Trajectory
from .files import atomic_write


def trajectory_columns(n_dof: int, n_rates: int | None = None) -> list[str]:
    """Trajectory CSV columns: ``t, y_i.., dy_i.., ddy_i..`` (the contract), then ``s``.

    ``n_rates`` columns of ``dy`` and ``ddy`` (default ``n_dof``; 6 for a pose, whose
    rates are ``[ṗ, ω]``, docs/method-pose.md §3).
    """
    rates = n_dof if n_rates is None else n_rates
    cols = ["t", *(f"y_{i}" for i in range(n_dof))]
    for prefix in ("dy", "ddy"):
        cols += [f"{prefix}_{i}" for i in range(rates)]
    return [*cols, "s"]


def trajectory_text(traj: Trajectory) -> str:
    """The trajectory CSV of ``traj``: its header line, then one line per state.

    Each value is written ``%.17g`` (enough digits to read back the same double), the
    text ``numpy.savetxt(..., delimiter=",", fmt="%.17g")`` writes, formatted in one pass
    over all values instead of one per row.
    """
    data = np.column_stack([traj.t, traj.y, traj.dy, traj.ddy, traj.s])
    header = ",".join(trajectory_columns(traj.n_dof, traj.dy.shape[1]))
    row = ",".join(["%.17g"] * data.shape[1]) + "\n"
    return header + "\n" + (row * data.shape[0]) % tuple(data.ravel().tolist())


def write_trajectory(path: Path, traj: Trajectory) -> None:
    """Write ``traj`` as a trajectory CSV (full double precision, :func:`trajectory_text`)."""
    text = trajectory_text(traj)
    atomic_write(path, lambda p: p.write_bytes(text.encode()))


def read_trajectory(path: str | Path) -> Trajectory:
    """Read a trajectory CSV written by :func:`write_trajectory`.

    Columns are selected by name, so their order does not matter.

    Raises
    ------
    ValueError
        If a column of :func:`trajectory_columns` is missing.
    """
    path = Path(path)
    with path.open() as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    index = {name: i for i, name in enumerate(header)}
    n = sum(1 for h in header if h.startswith("y_"))
    rates = sum(1 for h in header if h.startswith("dy_")) or n
    missing = [c for c in trajectory_columns(n, rates) if c not in index]
    if missing:
        raise ValueError(f"{path}: trajectory CSV lacks the columns {missing}")

    def cols(prefix: str) -> np.ndarray:
        width = n if prefix == "y" else rates
        return data[:, [index[f"{prefix}_{i}"] for i in range(width)]]

    return Trajectory(
        t=data[:, index["t"]], s=data[:, index["s"]], y=cols("y"), dy=cols("dy"), ddy=cols("ddy")
    )
