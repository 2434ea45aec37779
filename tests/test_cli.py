"""The crowdbench command: help, user errors as one line with exit 2, an end-to-end run."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest
from conftest import write_planner_package

from crowdbench.cli import main


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "crowdbench.cli", *args], capture_output=True, text=True
    )


@pytest.mark.parametrize(
    "args, fragment",
    [
        ((), "required"),
        (("run",), "required"),
        (
            ("run", "low_density", "--planner", "nope", "--out", "X"),
            "unknown planner 'nope' (available: ",
        ),
        (("run", "missing.yaml", "--planner", "orca", "--out", "X"), "no such suite file"),
        (
            ("run", "low_density", "--planner", "orca", "--seeds", "0", "--out", "X"),
            "seeds: must be >= 1",
        ),
        (
            ("run", "low_density", "--planner", "orca", "--episodes", "x", "--out", "X"),
            "expected an integer",
        ),
        (("run", "low_density", "--planner", "orca:horizon=2", "--out", "X"), "unknown key"),
        (("run", "low_density", "--planner", "orca", "--planner", "orca", "--out", "X"), "twice"),
        (("leaderboard", "nowhere", "--out", "X"), "no such results file"),
        (("scenarios", "validate", "missing.yaml"), "no such suite file"),
        (("frobnicate",), "invalid choice"),
    ],
)
def test_user_errors_are_one_line_and_exit_2(tmp_path, capsys, args, fragment):
    args = tuple(str(tmp_path / a) if a == "X" else a for a in args)
    assert main(list(args)) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err


def test_bad_yaml_through_the_cli_names_file_and_key(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nlayout: {type: circle_crossing}\nhumans: {count: 5, radius: -1}\n")
    assert main(["run", str(bad), "--planner", "orca", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "humans[0].radius" in err


@pytest.mark.parametrize(
    "command",
    [
        "run",
        "leaderboard",
        "planners",
        "scenarios",
        "train",
        "verify",
        "export",
        "render",
        "plot-training",
    ],
)
def test_every_command_has_help(command):
    out = _cli(command, "--help")
    assert out.returncode == 0 and "usage: crowdbench" in out.stdout


def test_planners_and_scenarios_list(capsys):
    assert main(["planners"]) == 0
    out = capsys.readouterr().out
    assert "orca" in out and "time_horizon: float = 5.0 s" in out
    assert main(["scenarios"]) == 0
    assert "high_density: circle_crossing, 20 humans" in capsys.readouterr().out
    assert main(["scenarios", "validate"]) == 0


def test_run_then_leaderboard_end_to_end(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(
            [
                "run",
                "low_density",
                "--planner",
                "orca_full",
                "--planner",
                "linear",
                "--seeds",
                "2",
                "--episodes",
                "3",
                "--workers",
                "1",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    assert main(["leaderboard", str(out), "--out", str(tmp_path / "lb")]) == 0
    text = capsys.readouterr().out
    assert "| orca_full |" in text and "| linear |" in text
    for name in ("leaderboard.md", "leaderboard.csv", "leaderboard.html", "leaderboard.json"):
        assert (tmp_path / "lb" / name).exists()
    assert "warning" not in capsys.readouterr().err  # the same suites again: nothing lost
    # a board of another suite in --out, as a fresh machine's partial remake would meet it
    board = tmp_path / "lb" / "leaderboard.json"
    board.write_text(json.dumps([*json.loads(board.read_text()), {"suite": "bottleneck"}]))
    assert main(["leaderboard", str(out), "--out", str(tmp_path / "lb"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "held boards of bottleneck, which these results do not hold" in err
    assert [b["suite"] for b in json.loads(board.read_text())] == ["low_density"]


def test_train_export_from_a_missing_state_is_a_clear_error(tmp_path, capsys):
    config = tmp_path / "tiny.yaml"
    config.write_text("name: tiny\nscenario: low_density\nnum_envs: 2\n")
    state = tmp_path / "run" / "checkpoints" / "step_5.pt"
    args = ["train", str(config), "--out", str(tmp_path / "run"), "--export-from", str(state)]
    assert main(args) == 2
    assert f"export_from: {state}: no such training state" in capsys.readouterr().err


def _run(tmp_path, name, *planners, episodes="2"):
    args = ["run", "low_density", "--seeds", "1", "--episodes", episodes, "--workers", "1"]
    for planner in planners:
        args += ["--planner", planner]
    return main([*args, "--out", str(tmp_path / name), "--no-progress"])


def test_a_run_says_which_planners_failed_and_exits_non_zero_when_one_always_did(tmp_path, capsys):
    """A planner error is recorded and the run goes on; the command then says so on stderr."""
    # a checkpoint path that names no file: the planner is never built, a bad value (2)
    assert _run(tmp_path, "a", "intention_gru:checkpoint=nothere.pt", "linear") == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        "crowdbench run: intention_gru(checkpoint=nothere.pt): 2 of 2 robot-episodes ended in "
        "planner_error; the first (seed 0, episode 0): planner "
        "intention_gru(checkpoint=nothere.pt) could not be built: FileNotFoundError: "
        "IntentionGRU: no checkpoint at nothere.pt; train one with `crowdbench train "
        "training/intention_gru_high.yaml` and copy its NAME.pt there, or pass checkpoint=PATH"
    ]
    # code that raises in every episode: the planner's fault, and the command's status 1
    assert _run(tmp_path, "b", "faulty:Raises") == 1
    assert "faulty:Raises: 2 of 2 robot-episodes ended in planner_error" in capsys.readouterr().err
    # some episodes only: a result to report, not a failed run (0), with the warning
    assert _run(tmp_path, "c", "faulty:Segfaults", episodes="6") == 0
    err = capsys.readouterr().err
    assert re.search(r"faulty:Segfaults: [1-5] of 6 robot-episodes ended in planner_error", err)
    # none: nothing said
    assert _run(tmp_path, "d", "linear") == 0
    assert capsys.readouterr().err == ""


def test_version_and_python_m_and_a_planner_module_not_found(tmp_path, capsys):
    """--version names the commit; python -m crowdbench imports a planner from the folder."""
    from crowdbench.provenance import code_version

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    code = code_version()
    assert capsys.readouterr().out == f"crowdbench {code['version']} (commit {code['commit']})\n"
    spec = write_planner_package(tmp_path, "my_pkg")
    args = ["run", "low_density", "--planner", spec, "--seeds", "1"]
    args += ["--episodes", "1", "--workers", "1", "--no-progress", "--out", "r"]
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    found = subprocess.run(
        [sys.executable, "-m", "crowdbench", *args], cwd=tmp_path, env=env, capture_output=True
    )
    assert found.returncode == 0, found.stderr
    assert (tmp_path / "r" / "results.jsonl").is_file()
    # the console script's main, from another folder: not found, and the error says why
    assert main([*args[:3], "nowhere_pkg.planner:Straight", *args[4:]]) == 2
    assert "is the folder holding nowhere_pkg on PYTHONPATH?" in capsys.readouterr().err
