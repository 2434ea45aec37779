"""code_version: the commit of the checkout ("+dirty" only for what makes results) or build."""

from __future__ import annotations

from conftest import git

from crowdbench.provenance import BUILD_COMMIT_FILE, built_commit, checkout_commit, code_version


def test_only_changes_to_what_makes_results_mark_the_code_dirty(tmp_path):
    """Training logs written during a run do not make its results '+dirty'; a planner edit does."""

    (tmp_path / "planners").mkdir()
    (tmp_path / "planners" / "p.py").write_text("x = 1\n")
    (tmp_path / "progress.jsonl").write_text("{}\n")
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "crowdbench"\n')
    git(tmp_path, "init", "-q")
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-qm", "init")
    clean = code_version(tmp_path)["commit"]
    assert len(clean) == 40 and not clean.endswith("+dirty")
    (tmp_path / "progress.jsonl").write_text("{}\n{}\n")
    assert code_version(tmp_path)["commit"] == clean
    (tmp_path / "planners" / "p.py").write_text("x = 2\n")
    assert code_version(tmp_path)["commit"] == clean + "+dirty"


def test_a_git_repository_that_is_not_crowdbench_gives_no_commit(tmp_path):
    """A wheel in a venv inside someone's repository must not record that repository's commit."""

    (tmp_path / "pyproject.toml").write_text('[project]\nname = "their-project"\n')
    git(tmp_path, "init", "-q")
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-qm", "init")
    assert code_version(tmp_path)["commit"] == "unknown"
    assert code_version()["commit"] != "unknown"  # this checkout is crowdbench's


def test_crowdbench_inside_another_repository_counts_only_where_that_repository_tracks_it(
    tmp_path,
):
    """An sdist unpacked in someone's repository holds crowdbench's pyproject.toml, but their
    commit does not pin it until they commit it: then it is a vendored copy, and it does."""

    (tmp_path / "theirs.txt").write_text("their project\n")
    git(tmp_path, "init", "-q")
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-qm", "theirs")
    inner = tmp_path / "crowdbench-0.1.0"
    (inner / "planners").mkdir(parents=True)
    (inner / "pyproject.toml").write_text('[project]\nname = "crowdbench"\n')
    (inner / "planners" / "p.py").write_text("x = 1\n")
    assert checkout_commit(inner) is None  # untracked: their HEAD says nothing of these files
    assert code_version(inner)["commit"] == "unknown"
    git(tmp_path, "add", ".")
    git(tmp_path, "commit", "-qm", "vendor crowdbench")
    vendored = git(tmp_path, "rev-parse", "HEAD")
    assert checkout_commit(inner) == vendored
    (inner / "planners" / "p.py").write_text("x = 2\n")  # the dirty check looks inside the copy
    assert checkout_commit(inner) == vendored + "+dirty"
    assert code_version()["commit"] != "unknown"  # this checkout is crowdbench's


def test_an_installed_package_reports_the_commit_its_build_wrote(tmp_path):
    """A wheel's ``site-packages/crowdbench/_build_commit.txt``, written by build_hooks.py."""
    package = tmp_path / "crowdbench"
    package.mkdir()
    assert code_version(tmp_path)["commit"] == "unknown"
    (package / BUILD_COMMIT_FILE).write_text("0123abc+dirty\n")
    assert built_commit(package) == "0123abc+dirty"
    assert code_version(tmp_path)["commit"] == "0123abc+dirty"
    (package / BUILD_COMMIT_FILE).write_text("\n")
    assert code_version(tmp_path)["commit"] == "unknown"
