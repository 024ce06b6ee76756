"""The benchmark scaling figure (``python -m dmpbench.reports.figures.scaling``).

Drawn from a tiny synthetic pytest-benchmark JSON: one line per DoF over the
kernels, a horizontal line per peer step found, none (and no error) without them.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from dmpbench.reports.figures.scaling import (
    CYCLE_BENCHMARK,
    draw_scaling,
    figure_scaling,
    main,
    scaling_data,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _cycle(n_dof: int, n_kernels: int, median: float) -> dict:
    return {
        "name": f"{CYCLE_BENCHMARK}[{n_dof}dof-{n_kernels}k]",
        "fullname": f"tests/benchmarks/test_bench_scaling.py::{CYCLE_BENCHMARK}"
        f"[{n_dof}dof-{n_kernels}k]",
        "params": {"n_dof": n_dof, "n_kernels": n_kernels},
        "stats": {"median": median},
    }


CYCLES = [_cycle(n, k, 1e-5 * n * k**0.5) for n in (1, 7) for k in (300, 10, 30)]
PEERS = [
    {"name": "test_bench_peer_mp_dmp_step", "stats": {"median": 3e-5},
     "extra_info": {"library": "movement_primitives 0.9.1"}},
    {"name": "test_bench_peer_pydmps_step", "stats": {"median": 2e-5}},  # no library recorded
]  # fmt: skip
OTHER = [{"name": "test_bench_dmp_fit", "stats": {"median": 0.01}}]  # not drawn


def _write(path: Path, benchmarks: list[dict]) -> Path:
    path.write_text(json.dumps({"benchmarks": benchmarks, "commit_info": {"id": "0123456789"}}))
    return path


def test_the_figure_has_a_line_per_dof_and_the_peers_reference_lines(tmp_path: Path) -> None:
    src = _write(tmp_path / "run.json", [*OTHER, *PEERS, *CYCLES])
    out = tmp_path / "figs" / "scaling.png"
    result = figure_scaling(src, out)
    assert result.path == out and out.read_bytes()[:8] == PNG_MAGIC
    data = scaling_data(json.loads(src.read_text()))
    assert data.cycles[7] == [(k, pytest.approx(70 * k**0.5)) for k in (10, 30, 300)]  # sorted
    assert [p.label for p in data.peers] == [
        "movement_primitives 0.9.1 DMP.step",
        "pydmps DMPs_discrete.step",
    ]
    assert data.commit == "0123456"
    ax = draw_scaling(data).axes[0]
    assert ax.get_xscale() == ax.get_yscale() == "log"
    labels = [line.get_label() for line in ax.get_lines()]
    assert labels[:2] == ["DMP++ cycle, 1 DoF", "DMP++ cycle, 7 DoF"]
    flat = [line for line in ax.get_lines() if len(set(line.get_ydata())) == 1]
    assert sorted(float(line.get_ydata()[0]) for line in flat) == pytest.approx([20.0, 30.0])
    assert "pydmps DMPs_discrete.step 20 µs" in result.reading


def test_a_run_without_the_peers_draws_without_reference_lines(tmp_path: Path) -> None:
    src = _write(tmp_path / "run.json", [*OTHER, *CYCLES])
    out = tmp_path / "scaling.png"
    result = figure_scaling(src, out)
    assert out.read_bytes()[:8] == PNG_MAGIC
    ax = draw_scaling(scaling_data(json.loads(src.read_text()))).axes[0]
    assert len(ax.get_lines()) == 2  # the two DoF lines, no horizontal ones
    assert "no reference lines" in result.reading


def test_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "scaling.png"
    assert main([str(_write(tmp_path / "run.json", CYCLES)), "--out", str(out)]) == 0
    assert out.is_file() and str(out) in capsys.readouterr().out
    # no DMP++ cycle rows, a missing file, not JSON: exit 2 with the reason
    assert main([str(_write(tmp_path / "peers.json", PEERS)), "--out", str(out)]) == 2
    assert CYCLE_BENCHMARK in capsys.readouterr().err
    assert main([str(tmp_path / "absent.json"), "--out", str(out)]) == 2
    (tmp_path / "junk.json").write_text("{not json")
    assert main([str(tmp_path / "junk.json"), "--out", str(out)]) == 2
    assert "not valid JSON" in capsys.readouterr().err
