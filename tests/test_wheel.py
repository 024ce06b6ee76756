"""The wheel works outside the repository.

The wheel is built from a copy of the working tree (the files git sees: tracked and
untracked-but-not-ignored, so nothing of ``.venv``, ``build`` or caches), installed into
a fresh virtual environment in a temporary directory, and ``dmpbench`` is run there from
another temporary directory, where no ``results/`` folder or source checkout is in reach.

The fresh environment gets its third-party packages without downloading them: the
distributions of dmpbench's runtime dependency closure (read from the wheel's own
metadata) are linked file by file from this test's environment into the new
site-packages, and ``pip install --no-index`` of the wheel then has to find every
requirement it declares satisfied there.  Nothing of the repository, of the editable
install or of the test/dev tools is visible to it.
"""

from __future__ import annotations

import csv
import math
import os
import re
import shutil
import subprocess
import sys
import zipfile
from importlib import metadata
from pathlib import Path

import pytest
from dmpbench.variants import peers

from tests.test_package_list import package_dirs

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
#: Import package (as a path in the wheel) -> repository folder, from pyproject.toml.
PACKAGE_DIRS = {name.replace(".", "/"): folder for name, folder in package_dirs().items()}
DEMOS = "scenarios/data/paper_demos"


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None, timeout: float = 300):
    return subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )


def _pip_env() -> dict[str, str]:
    """pip without this machine's configuration (index mirrors, find-links): all is local."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PIP_")}
    env.update(PIP_CONFIG_FILE=os.devnull, PIP_DISABLE_PIP_VERSION_CHECK="1")
    return env


def _source_files() -> list[str]:
    """The working tree's files as git sees them (tracked, or untracked and not ignored)."""
    proc = _run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], ROOT)
    if proc.returncode != 0:
        pytest.skip(f"not a git checkout: {proc.stderr.strip()}")
    return sorted(f for f in proc.stdout.split("\0") if f and (ROOT / f).is_file())


@pytest.fixture(scope="module")
def sources() -> list[str]:
    return _source_files()


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory, sources: list[str]) -> Path:
    src = tmp_path_factory.mktemp("src")
    for f in sources:
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    out = tmp_path_factory.mktemp("dist")
    proc = _run(
        [sys.executable, "-m", "pip", "wheel", src, "--no-deps", "--no-build-isolation",
         "--no-index", "-q", "-w", out],
        src,
        _pip_env(),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (whl,) = out.glob("dmpbench-*.whl")
    return whl


def test_the_wheel_holds_the_dmpbench_package_alone(wheel: Path, sources: list[str]) -> None:
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        dist_info = {n.split("/", 1)[0] for n in names if ".dist-info/" in n}
        (info,) = dist_info
        top_level = zf.read(f"{info}/top_level.txt").decode().split()
    assert top_level == ["dmpbench"]
    # nothing from the repository root (tests, results, examples, the benchmark gate, ...)
    leaked = sorted(n for n in names if not n.startswith(("dmpbench/", f"{info}/")))
    assert leaked == []
    # every module of the five package folders, and nothing else that is Python
    expected = {
        f"{pkg}/{f[len(folder) + 1 :]}"
        for pkg, folder in PACKAGE_DIRS.items()
        for f in sources
        if f.startswith(f"{folder}/") and f.endswith(".py") and "/" not in f[len(folder) + 1 :]
    }
    assert {n for n in names if n.endswith(".py")} == expected
    # the shipped demonstrations, their licence and the scenario data
    demos = {f for f in sources if f.startswith(f"{DEMOS}/")}
    assert any(f.endswith(".csv") for f in demos)
    for f in demos | {f"{DEMOS}/LICENSE"}:
        assert f"dmpbench/{f}" in names, f
    for f in sources:
        if re.fullmatch(r"scenarios/data/[^/]+\.(json|toml)", f):
            assert f"dmpbench/{f}" in names, f
    # both licences in the metadata
    assert {f"{info}/licenses/LICENSE", f"{info}/licenses/{DEMOS}/LICENSE"} <= names


# --------------------------------------------------------------------------- #
# a fresh environment outside the repository
# --------------------------------------------------------------------------- #
def _runtime_closure(wheel: Path) -> list[metadata.Distribution]:
    """The installed distributions the wheel's requirements need, transitively (no extras)."""
    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    with zipfile.ZipFile(wheel) as zf:
        (meta,) = [n for n in zf.namelist() if n.endswith(".dist-info/METADATA")]
        requires = [
            v.strip()
            for k, v in (
                ln.split(":", 1) for ln in zf.read(meta).decode().splitlines() if ":" in ln
            )
            if k == "Requires-Dist"
        ]
    todo = [(Requirement(r), "") for r in requires]
    seen: dict[str, metadata.Distribution] = {}
    done: set[tuple[str, str]] = set()  # (distribution, extra) whose requirements are queued
    while todo:
        req, extra = todo.pop()
        if req.marker is not None and not req.marker.evaluate({"extra": extra}):
            continue
        dist = metadata.distribution(req.name)
        assert dist.version in req.specifier, (str(req), dist.version)
        name = canonicalize_name(req.name)
        seen[name] = dist
        for wanted in {"", *req.extras}:
            if (name, wanted) not in done:
                done.add((name, wanted))
                todo += [(Requirement(r), wanted) for r in dist.requires or []]
    return list(seen.values())


def _link_distribution(dist: metadata.Distribution, site: Path) -> None:
    """Symlink the top-level files and folders of one installed distribution into ``site``."""
    base = Path(str(dist.locate_file("")))
    tops = {Path(str(f)).parts[0] for f in dist.files or [] if not str(f).startswith("..")}
    for top in tops:
        if top == "__pycache__":
            continue
        target = site / top
        if not target.exists():
            target.symlink_to(base / top, target_is_directory=(base / top).is_dir())


@pytest.fixture(scope="module")
def venv(tmp_path_factory: pytest.TempPathFactory, wheel: Path) -> Path:
    env_dir = tmp_path_factory.mktemp("venv")
    proc = _run([sys.executable, "-m", "venv", "--without-pip", "--clear", env_dir], env_dir)
    assert proc.returncode == 0, proc.stderr
    python = env_dir / "bin" / "python"
    site = Path(
        _run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], env_dir)
        .stdout.strip()
    )  # fmt: skip
    assert site.is_dir() and env_dir in site.parents
    closure = _runtime_closure(wheel)
    assert "dmpbench" not in {d.metadata["Name"].lower() for d in closure}
    for dist in closure:
        _link_distribution(dist, site)
    # --no-index: every requirement of the wheel must already be met by the linked closure
    proc = _run(
        [sys.executable, "-m", "pip", "--python", python, "install", "--no-index", "-q", wheel],
        env_dir,
        _pip_env(),
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    proc = _run([sys.executable, "-m", "pip", "--python", python, "check"], env_dir, _pip_env())
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return env_dir


@pytest.fixture
def workdir(tmp_path: Path) -> Path:
    assert ROOT not in tmp_path.parents
    return tmp_path


def _env(venv: Path) -> dict[str, str]:
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("PYTHON", "VIRTUAL_ENV", "DMPBENCH_"))
    }
    env.update(MPLBACKEND="Agg", PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}")
    return env


def _dmpbench(venv: Path, cwd: Path, *args: str, timeout: float = 300):
    return _run([venv / "bin" / "dmpbench", *args], cwd, _env(venv), timeout)


def test_the_installed_package_is_the_wheel_not_the_repository(venv: Path, workdir: Path) -> None:
    code = (
        "import dmpbench, dmpbench.variants, dmpbench.reports.cli as c, sys;"
        "print(dmpbench.__file__); print(dmpbench.variants.__file__); print(c.__file__)"
    )
    proc = _run([venv / "bin" / "python", "-c", code], workdir, _env(venv))
    assert proc.returncode == 0, proc.stderr
    for line in proc.stdout.split():
        path = Path(line)
        assert venv in path.parents and not path.is_symlink(), line
        assert ROOT not in path.resolve().parents, line


def test_dmpbench_runs_from_the_wheel(venv: Path, workdir: Path) -> None:
    listed = _dmpbench(venv, workdir, "list")
    assert listed.returncode == 0, listed.stderr
    for needle in ("variants:", "dmp_pp", "vmp", "scenarios:", "suites:", "paper", "metrics:"):
        assert needle in listed.stdout, needle
    assert "broken plug-ins" not in listed.stdout

    checked = _dmpbench(venv, workdir, "check", "dmp_pp")
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "dmp_pp" in checked.stdout

    # outside a source checkout there is no results/ to write to: it asks for --out
    no_out = _dmpbench(venv, workdir, "reproduce")
    assert no_out.returncode == 2 and "--out" in no_out.stderr, no_out.stderr
    # the benchmark gate is a repository tool, not a command of the installed package
    assert _dmpbench(venv, workdir, "bench-gate").returncode == 2

    out = workdir / "report"
    repro = _dmpbench(venv, workdir, "reproduce", "--out", "report", "--quiet", timeout=600)
    assert repro.returncode == 0, repro.stdout + repro.stderr
    assert "report:" in repro.stdout
    assert (out / "index.md").is_file()
    assert any((out / "figures").glob("*.png"))
    assert sorted(os.listdir(workdir)) == ["report"]  # wrote nothing else
    # the committed reference's tables and numbers (to 1e-3: exactness, which another BLAS
    # build or dependency version can move by ~1e-5, is test_report's business)
    committed = ROOT / "results" / "paper"
    assert {p.name for p in (out / "tables").iterdir()} == {
        p.name for p in (committed / "tables").iterdir()
    }
    # the fresh environment has no peers extra: the committed peers' rows are left out
    peer_names = {p.name for p in peers.PEERS}
    families = ("shape_error", "via_point_error")
    new = _read_rows(out / "results.csv", families)
    old = {
        k: v
        for k, v in _read_rows(committed / "results.csv", families).items()
        if k[1] not in peer_names
    }
    assert new.keys() == old.keys(), set(new) ^ set(old)
    for key, value in old.items():
        assert _same(new[key], value), (key, new[key], value)


def _read_rows(path: Path, families: tuple[str, ...]) -> dict[tuple[str, str, str], str]:
    """``(scenario, variant, metric) -> value`` of a results.csv's rows of ``families``."""
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {
        (r["scenario"], r["variant"], r["metric"]): r["value"]
        for r in rows
        if r["metric"].partition(".")[0] in families
    }


def _same(a: str, b: str) -> bool:
    try:
        x, y = float(a), float(b)
    except ValueError:
        return a == b
    return (math.isnan(x) and math.isnan(y)) or math.isclose(x, y, rel_tol=1e-3, abs_tol=1e-9)
