"""The dmpbench command line: commands, modular registration, user errors (exit 2, no traceback)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from dmpbench.reports import cli


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_list_shows_variants_scenarios_suites_metrics(capsys):
    code, out, _ = _run(capsys, "list")
    assert code == 0
    for section in ("variants:", "scenarios:", "suites:", "metrics:"):
        assert section in out
    assert "dmp_pp" in out and "online_goal" in out and "via_points" in out
    assert "dynamic_via_points" in out and "paper" in out and "goal_error" in out
    assert "units: m, m/s, m/s^2, s; better: lower (reached: higher)" in out  # goal_error
    assert "units: µs; better: lower; timing" in out  # us_per_step


def test_run_writes_results(tmp_path, capsys):
    out_dir = tmp_path / "r"
    code, _, _ = _run(
        capsys,
        "run",
        "--scenario",
        "goal_at_start",
        "--variant",
        "dmp",
        "dmp_pp",
        "--out",
        str(out_dir),
        "--quiet",
    )
    assert code == 0
    df = pd.read_csv(out_dir / "results.csv")
    assert set(df.variant) == {"dmp", "dmp_pp"} and set(df.scenario) == {"goal_at_start"}
    # --resume on a complete run recomputes nothing and keeps the results
    before = (out_dir / "results.csv").read_text()
    assert (
        _run(
            capsys,
            "run",
            "--scenario",
            "goal_at_start",
            "--variant",
            "dmp",
            "dmp_pp",
            "--out",
            str(out_dir),
            "--resume",
            "--quiet",
        )[0]
        == 0
    )
    assert (out_dir / "results.csv").read_text() == before


def test_resume_with_another_dmpbench_version_is_a_user_error(tmp_path, capsys, monkeypatch):
    from dmpbench.engine import provenance

    argv = ["run", "--scenario", "goal_at_start", "--variant", "dmp", "--out", str(tmp_path)]
    assert _run(capsys, *argv, "--quiet")[0] == 0
    before = (tmp_path / "results.csv").read_text()
    monkeypatch.setattr(provenance, "package_version", lambda: "999.0")
    code, _, err = _run(capsys, *argv, "--quiet", "--resume")
    assert code == cli.EXIT_USAGE and "Traceback" not in err
    assert err.startswith("dmpbench: error: cannot resume in ")
    assert "but this is 999.0" in err and "without --resume" in err
    assert (tmp_path / "results.csv").read_text() == before


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "--scenario", "no_such_scenario", "--out", "X"], "unknown scenario"),
        (["run", "--suite", "no_such_suite", "--out", "X"], "unknown suite"),
        (
            ["run", "--scenario", "goal_at_start", "--variant", "nope", "--out", "X"],
            "unknown variant",
        ),
        (["run", "--out", "X"], "--suite"),
        (["report", "does_not_exist", "--out", "Y"], "not found"),
    ],
)
def test_user_errors_exit_2_without_traceback(tmp_path, capsys, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code, _, err = _run(capsys, *argv)
    assert code == cli.EXIT_USAGE
    assert message in err and err.startswith("dmpbench: error:")
    assert "Traceback" not in err


@pytest.mark.parametrize(
    "argv", [["run", "--scenario", "goal_at_start"], ["frobnicate"], ["run", "--jobs", "0"]]
)
def test_argument_errors_exit_2(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


def test_commands_are_registered_modularly(capsys):
    seen = []
    cmd = cli.Command(
        "_test_hello",
        "say hello",
        lambda p: p.add_argument("--name", default="x"),
        lambda a: seen.append(a.name) or 0,
    )
    cli.register_command(cmd)
    try:
        assert cli.main(["_test_hello", "--name", "dmp"]) == 0
        assert seen == ["dmp"]
    finally:
        cli.COMMANDS.unregister("_test_hello")
    names = [c.name for c in cli.commands()]
    assert names[:4] == ["run", "list", "report", "reproduce"]


def test_console_script_error_path(tmp_path):
    exe = shutil.which("dmpbench", path=str(Path(sys.executable).parent))
    assert exe is not None, "console script 'dmpbench' is not installed"
    proc = subprocess.run(
        [exe, "run", "--scenario", "nope", "--out", str(tmp_path / "x")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "unknown scenario 'nope'" in proc.stderr and "Traceback" not in proc.stderr


def test_dmpbench_debug_shows_the_traceback_of_an_error(tmp_path, monkeypatch, capsys) -> None:
    """Errors print one line; with DMPBENCH_DEBUG set the exception propagates (a bug's trace)."""
    out = str(tmp_path / "x")
    argv = ["run", "--variant", "no_such_variant", "--scenario", "goal_at_start", "--out", out]
    assert cli.main(argv) == cli.EXIT_USAGE
    assert "unknown variant 'no_such_variant'" in capsys.readouterr().err
    monkeypatch.setenv(cli.DEBUG_ENV, "1")
    with pytest.raises(ValueError, match="unknown variant"):
        cli.main(argv)
