"""Faulty planners, dying workers: the suite goes on and no episode is lost."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import faulty
import pytest

from crowdbench.runner import read_results, run_suite
from crowdbench.scenario import resolve_scenario
from crowdbench.sim import CrowdSim

SUITE = resolve_scenario("low_density").replace(world={"time_limit": 6.0})
TESTS = Path(__file__).parent


@pytest.mark.parametrize(
    "planner, reason",
    [
        ("faulty:Raises", "raised RuntimeError: boom"),
        ("faulty:ReturnsNaN", "non-finite"),
        ("faulty:WrongShape", "returned shape (2, 2), expected (1, 2)"),
        ("faulty:Hangs", "longer than 0.5 s"),
    ],
)
def test_a_faulty_planner_is_recorded_and_the_run_goes_on(tmp_path, planner, reason):
    path = run_suite(
        SUITE,
        [planner, "linear"],
        tmp_path,
        seeds=1,
        episodes=2,
        workers=1,
        progress=False,
        planner_timeout=0.5,
    )
    recs = read_results(path)
    bad = [r for r in recs if r["planner"] == planner]
    good = [r for r in recs if r["planner"] == "linear"]
    assert len(bad) == 2 and len(good) == 2
    assert all(r["outcome"] == "planner_error" and reason in r["reason"] for r in bad)
    assert all(r["outcome"] != "planner_error" for r in good)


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
