"""Pluggable executors: a Dask LocalCluster on loopback gives the local executor's results."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from dmpbench.engine.executors import DaskExecutor, LocalExecutor, make_executor
from dmpbench.engine.sweep import run_sweep
from dmpbench.reports.cli import main

from dmpbench import metrics

SCENARIOS = ["close_endpoints", "mirroring", "dynamic_via_points"]
VARIANTS = ["dmp", "dmp_pp", "vmp"]


def _deterministic(run: Path) -> pd.DataFrame:
    df = pd.read_csv(run / "results.csv", keep_default_na=False, na_values={"value": ["NaN"]})
    df = df[~df["metric"].str.startswith("us_per_step")]  # wall times differ run to run
    return df.sort_values(["scenario", "variant", "metric"]).reset_index(drop=True)


def test_executor_factory_and_validation() -> None:
    assert isinstance(make_executor("local", 2), LocalExecutor)
    with pytest.raises(ValueError, match="unknown executor 'spark'"):
        make_executor("spark")
    with pytest.raises(ValueError, match="needs a scheduler address"):
        DaskExecutor()
    with pytest.raises(ValueError, match="jobs must be a positive integer"):
        LocalExecutor(0)


def test_dask_local_cluster_equals_local_executor(tmp_path: Path) -> None:
    from dask import distributed  # installed by make install (the dask extra)

    local = tmp_path / "local"
    run_sweep(SCENARIOS, VARIANTS, local, evaluate=metrics.registry.evaluate, progress=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        with distributed.Client(cluster) as client:
            dask_dir = tmp_path / "dask"
            executor = DaskExecutor(client=client)
            run_sweep(
                SCENARIOS,
                VARIANTS,
                dask_dir,
                evaluate=metrics.registry.evaluate,
                progress=False,
                executor=executor,
            )
            assert executor.describe()["scheduler"].startswith("tcp://127.0.0.1")
            # the CLI path, pointed at the same scheduler by address
            cli_dir = tmp_path / "cli"
            argv = ["run", "--scenario", "mirroring", "--variant", "dmp_pp", "--out", str(cli_dir)]
            assert (
                main(
                    [
                        *argv,
                        "--executor",
                        "dask",
                        "--scheduler",
                        cluster.scheduler_address,
                        "--quiet",
                    ]
                )
                == 0
            )
    pd.testing.assert_frame_equal(_deterministic(local), _deterministic(dask_dir))
    traj_local = (local / "trajectories" / "dynamic_via_points" / "dmp_pp.csv").read_text()
    traj_dask = (dask_dir / "trajectories" / "dynamic_via_points" / "dmp_pp.csv").read_text()
    assert traj_local == traj_dask
    cli = _deterministic(cli_dir)
    ref = _deterministic(local)
    ref = ref[(ref["scenario"] == "mirroring") & (ref["variant"] == "dmp_pp")].reset_index(
        drop=True
    )
    pd.testing.assert_frame_equal(cli, ref)


def test_cli_dask_without_scheduler_is_a_usage_error(tmp_path: Path, capsys) -> None:
    argv = ["run", "--scenario", "mirroring", "--out", str(tmp_path), "--executor", "dask"]
    assert main(argv) == 2
    assert "--scheduler" in capsys.readouterr().err
