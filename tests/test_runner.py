"""Suite runner: determinism across workers, resume after a kill, torn lines, records."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from crowdbench.runner import ResultsError, parse_planner, read_results, run_suite
from crowdbench.scenario import resolve_scenario

SUITE = resolve_scenario("low_density").replace(world={"time_limit": 12.0})


def _by_key(path: Path) -> dict:
    return {
        (r["planner"], r["seed"], r["episode"]): (
            r["outcome"],
            r["time"],
            r["positions"],
            r["distances"],
        )
        for r in read_results(path)
    }


def test_one_and_two_workers_give_identical_results(tmp_path):
    a = run_suite(
        SUITE, ["orca", "sfm"], tmp_path / "a", seeds=2, episodes=4, workers=1, progress=False
    )
    b = run_suite(
        SUITE, ["orca", "sfm"], tmp_path / "b", seeds=2, episodes=4, workers=2, progress=False
    )
    ra, rb = _by_key(a), _by_key(b)
    assert len(ra) == 16 and ra == rb


def test_records_hold_what_the_metrics_and_reproducibility_need(tmp_path):
    path = run_suite(SUITE, ["orca"], tmp_path, seeds=1, episodes=2, workers=1, progress=False)
    rec = read_results(path)[0]
    for key in (
        "suite",
        "scenario_hash",
        "planner",
        "planner_params",
        "seed",
        "episode",
        "outcome",
        "time",
        "positions",
        "distances",
        "code",
        "optimal_time",
    ):
        assert key in rec
    assert rec["planner_params"]["time_horizon"] == 5.0
    assert len(rec["positions"]) == len(rec["distances"]) + 1
    episode = SUITE.episode(rec["seed"], rec["episode"])  # the robot's start is drawn
    assert rec["positions"][0] == np.round(episode.positions[0], 5).tolist()
    assert rec["optimal_time"] == episode.optimal_time(0) >= 8.0  # ends at least 8 m apart
    assert rec["code"]["version"]


def test_rerun_skips_what_is_done(tmp_path):
    run_suite(SUITE, ["linear"], tmp_path, seeds=1, episodes=3, workers=1, progress=False)
    path = run_suite(SUITE, ["linear"], tmp_path, seeds=1, episodes=5, workers=1, progress=False)
    keys = [(r["seed"], r["episode"]) for r in read_results(path)]
    assert sorted(keys) == [(0, k) for k in range(5)]


def test_torn_last_line_is_reported_skipped_and_repaired(tmp_path):
    path = run_suite(SUITE, ["linear"], tmp_path, seeds=1, episodes=3, workers=1, progress=False)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) - 40])  # the last line loses its end, as in a crash
    warnings = []
    assert len(read_results(path, warn=warnings.append)) == 2
    assert "torn last line" in warnings[0]
    run_suite(SUITE, ["linear"], tmp_path, seeds=1, episodes=3, workers=1, progress=False)
    assert sorted(r["episode"] for r in read_results(path)) == [0, 1, 2]


def test_a_bad_line_in_the_middle_is_an_error(tmp_path):
    path = tmp_path / "results.jsonl"
    run_suite(SUITE, ["linear"], tmp_path, seeds=1, episodes=2, workers=1, progress=False)
    good = path.read_text().splitlines()
    path.write_text(f"{good[0]}\nnot json\n{good[1]}\n")
    with pytest.raises(ResultsError, match="line 2"):
        read_results(path)


def test_killed_run_resumes_with_no_episode_lost_or_counted_twice(tmp_path):
    out = tmp_path / "run"
    cmd = [
        sys.executable,
        "-m",
        "crowdbench.cli",
        "run",
        "low_density",
        "--planner",
        "orca",
        "--seeds",
        "2",
        "--episodes",
        "30",
        "--workers",
        "2",
        "--out",
        str(out),
        "--no-progress",
    ]
    proc = subprocess.Popen(cmd, start_new_session=True)
    results = out / "results.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline:
        if results.exists() and results.read_bytes().count(b"\n") >= 5:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the parent and its workers, mid-run
    proc.wait()
    partial = len(read_results(results))
    assert 5 <= partial < 60
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    keys = [(r["seed"], r["episode"]) for r in read_results(results)]
    assert len(keys) == len(set(keys)) == 60
    reference = run_suite(
        resolve_scenario("low_density"),
        ["orca"],
        tmp_path / "ref",
        seeds=2,
        episodes=30,
        workers=2,
        progress=False,
    )
    assert _by_key(results) == _by_key(reference)


def test_parse_planner_strings():
    assert parse_planner("orca").params == {}
    c = parse_planner("orca:time_horizon=2.0,max_neighbors=5")
    assert c.name == "orca" and c.params == {"time_horizon": 2.0, "max_neighbors": 5}
    assert c.label == "orca(max_neighbors=5,time_horizon=2.0)"
    assert parse_planner("crowdbench_planners.orca:ORCA").name == "crowdbench_planners.orca:ORCA"
    assert parse_planner("orca:time_horizon").name == "orca:time_horizon"  # a class path
    with pytest.raises(ValueError, match="expected key=value"):
        parse_planner("orca:=3")
    with pytest.raises(ValueError, match="time_horizon is given twice"):
        parse_planner("orca:time_horizon=2,time_horizon=3")


def test_the_same_results_file_cannot_be_written_twice_at_once(tmp_path):
    import fcntl

    path = tmp_path / "results.jsonl"
    fd = os.open(path, os.O_WRONLY | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        with pytest.raises(ResultsError, match="another run"):
            run_suite(SUITE, ["linear"], tmp_path, seeds=1, episodes=1, workers=1, progress=False)
    finally:
        os.close(fd)


def test_suite_sweeps_expand_to_one_planner_per_setting():
    from crowdbench.runner import suite_planners

    spec = resolve_scenario("orca_sweep")
    labels = [c.label for c in suite_planners(spec)]
    assert labels == [
        "orca_full(time_horizon=2.0)",
        "orca_full(time_horizon=5.0)",
        "orca_full(time_horizon=10.0)",
    ]
    # the list of planners is not part of the scene: same hash as without it
    assert spec.digest() == spec.replace(planners=[]).digest()


@pytest.mark.parametrize(
    "edit, fragment",
    [
        ({"seed": "zero"}, "'seed' is str, expected int"),
        ({"positions": None}, "'positions' is NoneType, expected list"),
        ({"episode": True}, "'episode' is bool, expected int"),
    ],
)
def test_hand_edited_records_are_one_line_errors(tmp_path, capsys, edit, fragment):
    from crowdbench.cli import main

    path = run_suite(SUITE, ["linear"], tmp_path, seeds=1, episodes=2, workers=1, progress=False)
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], json.dumps({**json.loads(lines[1]), **edit})]) + "\n")
    lb = str(tmp_path / "lb")
    for argv in (["verify", str(tmp_path)], ["leaderboard", str(tmp_path), "--out", lb]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert "line 2: malformed episode record" in err and fragment in err, err
        assert len(err.splitlines()) == 1


def test_the_bar_says_the_first_episodes_may_compile_until_one_is_in(tmp_path, capsys):
    from crowdbench.runner import COMPILING

    spec = resolve_scenario("low_density")
    run_suite(spec, ["linear"], tmp_path / "r", seeds=1, episodes=2, workers=1, progress=True)
    frames = capsys.readouterr().err.split("\r")
    assert any(COMPILING in f for f in frames)
    assert COMPILING not in frames[-1]  # the last frame, every episode in, drops it
    # a run with nothing left to play says nothing of compiling
    run_suite(spec, ["linear"], tmp_path / "r", seeds=1, episodes=2, workers=1, progress=True)
    assert COMPILING not in capsys.readouterr().err
