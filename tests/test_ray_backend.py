"""Ray backend: the local pool's records, resume and fault tolerance on a real local cluster.

The cluster is ``ray start --head`` with two CPUs (two worker processes), started once for the
module and stopped at its end; the test checks that none of its processes is left. Every Ray
driver runs in a subprocess (the CLI, or a short script), so that this process, which forks
the local pool's workers in other tests, never initialises Ray.
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import faulty
import pytest

from crowdbench.cli import main
from crowdbench.config import ConfigError
from crowdbench.runner import read_results, run_suite
from crowdbench.scenario import resolve_scenario
from crowdbench.sim import CrowdSim

TESTS = Path(__file__).parent
ENV = dict(os.environ, PYTHONPATH=str(TESTS))  # the faulty planners, for driver and workers
SUITE = resolve_scenario("low_density").replace(world={"time_limit": 12.0})
needs_ray = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None,
    reason="ray is not installed (pip install 'crowdbench[ray]')",
)

DRIVER = """
import json, sys
from crowdbench.runner import run_suite
from crowdbench.scenario import resolve_scenario
a = json.loads(sys.argv[1])
spec = resolve_scenario("low_density").replace(world={"time_limit": a.pop("time_limit")})
run_suite(spec, a.pop("planners"), a.pop("out"), progress=False, backend="ray", **a)
"""


def _ray_run(cluster, out: Path, planners: list[str], time_limit: float, **kw) -> Path:
    args = dict(kw, planners=planners, out=str(out), address=cluster.address)
    proc = subprocess.run(
        [sys.executable, "-c", DRIVER, json.dumps(dict(args, time_limit=time_limit))],
        env=dict(ENV, **cluster.env),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out / "results.jsonl"


@pytest.fixture(scope="module")
def cluster():
    from crowdbench.ray_backend import local_cluster

    with local_cluster(num_cpus=2, env={"PYTHONPATH": str(TESTS)}) as c:
        yield c
    left = c.processes()
    assert not left, f"Ray processes left running: {left}"


def test_without_ray_the_backend_is_a_one_line_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` fails as if not installed
    monkeypatch.delitem(sys.modules, "crowdbench.ray_backend", raising=False)
    with pytest.raises(
        ConfigError, match=r"^install the ray extra: pip install 'crowdbench\[ray\]'$"
    ):
        run_suite(SUITE, ["linear"], tmp_path, seeds=1, episodes=1, backend="ray", progress=False)
    assert not (tmp_path / "results.jsonl").exists()


def test_address_needs_the_ray_backend(capsys):
    assert (
        main(["run", "low_density", "--planner", "linear", "--address", "x:1", "--out", "X"]) == 2
    )
    assert "--address needs --backend ray" in capsys.readouterr().err


@needs_ray
def test_an_address_nobody_listens_on_is_a_one_line_error(tmp_path, capsys):
    from crowdbench.ray_backend import free_port

    address = f"127.0.0.1:{free_port()}"
    args = ["run", "low_density", "--planner", "linear", "--episodes", "1", "--out", str(tmp_path)]
    assert main([*args, "--backend", "ray", "--address", address, "--no-progress"]) == 2
    assert f"cannot reach the Ray cluster at {address}" in capsys.readouterr().err


@needs_ray
def test_ray_gives_the_local_pools_records_and_resumes_its_file(tmp_path, cluster):
    local = run_suite(
        SUITE, ["orca", "sfm"], tmp_path / "a", seeds=2, episodes=4, workers=2, progress=False
    )
    # half the episodes with the local pool, then the run resumed on Ray in the same file
    run_suite(
        SUITE, ["orca", "sfm"], tmp_path / "b", seeds=2, episodes=2, workers=1, progress=False
    )
    mixed = _ray_run(cluster, tmp_path / "b", ["orca", "sfm"], 12.0, seeds=2, episodes=4)

    def key(r):
        return (r["planner"], r["seed"], r["episode"], r["robot"])

    ra, rb = read_results(local), read_results(mixed)
    assert len(ra) == len(rb) == 16
    assert len({key(r) for r in rb}) == 16  # nothing twice
    assert {key(r): r for r in ra} == {key(r): r for r in rb}  # every field, bit for bit


@needs_ray
def test_timeouts_and_dying_workers_on_ray_are_recorded_as_in_the_local_pool(tmp_path, cluster):
    path = _ray_run(
        cluster,
        tmp_path,
        ["faulty:Hangs", "faulty:Segfaults"],
        6.0,
        seeds=1,
        episodes=8,
        planner_timeout=0.5,
    )
    recs = read_results(path)
    hangs = {r["episode"]: r for r in recs if r["planner"] == "faulty:Hangs"}
    segv = {r["episode"]: r for r in recs if r["planner"] == "faulty:Segfaults"}
    assert len(recs) == 16 and sorted(hangs) == sorted(segv) == list(range(8))
    # the SIGALRM deadline works in Ray workers: tasks run on their main thread
    assert all(
        r["outcome"] == "planner_error" and "longer than 0.5 s" in r["reason"]
        for r in hangs.values()
    )
    sim = CrowdSim(SUITE.replace(world={"time_limit": 6.0}), robot_planner=faulty.Slow())
    expected = set()
    for k in range(8):
        sim.reset(0, k)
        if faulty.segfaults_on(sim.group_observation(sim.observations(), sim.groups[0])):
            expected.add(k)
    assert 0 < len(expected) < 8
    failed = {k for k, r in segv.items() if r["outcome"] == "planner_error"}
    assert failed == expected  # retried once, then recorded; the other episodes are played
    assert all("worker process died 2 times" in segv[k]["reason"] for k in failed)


@needs_ray
def test_killing_a_ray_worker_mid_run_loses_nothing(tmp_path, cluster):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "crowdbench.cli", "run", "low_density"]
    cmd += ["--planner", "faulty:Slow", "--seeds", "1", "--episodes", "12", "--out", str(out)]
    cmd += ["--backend", "ray", "--address", cluster.address, "--no-progress"]
    proc = subprocess.Popen(cmd, env=dict(ENV, **cluster.env), stderr=subprocess.PIPE, text=True)
    results = out / "results.jsonl"
    deadline = time.time() + 60
    busy: list[int] = []
    while time.time() < deadline and not busy:
        if results.exists() and results.read_bytes().count(b"\n") >= 2:
            busy = [p for p, cmd in cluster.processes().items() if cmd.startswith("ray::_play")]
        time.sleep(0.02)
    assert busy, "no Ray worker found playing episodes"
    os.kill(busy[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err[-3000:]
    recs = read_results(results)
    assert sorted(r["episode"] for r in recs) == list(range(12))  # nothing lost, nothing twice
    assert all(r["outcome"] != "planner_error" for r in recs)
    assert busy[0] not in cluster.processes()
