"""The package stands on its own: what a wheel holds, one version, a small git, no path hacks.

The slow test builds a wheel from the checkout's files, installs it into a fresh virtual env
(which borrows this env's dependencies through a ``.pth`` line, so nothing is downloaded) and
runs the README's first commands from an empty directory.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import re
import shutil
import site
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from pathlib import Path

import pytest
import yaml
from conftest import git, write_planner_package

import crowdbench
from crowdbench.resources import shipped_suites, suites_dir

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
MAX_TRACKED_KB = 2000  # no tracked file over 2 MB: the large-file guard of pre-commit
# where the package directories come from: the checkout's folder for each installed package
PACKAGE_ROOTS = {
    "crowdbench": "crowdbench",
    "crowdbench_planners": "planners",
    "crowdbench.suites": "scenarios",
}


def _git(*args: str) -> list[str]:
    out = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip(f"not a git checkout: {out.stderr.strip()}")
    return [line for line in out.stdout.splitlines() if line]


def _checkout_files() -> list[str]:
    """Tracked files and untracked ones git does not ignore: what a commit would hold."""
    return [f for f in _git("ls-files", "-co", "--exclude-standard") if (ROOT / f).is_file()]


def _installed_name(path: str) -> str | None:
    """The path a checkout file has in the wheel, or None if it is not package content."""
    for package, folder in sorted(PACKAGE_ROOTS.items(), key=lambda kv: -len(kv[1])):
        if path.startswith(folder + "/"):
            return package.replace(".", "/") + path[len(folder) :]
    return None


def test_shipped_suites_are_the_yaml_files_of_scenarios():
    assert suites_dir().resolve() == (ROOT / "scenarios").resolve()
    expected = {p.stem for p in (ROOT / "scenarios").glob("*.yaml")}
    assert set(shipped_suites()) == expected and "low_density" in expected
    assert list(shipped_suites()) == sorted(expected)


def test_shipped_suites_from_another_working_directory(tmp_path):
    code = "from crowdbench.resources import shipped_suites; print(*shipped_suites())"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == sorted(p.stem for p in (ROOT / "scenarios").glob("*.yaml"))


def test_every_package_directory_is_listed_in_pyproject():
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    mapped = PYPROJECT["tool"]["setuptools"]["package-dir"]
    assert {k: v for k, v in PACKAGE_ROOTS.items() if k in mapped} == mapped
    found = set()
    for f in _checkout_files():
        name = _installed_name(f)
        if name is not None and "__pycache__" not in name:
            found.add(".".join(Path(name).parent.parts))
    assert found == listed, (
        f"in the checkout, not listed: {found - listed}; stale: {listed - found}"
    )


def test_one_version_source():
    assert crowdbench.__version__ == importlib.metadata.version("crowdbench")
    assert crowdbench.__version__ == PYPROJECT["project"]["version"]
    init = (ROOT / "crowdbench" / "__init__.py").read_text()
    assert not re.search(r"__version__\s*=\s*[\"']", init), "a version literal in __init__.py"


def test_changelog_names_the_current_version():
    text = (ROOT / "CHANGELOG.md").read_text()
    assert "## Unreleased" in text
    assert re.search(rf"^## {re.escape(crowdbench.__version__)}\b", text, re.M)


def test_no_tracked_file_is_large():
    # pre-commit's check-added-large-files: a file fails when ceil(bytes / 1024) > maxkb
    sizes = {f: (ROOT / f).stat().st_size for f in _git("ls-files") if (ROOT / f).is_file()}
    large = {f: n for f, n in sizes.items() if -(-n // 1024) > MAX_TRACKED_KB}
    assert not large, f"tracked files over {MAX_TRACKED_KB} KB: {large}"


def test_runs_are_ignored_and_resume_states_are_not():
    assert not _git("ls-files", "runs")
    probe = ["runs/x/progress.jsonl", "runs/train/a/checkpoints/last.pt"]
    assert _git("check-ignore", "--no-index", *probe) == probe
    kept = "training/resume/a/state.pt"
    out = subprocess.run(["git", "-C", str(ROOT), "check-ignore", "--no-index", "-q", kept])
    assert out.returncode == 1, f"{kept} is ignored"


def test_precommit_guards_match_the_pins():
    config = yaml.safe_load((ROOT / ".pre-commit-config.yaml").read_text())
    hooks = {h["id"]: (repo, h) for repo in config["repos"] for h in repo["hooks"]}
    assert {"ruff-check", "ruff-format", "check-added-large-files"} <= set(hooks)
    # the hook's ruff is in the test extra's range and of the installed ruff's minor series:
    # ruff changes its formatting style and default rules in minor releases only, so the hook
    # and `make lint` agree; an exact match would break at every patch release on PyPI
    ruff_repo = hooks["ruff-check"][0]
    rev = re.fullmatch(r"v(\d+)\.(\d+)\.(\d+)", ruff_repo["rev"])
    assert rev, ruff_repo["rev"]
    installed = importlib.metadata.version("ruff").split(".")[:2]
    assert [rev[1], rev[2]] == installed
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    pin = next(d for d in extra["test"] if d.startswith("ruff"))
    assert pin == f"ruff>={rev[1]}.{rev[2]},<{rev[1]}.{int(rev[2]) + 1}"
    assert hooks["check-added-large-files"][1]["args"] == [f"--maxkb={MAX_TRACKED_KB}"]


def test_no_script_edits_sys_path():
    offenders = [
        f"{f}:{n}"
        for f in _git("ls-files", "bench", "training", "crowdbench", "planners")
        if f.endswith(".py")
        for n, line in enumerate((ROOT / f).read_text().splitlines(), 1)
        if "sys.path" in line
    ]
    assert not offenders


def test_no_repository_file_shadows_an_import_name():
    # a script's folder is sys.path[0]: a bench/crowdbench_planners.py would hide the package
    for folder in ("bench", "training"):
        for f in (ROOT / folder).glob("*.py"):
            assert f.stem not in {"crowdbench", "crowdbench_planners", "tests"}, f


@pytest.mark.parametrize("target", ["test", "test-fast", "lint", "demo"])
def test_no_make_target_but_test_deps_installs_system_packages(target):
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    # -B: print every recipe, the install included, as on a fresh clone; -n: run none
    out = subprocess.run(
        ["make", "-C", str(ROOT), "-n", "-B", target], capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    assert "apt-get" not in out.stdout
    if target.startswith("test"):
        assert "-m pytest" in out.stdout
    deps = subprocess.run(
        ["make", "-C", str(ROOT), "-n", "-B", "test-deps"], capture_output=True, text=True
    )
    assert "apt-get" in deps.stdout


def _venv_python(venv: Path) -> Path:
    return venv / "bin" / "python"


def _commit_all(folder: Path) -> str:
    """``git init`` ``folder``, commit everything in it, and return the commit."""
    git(folder, "init", "-q")
    git(folder, "add", "-A")
    git(folder, "commit", "-qm", "build")
    return git(folder, "rev-parse", "HEAD")


def _build_wheel(src: Path, dist: Path) -> Path:
    """``pip wheel`` of ``src`` into ``dist`` (no build isolation, no download)."""
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation"]
        + ["--no-index", "-w", str(dist), str(src)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (found,) = dist.glob("crowdbench-*.whl")
    return found


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> tuple[Path, str]:
    """A copy of the checkout's files, committed to a git repository of its own; its commit."""
    src = tmp_path_factory.mktemp("src")
    for f in _checkout_files():
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    return src, _commit_all(src)


STALE = "build/lib/planners/stale.py"  # an earlier build's file (before the rename): not shipped


@pytest.fixture(scope="module")
def wheel(source, tmp_path_factory) -> Path:
    """A wheel built from that copy, beside the build folder an earlier build left."""
    stale = source[0] / STALE
    stale.parent.mkdir(parents=True)
    stale.write_text("x = 1\n")
    return _build_wheel(source[0], tmp_path_factory.mktemp("dist"))


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> Path:
    """A fresh venv holding the wheel; this env's site-packages come after it on sys.path."""
    venv = tmp_path_factory.mktemp("venv")
    subprocess.run(
        [sys.executable, "-m", "venv", "--clear", "--without-pip", str(venv)], check=True
    )
    (purelib,) = Path(venv, "lib").glob("python3*/site-packages")
    (purelib / "_crowdbench_test_base.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    subprocess.run(
        [str(_venv_python(venv)), "-m", "pip", "install", "-q", "--no-deps", "--no-index"]
        + ["--ignore-installed", str(wheel)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    return venv


@pytest.mark.slow
def test_wheel_holds_the_package_files(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {
        _installed_name(f)
        for f in _checkout_files()
        if _installed_name(f) and not f.endswith(("README.md", ".pyc"))
    }
    assert expected <= names, f"missing from the wheel: {sorted(expected - names)}"
    assert "crowdbench/suites/low_density.yaml" in names
    assert any(
        n.startswith("crowdbench_planners/checkpoints/") and n.endswith(".pt") for n in names
    )
    assert not any(
        n.startswith(("planners/", "tests/", "bench/", "training/", "runs/")) for n in names
    ), "an earlier build's files (build/lib) or files that are not package content"


@pytest.mark.slow
def test_the_wheel_carries_the_commit_it_was_built_from(source, wheel):
    commit = source[1]
    assert zipfile.ZipFile(wheel).read("crowdbench/_build_commit.txt").decode() == commit + "\n"


@pytest.mark.slow
def test_a_wheel_built_from_the_sdist_carries_the_commit(source, wheel, tmp_path):
    """pip and ``python -m build`` build the wheel from the sdist, which has no ``.git``; an
    sdist unpacked inside another git repository must not take that repository's commit.
    The sdist holds all the wheel needs: the two wheels hold the same files."""
    src, commit = source
    sdists = tmp_path / "sdist"
    subprocess.run(
        [
            sys.executable,
            "-c",
            f"from setuptools import build_meta; build_meta.build_sdist({str(sdists)!r})",
        ],
        cwd=src,
        check=True,
        capture_output=True,
        timeout=300,
    )
    (sdist,) = sdists.glob("crowdbench-*.tar.gz")
    other = tmp_path / "their_repo"
    other.mkdir()
    with tarfile.open(sdist) as tar:
        tar.extractall(other, filter="data")
    assert _commit_all(other) != commit
    (unpacked,) = other.glob("crowdbench-*")
    found = _build_wheel(unpacked, tmp_path / "dist")
    assert zipfile.ZipFile(found).read("crowdbench/_build_commit.txt").decode() == commit + "\n"
    assert sorted(zipfile.ZipFile(found).namelist()) == sorted(zipfile.ZipFile(wheel).namelist())
    # no git in an sdist shows an edit made after unpacking it: the digests it carries do
    with (unpacked / "scenarios" / "low_density.yaml").open("a") as suite:
        suite.write("# edited\n")
    edited = _build_wheel(unpacked, tmp_path / "dist_edited")
    recorded = zipfile.ZipFile(edited).read("crowdbench/_build_commit.txt").decode()
    assert recorded == commit.removesuffix("+dirty") + "+dirty\n"


@pytest.mark.slow
def test_installed_wheel_runs_a_suite_from_an_empty_directory(installed, source, tmp_path):
    work = tmp_path / "empty"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{installed / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    cli = str(installed / "bin" / "crowdbench")

    def run(*args: str) -> str:
        out = subprocess.run(args, cwd=work, env=env, capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, f"{' '.join(args)}:\n{out.stdout}\n{out.stderr}"
        return out.stdout

    where = run(
        str(_venv_python(installed)),
        "-c",
        "import crowdbench, crowdbench_planners, crowdbench.resources as r; "
        "print(crowdbench.__file__); print(crowdbench_planners.__file__); print(r.suites_dir())",
    ).split()
    assert all(Path(p).is_relative_to(installed) for p in where), where
    listing = run(cli, "scenarios")
    assert all(name in listing for name in shipped_suites()), listing
    suite = ("run", "low_density", "--seeds", "1")
    run(cli, *suite, "--planner", "orca", "--episodes", "2", "--out", "r")
    records = [json.loads(line) for line in (work / "r" / "results.jsonl").read_text().splitlines()]
    assert len(records) == 2
    # results made with the wheel say which code made them: the commit it was built from
    assert {r["code"]["commit"] for r in records} == {source[1]}
    assert run(cli, "--version") == f"crowdbench {crowdbench.__version__} (commit {source[1]})\n"
    run(cli, "leaderboard", "r", "--out", "l")
    assert "| orca |" in (work / "l" / "leaderboard.md").read_text()
    # a shipped checkpoint, loaded from the installed crowdbench_planners package
    run(cli, *suite, "--planner", "intention_gru:density=low", "--episodes", "1", "--out", "g")
    assert len((work / "g" / "results.jsonl").read_text().splitlines()) == 1


@pytest.mark.slow
def test_a_users_own_planners_package_and_the_built_in_planners_live_side_by_side(
    installed, tmp_path
):
    """A researcher's project with a ``planners/`` folder of its own, run from that project:
    its planner is found by ``planners.mine``, and the built-in ORCA the suite's humans use
    still loads (when the wheel installed a top-level ``planners``, one hid the other)."""
    mine = write_planner_package(tmp_path, "planners", "mine")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    args = ["run", "low_density", "--seeds", "1", "--episodes", "1", "--workers", "1"]
    args += ["--no-progress", "--planner", mine, "--planner", "orca"]
    out = subprocess.run(
        [str(_venv_python(installed)), "-m", "crowdbench", *args, "--out", "r"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    records = [
        json.loads(line) for line in (tmp_path / "r" / "results.jsonl").read_text().splitlines()
    ]
    assert sorted(r["planner"] for r in records) == ["orca", "planners.mine:Straight"]
    assert all(r["outcome"] != "planner_error" for r in records), records
