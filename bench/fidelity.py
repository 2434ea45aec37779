"""Fidelity to CrowdSim: crowdbench's ORCA robot beside CrowdSim's own figures.

CrowdSim is the simulator of CrowdNav and CrowdNav++ on which the field's tables were made.
This plays the ``orca`` planner (CrowdSim's ORCA robot, docs/definitions.md section 7) on the
``low_density`` and ``high_density`` suites, with their random robot start and goal and with
the fixed (0, -4) -> (0, 4) one, and prints its success, collision and timeout rates beside
CrowdSim's, with the difference and its 95 % interval.

    python bench/fidelity.py                      # 10 seeds x 500 episodes, four rows
    python bench/fidelity.py --seeds 1 --episodes 100 --workers 2
    python bench/fidelity.py --contacts           # and how the collisions came about

``--contacts`` plays every collision with a human again with the whole crowd
(:mod:`crowdbench.contacts`) and prints, under each row, how those collisions came about: how
many came within a second of the flow placing the human (docs/definitions.md section 2: the
suites keep a placement clear of the robot's start and goal, CrowdSim also of where the robot
is), and of the others who closed the gap and from where.

The episodes are played by the suite runner into ``--out`` (resumable); episode ``k`` of seed
``s`` is the suite's, so the random-start rows are the leaderboard's ``orca`` rows.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

from crowdbench.contacts import collision_contacts, contact_statistics, describe
from crowdbench.results import in_protocol
from crowdbench.runner import parse_planner, read_results, run_suite
from crowdbench.scenario import Scenario, resolve_scenario

# CrowdSim's figures, measured on CrowdNav++'s own code (Shuijing725/CrowdNav_Prediction_AttnGraph,
# its CrowdSimVarNum env with RVO2 built from source): ORCA robot, invisible robot,
# holonomic, dt 0.25 s, 500 episodes a row, humans' ORCA as CrowdSim configures it. Source:
# docs/definitions.md section 7 (and the project issue that measured them). Percent.
CROWDSIM: dict[tuple[str, str], dict[str, float]] = {
    ("low_density", "random"): {"success": 96.2, "collision": 3.8},
    ("high_density", "random"): {"success": 77.8, "collision": 20.2},
    ("low_density", "fixed"): {"success": 92.4, "collision": 7.6},
    ("high_density", "fixed"): {"success": 63.0, "collision": 34.4},
}
CROWDSIM_EPISODES = 500  # episodes behind each CrowdSim figure
FIXED_START = (0.0, -4.0)  # m
FIXED_GOAL = (0.0, 4.0)  # m
Z95 = 1.959964  # two-sided 95 % normal quantile


def with_start(scenario: Scenario, start: str) -> Scenario:
    """The suite with its own (random) robot ends, or with the fixed (0, -4) -> (0, 4) ones."""
    if start == "random":
        return scenario
    robots = [
        {**dataclasses.asdict(r), "random_ends": None, "start": FIXED_START, "goal": FIXED_GOAL}
        for r in scenario.robots
    ]
    return scenario.replace(robots=robots)


def measure(
    scenario: Scenario,
    seeds: int,
    episodes: int,
    out: Path,
    workers: int | None = None,
    planner: str = "orca",
    progress: bool = False,
) -> dict[int, Counter[str]]:
    """Outcome counts per seed of ``planner`` on ``seeds`` x ``episodes`` of ``scenario``.

    The episodes are played by the suite runner, as ``crowdbench run`` plays them (so these
    are the leaderboard's rows), into ``out/results.jsonl``: a rerun resumes, and reads what
    is already there. ``planner`` is a name with optional parameters, as ``--planner`` takes it.
    """
    path = run_suite(
        scenario, [planner], out, seeds=seeds, episodes=episodes, workers=workers, progress=progress
    )
    first = scenario.protocol.first_seed
    counts: dict[int, Counter[str]] = {s: Counter() for s in range(first, first + seeds)}
    keep = in_protocol(first, seeds, episodes, parse_planner(planner).label)
    for record in read_results(path):
        if keep(record):
            counts[record["seed"]][record["outcome"]] += 1
    return counts


def rates(counts: dict[int, Counter[str]]) -> dict[str, float]:
    """Pooled rates (%) of success, collision and timeout over every seed's episodes."""
    total = Counter[str]()
    for c in counts.values():
        total.update(c)
    n = sum(total.values())
    return {o: 100.0 * total[o] / n for o in ("success", "collision", "timeout")}


def difference(ours: float, n_ours: int, ref: float, n_ref: int) -> tuple[float, float]:
    """``ours - ref`` (points) and the half-width of its 95 % interval (two binomials)."""
    p, q = ours / 100.0, ref / 100.0
    se = math.sqrt(p * (1 - p) / n_ours + q * (1 - q) / n_ref)
    return ours - ref, 100.0 * Z95 * se


def main(argv: Sequence[str] | None = None) -> int:
    """Print the fidelity table; exit 0."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds per row (default 10)")
    parser.add_argument("--episodes", type=int, default=500, help="episodes per seed (500)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes")
    parser.add_argument(
        "--collision-check",
        choices=("swept", "step_end"),
        default="swept",
        help="swept: crowdbench's rule (default); step_end: CrowdSim's, to measure the departure",
    )
    parser.add_argument(
        "--out", default="runs/fidelity", help="results folder (a rerun resumes; runs/fidelity)"
    )
    parser.add_argument(
        "--contacts",
        action="store_true",
        help="also replay each collision with a human and say how it came about",
    )
    parser.add_argument("--json", help="also write the table to this JSON file")
    args = parser.parse_args(argv)
    rows = []
    print(
        f"ORCA robot, {args.seeds} seeds x {args.episodes} episodes a row, beside CrowdSim "
        f"({CROWDSIM_EPISODES} episodes a row); rates in %, difference in points (95 % interval); "
        f"collisions checked {args.collision_check.replace('_', ' at ')}"
    )
    header = (
        f"{'suite':<13} {'start':<7} {'success':>8} {'CrowdSim':>8} {'diff':>14} "
        f"{'collision':>9} {'CrowdSim':>8} {'diff':>14} {'timeout':>7} {'s':>5}"
    )
    print(header)
    for (suite, start), ref in CROWDSIM.items():
        t0 = time.perf_counter()
        scenario = with_start(resolve_scenario(suite), start)
        if args.collision_check != scenario.world.collision_check:
            world = {**dataclasses.asdict(scenario.world), "collision_check": args.collision_check}
            scenario = scenario.replace(world=world)
        out = Path(args.out) / f"{suite}_{start}_{args.collision_check}"
        counts = measure(scenario, args.seeds, args.episodes, out, args.workers, progress=True)
        ours = rates(counts)
        n = args.seeds * args.episodes
        d_s, ci_s = difference(ours["success"], n, ref["success"], CROWDSIM_EPISODES)
        d_c, ci_c = difference(ours["collision"], n, ref["collision"], CROWDSIM_EPISODES)
        wall = time.perf_counter() - t0
        print(
            f"{suite:<13} {start:<7} {ours['success']:8.1f} {ref['success']:8.1f} "
            f"{d_s:+6.1f} +-{ci_s:4.1f}  {ours['collision']:9.1f} {ref['collision']:8.1f} "
            f"{d_c:+6.1f} +-{ci_c:4.1f}  {ours['timeout']:7.1f} {wall:5.0f}",
            flush=True,
        )
        row = {"suite": suite, "start": start, "episodes": n, "ours": ours, "crowdsim": ref}
        if args.contacts:
            first = scenario.protocol.first_seed
            keep = in_protocol(first, args.seeds, args.episodes, parse_planner("orca").label)
            contacts, differed = collision_contacts([out], keep=keep)
            stats = contact_statistics(contacts)
            left = f"; {differed} replays did not follow their record" if differed else ""
            print(f"  {describe(stats)}{left}", flush=True)
            row["contacts"] = stats
        rows.append(row)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
