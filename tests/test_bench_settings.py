"""The instruction gate's run environment: what a project sets, removes and records.

The tool names no JIT compiler: a project's ``[tool.dmpbench.bench]`` sets the variables
of its counted runs (``run-env``) and removes others (``unset-env``); both runs get them,
and the recorded environment holds them, so a baseline counted with another value (another
JIT target CPU, say) is never compared with this run.  Nothing here runs valgrind.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dmpbench.bench import config, environment, runner, worktree

ROOT = Path(__file__).resolve().parents[1]


def _settings(tmp_path: Path, body: str) -> config.BenchConfig:
    (tmp_path / "pyproject.toml").write_text("[tool.dmpbench.bench]\n" + textwrap.dedent(body))
    return config.load(tmp_path)


def test_without_settings_the_tool_assumes_no_package_and_no_variable(tmp_path: Path) -> None:
    cfg = config.load(tmp_path)  # no pyproject.toml
    assert (cfg.packages, cfg.run_env, cfg.unset_env) == ((), {}, ())
    env = runner.describe(cfg)
    assert env["packages"] == {} and env["unset"] == []
    assert env["settings"] == environment.RUN_SETTINGS


def test_run_env_and_unset_env_are_read(tmp_path: Path) -> None:
    cfg = _settings(
        tmp_path,
        """\
        run-env = { JIT_CPU = "haswell", JIT_FEATURES = "" }
        unset-env = ["JIT_OFF"]
        """,
    )
    assert cfg.run_env == {"JIT_CPU": "haswell", "JIT_FEATURES": ""}
    assert cfg.unset_env == ("JIT_OFF",)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ('run-env = ["JIT_CPU"]\n', "run-env must map variable names to strings"),
        ("run-env = { JIT_CPU = 3 }\n", "run-env must map variable names to strings"),
        ('unset-env = "JIT_OFF"\n', "unset-env must be a list of strings"),
        ('run-env = { "JIT CPU" = "x" }\n', "'JIT CPU' is not an environment variable's name"),
        ('unset-env = ["1JIT"]\n', "'1JIT' is not an environment variable's name"),
        (
            'run-env = { JIT_OFF = "0" }\nunset-env = ["JIT_OFF"]\n',
            r"\['JIT_OFF'\] both set \(run-env\) and removed \(unset-env\)",
        ),
        ('unset-env = ["PYTHONHASHSEED"]\n', "every counted run sets them"),
        ('numba-cpu = "haswell"\n', r"unknown \[tool.dmpbench.bench\] keys \['numba-cpu'\]"),
    ],
)
def test_bad_environment_settings_are_refused_by_name(
    tmp_path: Path, body: str, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        _settings(tmp_path, body)


def test_both_runs_set_run_env_and_remove_unset_env(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    cfg = _settings(tmp_path, 'run-env = { JIT_CPU = "haswell" }\nunset-env = ["JIT_OFF"]\n')
    monkeypatch.setenv("JIT_OFF", "1")
    monkeypatch.setenv("JIT_CPU", "host")
    monkeypatch.setenv("PYTHONPATH", "/elsewhere")
    env = runner.run_env(cfg, runner.Target(tmp_path, (tmp_path / "src",), safe=True))
    assert env["JIT_CPU"] == "haswell" and "JIT_OFF" not in env
    assert {k: env[k] for k in environment.RUN_SETTINGS} == environment.RUN_SETTINGS
    assert env["PYTHONPATH"].split(":") == [str(tmp_path / "src"), "/elsewhere"]
    assert env["PYTHONSAFEPATH"] == "1"


def test_the_project_may_replace_one_of_the_tools_own_settings(tmp_path: Path) -> None:
    cfg = _settings(tmp_path, 'run-env = { OPENBLAS_CORETYPE = "Neoverse" }\n')
    env = runner.run_env(cfg, runner.Target(tmp_path))
    assert env["OPENBLAS_CORETYPE"] == "Neoverse"
    assert runner.describe(cfg)["settings"]["OPENBLAS_CORETYPE"] == "Neoverse"


@given(
    cpu=st.sampled_from(["haswell", "skylake-avx512", "znver3", ""]),
    other=st.sampled_from(["haswell", "skylake-avx512", "znver3", ""]),
)
def test_another_jit_target_is_another_environment(cpu: str, other: str) -> None:
    """The value a project's ``run-env`` sets is part of what the gate compares."""
    a = environment.describe(["pytest"], {"JIT_CPU": cpu}, ["JIT_OFF"])
    b = environment.describe(["pytest"], {"JIT_CPU": other}, ["JIT_OFF"])
    diffs = environment.differences(a, b)
    if cpu == other:
        assert diffs == []
    else:
        assert diffs == [f"settings.JIT_CPU: {cpu!r} (baseline) vs {other!r} (now)"]
    unset = environment.describe(["pytest"], {"JIT_CPU": cpu}, [])
    assert environment.differences(a, unset) == ["unset: ['JIT_OFF'] (baseline) vs [] (now)"]


def test_a_worktree_is_described_by_this_tool_not_by_its_own_copy(tmp_path: Path) -> None:
    """The description of a run on another path (a worktree of an older commit) comes from
    this version's environment module in that interpreter, not from the tree's own one."""
    old = tmp_path / "tree" / "dmpbench" / "bench"
    old.mkdir(parents=True)
    for init in (old.parent / "__init__.py", old / "__init__.py"):
        init.write_text("")
    (old / "environment.py").write_text("raise ImportError('the worktree’s own module')\n")
    cfg = _settings(tmp_path, 'packages = ["pytest"]\nrun-env = { JIT_CPU = "haswell" }\n')
    target = runner.Target(tmp_path, (tmp_path / "tree",), safe=True)
    described = runner._environment(cfg, target, runner.run_env(cfg, target))
    assert described == json.loads(json.dumps(runner.describe(cfg)))


def test_a_recorded_commit_is_counted_in_this_runs_environment(tmp_path: Path) -> None:
    """What runs comes from the commit's settings, the environment from this run's, and a
    setting this version no longer knows (an older spelling) does not stop the count."""
    (tmp_path / "pyproject.toml").write_text(
        textwrap.dedent("""\
            [tool.dmpbench.bench]
            paths = ["bench"]
            calls = 7
            packages = ["numpy"]
            numba-cpu = "haswell"
            worktree-pythonpath = ["src"]
            """)
    )
    now = config.BenchConfig(
        root=ROOT, packages=("pytest",), run_env={"JIT_CPU": "haswell"}, unset_env=("JIT_OFF",)
    )
    cfg = worktree.commit_settings(now, tmp_path)
    assert (cfg.root, cfg.paths, cfg.calls, cfg.worktree_pythonpath) == (
        tmp_path,
        ("bench",),
        7,
        ("src",),
    )
    assert (cfg.packages, cfg.run_env, cfg.unset_env) == (now.packages, now.run_env, ("JIT_OFF",))


def test_this_repository_names_its_jit_in_its_settings_and_its_baseline() -> None:
    """numba's target CPU, and numba never disabled, in every counted run; the committed
    baseline was counted with the same settings (no re-measurement for them)."""
    cfg = config.load(ROOT)
    assert cfg.run_env == {"NUMBA_CPU_NAME": "haswell", "NUMBA_CPU_FEATURES": ""}
    assert cfg.unset_env == ("NUMBA_DISABLE_JIT",)
    recorded = json.loads(cfg.baseline_path.read_text())["environment"]
    now = runner.describe(cfg)
    assert recorded["settings"] == now["settings"] and recorded["unset"] == now["unset"]
    assert set(recorded) == set(now)  # the same kinds of information, none missing
