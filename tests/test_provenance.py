"""code_version: the commit of crowdbench's own checkout, "+dirty" only for what makes results."""

from __future__ import annotations

import subprocess

from crowdbench.provenance import code_version


def test_only_changes_to_what_makes_results_mark_the_code_dirty(tmp_path):
    """Training logs written during a run do not make its results '+dirty'; a planner edit does."""

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    (tmp_path / "planners").mkdir()
    (tmp_path / "planners" / "p.py").write_text("x = 1\n")
    (tmp_path / "progress.jsonl").write_text("{}\n")
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "crowdbench"\n')
    git("init", "-q")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "init")
    clean = code_version(tmp_path)["commit"]
    assert len(clean) == 40 and not clean.endswith("+dirty")
    (tmp_path / "progress.jsonl").write_text("{}\n{}\n")
    assert code_version(tmp_path)["commit"] == clean
    (tmp_path / "planners" / "p.py").write_text("x = 2\n")
    assert code_version(tmp_path)["commit"] == clean + "+dirty"


def test_a_git_repository_that_is_not_crowdbench_gives_no_commit(tmp_path):
    """A wheel in a venv inside someone's repository must not record that repository's commit."""

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    (tmp_path / "pyproject.toml").write_text('[project]\nname = "their-project"\n')
    git("init", "-q")
    git("add", ".")
    git("-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "init")
    assert code_version(tmp_path)["commit"] == "unknown"
    assert code_version()["commit"] != "unknown"  # this checkout is crowdbench's
