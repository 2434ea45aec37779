"""Faulty planners, dying workers: the suite goes on and no episode is lost."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import faulty
import pytest

from crowdbench.episodes import MAX_REASON, PlannerTimeout, deadline
from crowdbench.runner import read_results, run_suite
from crowdbench.scenario import resolve_scenario
from crowdbench.sim import CrowdSim

SUITE = resolve_scenario("low_density").replace(world={"time_limit": 6.0})
TESTS = Path(__file__).parent


HOSTILE = [
    ("faulty:Raises", "raised RuntimeError: boom"),
    ("faulty:ReturnsNaN", "non-finite"),
    ("faulty:WrongShape", "returned shape (2, 2), expected (1, 2)"),
    ("faulty:Hangs", "longer than 0.5 s"),
    ("faulty:Exits", "raised SystemExit: 3"),
    ("faulty:HardExits", "worker process died 2 times playing this episode (last: exit code 0)"),
    ("faulty:RaisesBase", "raised BaseException: not an Exception"),
    ("faulty:Interrupts", "raised KeyboardInterrupt"),
    ("faulty:ReturnsStrings", "raised ValueError"),
    ("faulty:ReturnsRagged", "raised ValueError"),
    ("faulty:ReturnsBadArray", "raised RuntimeError: no array here"),
    ("faulty:RaisesInReset", "raised ValueError: reset failed"),
    ("faulty:RaisesInInit", "could not be built: RuntimeError: cannot start"),
    ("faulty:NoSuperInit", "NoSuperInit.__init__ does not call super().__init__(**params)"),
    ("faulty:RaisesUnprintable", "raised RuntimeError: cannot print myself"),
    ("faulty:RaisesHuge", "raised RuntimeError: xxxx"),
    ("faulty:CatchesTimeout", "longer than 0.5 s"),
    ("faulty:BlocksSignals", "longer than 0.5 s"),
    ("faulty:HangsInInit", "longer than 0.5 s"),
]


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("planner, reason", HOSTILE)
def test_a_faulty_planner_is_recorded_and_the_run_goes_on(tmp_path, planner, reason, workers):
    t0 = time.monotonic()
    path = run_suite(
        SUITE,
        [planner, "linear"],
        tmp_path,
        seeds=1,
        episodes=2,
        workers=workers,
        progress=False,
        planner_timeout=0.5,
    )
    assert time.monotonic() - t0 < 15  # two timeouts of 0.5 s and the rest at most
    recs = read_results(path)
    bad = [r for r in recs if r["planner"] == planner]
    good = [r for r in recs if r["planner"] == "linear"]
    assert len(bad) == 2 and len(good) == 2
    assert all(r["outcome"] == "planner_error" and reason in r["reason"] for r in bad), bad
    assert all(len(r["reason"]) <= MAX_REASON for r in bad)
    assert all(r["outcome"] != "planner_error" for r in good)


def test_a_velocity_that_overflows_is_clipped_not_zeroed():
    sim = CrowdSim(SUITE, robot_planner=faulty.HugeVelocity())
    sim.reset(0, 0)
    sim.step(sim.planned(sim.observations()))
    assert sim.velocities[0, 0] == pytest.approx(SUITE.robots[0].v_max, rel=1e-3)


def test_an_episode_that_kills_its_worker_is_retried_then_recorded_as_failed(tmp_path):
    path = run_suite(
        SUITE, ["faulty:Segfaults"], tmp_path, seeds=1, episodes=8, workers=2, progress=False
    )
    recs = {r["episode"]: r for r in read_results(path)}
    assert sorted(recs) == list(range(8))
    sim = CrowdSim(SUITE, robot_planner=faulty.Slow())  # senses as Segfaults does
    expected = set()
    for k in range(8):
        sim.reset(0, k)
        obs = sim.group_observation(sim.observations(), sim.groups[0])
        if faulty.segfaults_on(obs):
            expected.add(k)
    assert 0 < len(expected) < 8
    failed = {k for k, r in recs.items() if r["outcome"] == "planner_error"}
    assert failed == expected
    assert all("worker process died 2 times" in recs[k]["reason"] for k in failed)


def _children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(p) for p in out.stdout.split()]


def test_killing_a_worker_mid_run_loses_nothing(tmp_path):
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(TESTS))
    cmd = [
        sys.executable,
        "-m",
        "crowdbench.cli",
        "run",
        "low_density",
        "--planner",
        "faulty:Slow",
        "--seeds",
        "1",
        "--episodes",
        "12",
        "--workers",
        "2",
        "--out",
        str(out),
        "--no-progress",
    ]
    proc = subprocess.Popen(cmd, env=env)
    results = out / "results.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (
        results.exists() and results.read_bytes().count(b"\n") >= 2
    ):
        time.sleep(0.05)
    workers = [p for p in _children(proc.pid)]
    assert workers, "no worker processes found"
    os.kill(workers[-1], signal.SIGKILL)
    assert proc.wait(timeout=300) == 0
    recs = read_results(results)
    keys = sorted(r["episode"] for r in recs)
    assert keys == list(range(12))  # nothing lost, nothing twice
    assert all(r["outcome"] != "planner_error" for r in recs)


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_workers_die_with_their_parent_and_free_the_results_lock(tmp_path, how):
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(TESTS))
    cmd = [sys.executable, "-m", "crowdbench.cli", "run", "low_density", "--planner"]
    cmd += ["faulty:Slow", "--seeds", "1", "--episodes", "4", "--workers", "2"]
    cmd += ["--out", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, env=env)
    results = out / "results.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (results.exists() and results.read_bytes().count(b"\n")):
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert len(workers) == 2
    proc.send_signal(how)
    proc.wait(timeout=30)
    deadline = time.time() + 5
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.05)
    assert not any(_alive(w) for w in workers)
    suite = resolve_scenario("low_density")  # the suite the command ran: a resume
    path = run_suite(suite, ["faulty:Slow"], out, seeds=1, episodes=4, workers=2, progress=False)
    assert sorted(r["episode"] for r in read_results(path)) == list(range(4))


def test_episodes_whose_worker_dies_keep_the_planner_s_training(tmp_path):
    from crowdbench import leaderboard
    from crowdbench.results import collect

    path = run_suite(
        SUITE, ["faulty:Learned"], tmp_path, seeds=1, episodes=6, workers=2, progress=False
    )
    recs = read_results(path)
    lost = [r for r in recs if r["outcome"] == "planner_error"]
    assert lost and len(lost) < len(recs)
    assert {(r["training"], r["training_run"]["steps"]) for r in recs} == {("low_density", 1000)}
    assert {json.dumps(r["planner_params"]) for r in recs} == {"{}"}
    records, manifest = collect([tmp_path])
    (board,) = leaderboard.build_boards(records, manifest)
    assert len(board.rows) == 1  # one row, not a crash-only row beside it


def test_a_timeout_of_a_nanosecond_records_every_episode(tmp_path):
    path = run_suite(
        SUITE, ["linear"], tmp_path, seeds=1, episodes=2, workers=1, progress=False,
        planner_timeout=1e-9,
    )  # fmt: skip
    recs = read_results(path)
    assert len(recs) == 2
    assert all("longer than 1e-09 s" in r["reason"] for r in recs)


@pytest.mark.parametrize("workers", [1, 2])
def test_numba_compiling_in_a_call_does_not_count_against_its_timeout(tmp_path, workers):
    """A kernel's first call compiles it (long on a busy machine): not the planner's time."""
    path = run_suite(
        SUITE,
        ["faulty:CompilesSlowly"],
        tmp_path,
        seeds=1,
        episodes=2,
        workers=workers,
        progress=False,
        planner_timeout=0.5,
    )
    recs = read_results(path)
    assert len(recs) == 2 and all(r["outcome"] != "planner_error" for r in recs), recs


def test_a_ray_tasks_deadline_does_not_count_numba_compiling_either():
    """The Ray backend's in-process limit stops its alarm while numba compiles, then sets it
    again for the time that was left: the compile passes, a slow call after it still ends."""
    import numba.core.event

    began = time.monotonic()
    with pytest.raises(PlannerTimeout, match="longer than 0.5 s"), deadline(0.5):
        with numba.core.event.trigger_event("numba:compile", data={"dispatcher": None}):
            time.sleep(1.0)
        time.sleep(0.3)  # within what the alarm had left: not yet past it
        compiled_and_worked = time.monotonic() - began
        time.sleep(5.0)
    assert compiled_and_worked > 1.2
    assert time.monotonic() - began < 3.0  # the alarm rang 0.5 s of planner time in
