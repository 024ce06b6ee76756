"""Time limits that hold: per conformance check, and for cells that ignore signals.

Each test reproduces a hang with a plug-in file (as a user would load one with
``--plugin``) and a short limit.
"""

from __future__ import annotations

import textwrap
import time
from pathlib import Path

import pytest
from dmpbench.reports.cli import main
from dmpbench.variants import check_variant

GOAL_SLEEPY = '''
import time
import numpy as np
from dmpbench.variants import Changes, Demo, State, Variant, register


class GoalSleepy(Variant):
    """A point attractor whose set_goal never returns (a hang in a few checks only)."""

    name = "{name}"
    label = "GoalSleepy"
    capabilities = frozenset({{"online_goal"}})

    def _fit(self, demo: Demo) -> None:
        pass

    def _start(self, y0, goal, duration) -> State:
        self._t, self._y, self._dy, self._g = 0.0, y0.copy(), np.zeros_like(y0), goal
        self._w = 10.0 / duration
        return self._now()

    def _acc(self):
        return self._w**2 * (self._g - self._y) - 2 * self._w * self._dy

    def _now(self) -> State:
        s = min(self._t * self._w / 10.0, 1.0)
        return State(self._t, s, self._y.copy(), self._dy.copy(), self._acc())

    def set_goal(self, goal):
        time.sleep(3600)

    def _step(self, dt: float, changes: Changes) -> State:
        self._dy = self._dy + dt * self._acc()
        self._y = self._y + dt * self._dy
        self._t += dt
        return self._now()


register(GoalSleepy)
'''


def _plugin(tmp_path: Path, template: str, name: str) -> Path:
    path = tmp_path / f"{name}.py"
    path.write_text(textwrap.dedent(template).format(name=name))
    return path


def test_a_check_over_its_time_limit_fails_and_the_others_still_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plug = _plugin(tmp_path, GOAL_SLEEPY, "goal_sleepy")
    t0 = time.monotonic()
    code = main(["check", "goal_sleepy", "--plugin", str(plug), "--check-timeout", "0.3"])
    elapsed = time.monotonic() - t0
    out = capsys.readouterr().out
    assert code == 1
    assert elapsed < 30, elapsed
    lines = {ln.split()[1]: ln for ln in out.splitlines()[1:-1] if ln.startswith("  ")}
    timed_out = {n for n, ln in lines.items() if "timed out after 0.3 s" in ln}
    assert "capabilities.online_goal" in timed_out, out
    assert all(lines[n].lstrip().startswith("FAIL") for n in timed_out)
    # the checks that never call set_goal ran and passed after the ones that hung
    assert lines["interface.step"].lstrip().startswith("PASS"), out
    assert lines["behaviour.reverse_returns"].lstrip().startswith("SKIP"), out
    assert "did not finish within" not in out  # the variant's own limit was not needed


def test_check_variant_takes_a_per_check_limit() -> None:
    report = check_variant("dmp", check_timeout=60.0)
    assert report.passed
    with pytest.raises(ValueError, match="check_timeout"):
        check_variant("dmp", check_timeout=0.0)


def test_watchdog_time_limits_nest() -> None:
    """An inner limit inside an outer one: each expires to its own call, none fires later."""
    import signal

    from dmpbench.watchdog import TimeLimitExceeded, call_with_time_limit

    def inner_then_outer() -> None:
        with pytest.raises(TimeLimitExceeded, match=r"after 0\.1 s"):
            call_with_time_limit(lambda: time.sleep(5), 0.1)  # the inner one expires
        call_with_time_limit(lambda: time.sleep(5), 30.0)  # the outer one stops this

    t0 = time.monotonic()
    with pytest.raises(TimeLimitExceeded, match=r"after 0\.4 s"):
        call_with_time_limit(inner_then_outer, 0.4)
    assert 0.35 < time.monotonic() - t0 < 2.0
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert call_with_time_limit(lambda: time.sleep(0.3) or 1, 5.0) == 1  # no stray alarm


DEAF = '''
import os
import signal
import time
import numpy as np
from dmpbench.variants import Changes, Demo, State, Variant, register


class Deaf(Variant):
    """Ignores SIGALRM, then blocks ({how}): the in-process watchdog cannot stop it."""

    name = "{name}"
    label = "Deaf"

    def _fit(self, demo: Demo) -> None:
        pass

    def _start(self, y0, goal, duration) -> State:
        self._t, self._g = 0.0, goal
        z = np.zeros_like(y0)
        return State(0.0, 0.0, y0.copy(), z, z.copy())

    def _step(self, dt: float, changes: Changes) -> State:
        if "{how}" == "sleep":
            signal.signal(signal.SIGALRM, signal.SIG_IGN)
            time.sleep(3600)
        else:
            os.kill(os.getpid(), signal.SIGKILL)  # a crash in a C extension, an OOM kill
        self._t += dt
        z = np.zeros_like(self._g)
        return State(self._t, 1.0, self._g.copy(), z, z.copy())


register(Deaf)
'''


def _run(plug: Path, out: Path, variant: str, jobs: str, *extra: str) -> list[str]:
    return [
        "run",
        "--plugin",
        str(plug),
        "--scenario",
        "goal_at_start",
        "mirroring",
        "--variant",
        variant,
        "dmp",
        "--out",
        str(out),
        "--quiet",
        "--jobs",
        jobs,
        *extra,
    ]


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_a_cell_that_ignores_sigalrm_is_killed_at_its_limit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], jobs: str
) -> None:
    """Before: the SIGALRM watchdog was the only limit, and this sweep never ended."""
    import json

    from dmpbench.engine import store

    name = f"alarm_deaf{jobs}"
    plug = tmp_path / f"{name}.py"
    plug.write_text(textwrap.dedent(DEAF).format(name=name, how="sleep"))
    out = tmp_path / "run"
    t0 = time.monotonic()
    code = main(_run(plug, out, name, jobs, "--cell-timeout", "1"))
    elapsed = time.monotonic() - t0
    err = capsys.readouterr().err
    assert code == 1, err  # timed-out cells are failures
    assert elapsed < 30, elapsed
    assert "timed out" in err and "1 s" in err
    meta = json.loads((out / "meta.json").read_text())
    assert {k: c["status"] for k, c in meta["cells"].items()} == {
        f"goal_at_start__{name}": "timed_out",
        "goal_at_start__dmp": "ok",
        f"mirroring__{name}": "timed_out",
        "mirroring__dmp": "ok",
    }
    rec = store.read_record(out, f"mirroring__{name}")
    assert rec is not None and rec["info"] == {"timeout": 1.0, "worker_killed": True}
    assert "worker process was killed" in rec["note"]
    # nothing finished is lost: the other cells ran, with their files, into results.csv
    df = store.read_results(out)
    assert set(df.variant) == {name, "dmp"}
    assert store.read_cell(out, "mirroring__dmp")[0]["status"] == "ok"
    assert store.trajectory_path(out, "mirroring", "dmp").is_file()


def test_a_worker_that_dies_fails_its_cell_and_the_sweep_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from dmpbench.engine import store

    plug = tmp_path / "dies.py"
    plug.write_text(textwrap.dedent(DEAF).format(name="dies", how="kill"))
    out = tmp_path / "run"
    assert main(_run(plug, out, "dies", "1")) == 1
    rec = store.read_record(out, "goal_at_start__dies")
    assert rec is not None and rec["status"] == "failed"
    assert "worker process running the cell died (killed by signal 9)" in rec["note"]
    assert store.read_record(out, "goal_at_start__dmp")["status"] == "ok"  # type: ignore[index]
    assert len(store.read_results(out)) > 0


def test_dask_says_at_run_start_that_cell_limits_are_not_enforced(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    distributed = pytest.importorskip("dask.distributed")
    from dmpbench.engine.executors import DaskExecutor
    from dmpbench.engine.sweep import run_sweep

    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        recs = run_sweep(
            ["mirroring"],
            ["dmp"],
            tmp_path / "run",
            progress=False,
            executor=DaskExecutor(client=client),
            cell_timeout=5.0,
        )
    assert [r["status"] for r in recs] == ["ok"]
    err = capsys.readouterr().err
    assert "warning: the cell time limit (5 s, --cell-timeout) is not enforced" in err
    assert "dask executor" in err


SPAWNS = '''
import os
import signal
import subprocess
import time
import numpy as np
from dmpbench.variants import Changes, Demo, State, Variant, register


class Spawns(Variant):
    """Starts a child process, writes its pid and process group, then hangs ({how})."""

    name = "{name}"
    label = "Spawns"

    def _fit(self, demo: Demo) -> None:
        pass

    def _start(self, y0, goal, duration) -> State:
        z = np.zeros_like(y0)
        return State(0.0, 0.0, y0.copy(), z, z.copy())

    def _step(self, dt: float, changes: Changes) -> State:
        if "{how}" == "deaf":  # the worker's watchdog and a polite kill are both ignored
            signal.signal(signal.SIGALRM, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)  # inherited by the child too
        child = subprocess.Popen(["sleep", "1234"])
        with open({pids!r}, "a") as fh:
            fh.write(f"{{child.pid}} {{os.getpgid(0)}}\\n")
        time.sleep(3600)
        raise AssertionError("not reached")


register(Spawns)
'''


def _alive(pid: int) -> bool:
    """True for a running process (a zombie nobody reaped is dead)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")


def _group_members(pgid: int) -> list[int]:
    members = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] not in ("Z", "X"):
                members.append(int(entry.name))
    return members


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")
@pytest.mark.parametrize("how", ["deaf", "alarmed"])
def test_a_timed_out_cell_leaves_no_process_of_its_group_behind(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], how: str
) -> None:
    """Before: the worker alone was killed, and the cell's ``sleep 1234`` lived on (PPID 1)."""
    import json

    name = f"spawns_{how}"
    pids = tmp_path / "pids.txt"
    plug = tmp_path / f"{name}.py"
    plug.write_text(textwrap.dedent(SPAWNS).format(name=name, how=how, pids=str(pids)))
    out = tmp_path / "run"
    argv = _run(plug, out, name, "1", "--cell-timeout", "1")
    argv[argv.index("mirroring")] = "goal_at_start"  # one scenario: goal_at_start twice is one
    assert main(argv) == 1, capsys.readouterr().err
    meta = json.loads((out / "meta.json").read_text())
    assert meta["cells"][f"goal_at_start__{name}"]["status"] == "timed_out"
    started = [tuple(map(int, line.split())) for line in pids.read_text().splitlines()]
    assert len(started) == 1
    child, group = started[0]
    deadline = time.monotonic() + 5.0  # SIGKILL is asynchronous: give the kernel a moment
    while (_alive(child) or _group_members(group)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(child), f"the cell's child {child} survived"
    assert _group_members(group) == [], "processes of the cell's group survived"
