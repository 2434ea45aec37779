"""Soak test: mixed planners with injected faults, for a given wall time.

Runs rounds of the suite runner on the low-density suite with healthy planners (orca_full,
sfm, linear) mixed with faulty ones (raising, NaN, hanging, segfaulting workers), each round
on new seeds, until ``--minutes`` have passed; then reads every results file back and prints
episodes completed, faults injected, faults survived and episodes lost (must be 0).
Usage: ``python bench/soak.py [--minutes 2] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import tempfile
import time
from pathlib import Path
from types import ModuleType

from crowdbench.runner import read_results, run_suite
from crowdbench.scenario import resolve_scenario
from crowdbench.sim import CrowdSim

# the faulty planners are a test fixture, not a package: tests/faulty.py is loaded under its
# module name, so that "faulty:Raises" resolves here and in the (forked) episode workers
FAULTY_FILE = Path(__file__).resolve().parents[1] / "tests" / "faulty.py"


def _load_faulty() -> ModuleType:
    spec = importlib.util.spec_from_file_location("faulty", FAULTY_FILE)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot load the faulty planners from {FAULTY_FILE}")
    module = importlib.util.module_from_spec(spec)
    sys.modules["faulty"] = module
    spec.loader.exec_module(module)
    return module


faulty = _load_faulty()

HEALTHY = ["orca_full", "sfm", "linear"]
FAULTY = ["faulty:Raises", "faulty:ReturnsNaN", "faulty:Hangs", "faulty:Segfaults"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=2.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--episodes", type=int, default=10, help="episodes per seed and round")
    args = parser.parse_args()
    spec = resolve_scenario("low_density").replace(world={"time_limit": 15.0})
    probe = CrowdSim(spec, robot_planner=faulty.Slow())
    expected = lost = completed = injected = survived = 0
    seed = 0
    start = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        while time.time() - start < args.minutes * 60:
            out = Path(tmp) / f"round{seed}"
            run_suite(
                spec,
                HEALTHY + FAULTY,
                out,
                seeds=1,
                first_seed=seed,
                episodes=args.episodes,
                workers=args.workers,
                progress=False,
                planner_timeout=0.2,
            )
            recs = read_results(out / "results.jsonl")
            keys = {(r["planner"], r["episode"]) for r in recs}
            want = {(p, k) for p in HEALTHY + FAULTY for k in range(args.episodes)}
            expected += len(want)
            lost += len(want - keys) + (len(recs) - len(keys))
            completed += len(keys & want)
            for r in recs:
                if r["planner"] in ("faulty:Raises", "faulty:ReturnsNaN", "faulty:Hangs"):
                    injected += 1
                    survived += r["outcome"] == "planner_error"
            for k in range(args.episodes):
                probe.reset(seed, k)
                obs = probe.group_observation(probe.observations(), probe.groups[0])
                if faulty.segfaults_on(obs):
                    injected += 1
                    rec = [
                        r for r in recs if r["planner"] == "faulty:Segfaults" and r["episode"] == k
                    ]
                    survived += bool(rec) and rec[0]["outcome"] == "planner_error"
            seed += 1
    wall = time.time() - start
    print(f"rounds: {seed}  wall: {wall:.0f} s  workers: {args.workers}")
    print(f"episodes expected: {expected}  completed: {completed}")
    print(f"faults injected: {injected}  survived: {survived}")
    print(f"episodes lost: {lost}")
    if lost or survived != injected:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
