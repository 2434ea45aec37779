"""The crowd's placement rule measured: the density suites as they are beside CrowdSim's rule.

The flow (docs/definitions.md section 2) draws switched goals and respawned humans clear of
the other humans and of the robot's start and goal (``flow.clear_of: ends``, the suites'
rule: the crowd is the same for every planner); CrowdSim also keeps them clear of where the
robot is (``flow.clear_of: robots``), so that no human is placed on it. This plays the
leaderboard's planners on each density suite under both rules, in this one run, and prints
their success and collision rates and composite ``F`` (means over seeds, as a board gives
them) side by side with the change, and, under the suites' rule, the share of collisions with
a human that came within a second of the flow placing that human (:mod:`crowdbench.contacts`).

    python bench/placement.py                        # 10 seeds x 500 episodes, both suites
    python bench/placement.py --seeds 1 --episodes 100 --suite high_density
    python bench/placement.py --planner intention_gru_traj:density=high   # one row, both suites

The episodes are played by the suite runner into ``--out`` (resumable); under the suites'
rule they are the leaderboard's own episodes (seeds 0-9).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from crowdbench.contacts import FRESH, collision_contacts, contact_statistics
from crowdbench.leaderboard import build_boards
from crowdbench.results import collect, in_protocol
from crowdbench.runner import parse_planner, run_suite
from crowdbench.scenario import Scenario, resolve_scenario

# the leaderboard's rows that the issue's targets read: ORCA and the learned policies
PLANNERS: dict[str, tuple[str, ...]] = {
    "high_density": (
        "orca",
        "intention_gru:density=high",
        "intention_gru_traj:density=high",
    ),
    "low_density": (
        "orca",
        "intention_gru:density=low",
        "intention_gru_traj:density=low",
        "intention_gru_traj:density=high",
    ),
}
RULES = ("ends", "robots")  # the suites' rule, then CrowdSim's


def with_rule(scenario: Scenario, clear_of: str) -> Scenario:
    """The suite with ``flow.clear_of`` set to ``clear_of``, everything else as it is."""
    return scenario.replace(flow={**dataclasses.asdict(scenario.flow), "clear_of": clear_of})


def main(argv: Sequence[str] | None = None) -> int:
    """Print the side-by-side table; exit 0."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds per row (default 10)")
    parser.add_argument("--episodes", type=int, default=500, help="episodes per seed (500)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes")
    parser.add_argument(
        "--suite", action="append", choices=sorted(PLANNERS), help="only this suite (repeatable)"
    )
    parser.add_argument(
        "--planner",
        action="append",
        choices=sorted({p for names in PLANNERS.values() for p in names}),
        help="only this row, on every suite that has it (repeatable): one played again after "
        "its checkpoint changed",
    )
    parser.add_argument(
        "--out", default="runs/placement", help="results folder (a rerun resumes; runs/placement)"
    )
    parser.add_argument("--json", help="also write the table to this JSON file")
    parser.add_argument(
        "--allow-mixed",
        action="store_true",
        help="accept records of several code versions or scenario definitions in --out (rows "
        "kept from an earlier run beside one played again after its planner changed; as "
        "`crowdbench leaderboard --allow-mixed`)",
    )
    args = parser.parse_args(argv)
    if args.seeds < 1 or args.episodes < 1:
        parser.error("--seeds and --episodes must be at least 1")
    print(
        f"{args.seeds} seeds x {args.episodes} episodes a row; success and collision in % "
        f"(means over seeds), F the mean of each seed's; 'placed': of the collisions with a "
        f"human under the suites' rule, the share within {FRESH} steps of the human's placement; "
        f"'onto': the share placed onto the robot, overlapping it (unavoidable)"
    )
    print(
        f"{'suite':<13} {'planner':<34} {'ends: succ':>10} {'coll':>5} {'F':>6}   "
        f"{'robots: succ':>12} {'coll':>5} {'F':>6}   {'d coll':>6} {'d F':>6} {'placed':>6} "
        f"{'onto':>5}"
    )
    table = []
    for suite in args.suite or list(PLANNERS):
        planners = [p for p in PLANNERS[suite] if not args.planner or p in args.planner]
        if not planners:
            continue
        t0 = time.perf_counter()
        base = resolve_scenario(suite)
        rows: dict[str, dict[str, dict[str, float]]] = {}
        placed: dict[str, float] = {}
        onto: dict[str, float] = {}
        for rule in RULES:
            out = Path(args.out) / f"{suite}_{rule}"
            path = run_suite(
                with_rule(base, rule), planners, out, seeds=args.seeds,
                episodes=args.episodes, workers=args.workers, progress=True,
            )  # fmt: skip
            first = base.protocol.first_seed
            records, manifest = collect([path])
            mine = list(filter(in_protocol(first, args.seeds, args.episodes), records))
            (board,) = build_boards(mine, manifest, allow_mixed=args.allow_mixed)
            for row in board.rows:
                rows.setdefault(row.planner, {})[rule] = {
                    "success": 100 * row.mean("M_sr"),
                    "collision": 100 * row.mean("M_cr"),
                    "F": row.mean("F"),
                }
            if rule == "ends":
                for planner in planners:
                    label = parse_planner(planner).label
                    keep = in_protocol(first, args.seeds, args.episodes, label)
                    contacts, _ = collision_contacts([path], keep=keep)
                    stats = contact_statistics(contacts)
                    placed[label], onto[label] = 100 * stats["placed"], 100 * stats["on_robot"]
        for planner in planners:
            label = parse_planner(planner).label
            ends, robots = rows[label]["ends"], rows[label]["robots"]
            print(
                f"{suite:<13} {label:<34} {ends['success']:10.1f} {ends['collision']:5.1f} "
                f"{ends['F']:6.3f}   {robots['success']:12.1f} {robots['collision']:5.1f} "
                f"{robots['F']:6.3f}   {robots['collision'] - ends['collision']:+6.1f} "
                f"{robots['F'] - ends['F']:+6.3f} {placed[label]:6.1f} {onto[label]:5.1f}",
                flush=True,
            )
            table.append(
                {"suite": suite, "planner": label, "ends": ends, "robots": robots,
                 "placed_share": placed[label], "on_robot_share": onto[label]}
            )  # fmt: skip
        print(f"{suite}: {time.perf_counter() - t0:.0f} s", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(table, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
