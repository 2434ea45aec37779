"""``crowdbench collisions``: how each planner's collisions with humans came about.

Each collision with a human in the results is played again with the whole crowd
(:mod:`crowdbench.contacts`), and for each suite and planner one line says how many came
within a second of the crowd's flow placing the human on the robot's way, and of the others,
who closed the gap (the robot or the human), how fast the robot went, and whether the human
was ahead of the robot or behind it.
"""

from __future__ import annotations

import argparse
from typing import Any

from crowdbench.cli_args import ALLOW_IMPORT_HELP


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench collisions`` to an ``add_subparsers()`` object; return its parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "collisions", help="replay the collisions with humans and say how they came about"
    )
    p.add_argument("results", nargs="+", help="results.jsonl files or folders holding them")
    p.add_argument("--planner", action="append", default=[], metavar="LABEL",
                   help="only this planner (its label in the results; repeatable)")  # fmt: skip
    p.add_argument("--suite", action="append", default=[], metavar="NAME",
                   help="only this suite (repeatable)")  # fmt: skip
    p.add_argument("--allow-import", action="append", default=[], metavar="NAME",
                   help=ALLOW_IMPORT_HELP)  # fmt: skip
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench collisions``: one line per suite and planner; exit 0."""
    import sys

    from crowdbench.config import ConfigError
    from crowdbench.contacts import collision_contacts, contact_statistics, describe, hit_a_human
    from crowdbench.registry import only_registered
    from crowdbench.results import collect

    records, _ = collect(args.results)
    groups: dict[tuple[str, str], list[int]] = {}  # (suite, planner) -> [episodes, collisions]
    for r in records:
        if args.suite and r["suite"] not in args.suite:
            continue
        if args.planner and r["planner"] not in args.planner:
            continue
        counts = groups.setdefault((r["suite"], r["planner"]), [0, 0])
        counts[0] += 1
        counts[1] += hit_a_human(r)
    for name, known in (("--suite", {s for s, _ in groups}), ("--planner", {p for _, p in groups})):
        asked = args.suite if name == "--suite" else args.planner
        missing = sorted(set(asked) - known)
        if missing:
            raise ConfigError(f"{name} {', '.join(missing)}: not in the results")
    if not groups:
        raise ConfigError(f"{', '.join(args.results)}: no episodes")
    with only_registered(args.allow_import):
        for (suite, planner), (episodes, hits) in sorted(groups.items()):

            def mine(r: Any, suite: str = suite, planner: str = planner) -> bool:
                return bool(r["suite"] == suite and r["planner"] == planner)

            contacts, differed = collision_contacts(args.results, keep=mine, progress=True)
            line = (
                describe(contact_statistics(contacts)) if contacts else "no collisions with humans"
            )
            left = f"; {differed} replays did not follow their record" if differed else ""
            print(f"{suite} {planner}: {episodes} episodes, {hits / episodes:.1%} ended in a "
                  f"collision with a human: {line}{left}", flush=True)  # fmt: skip
            if differed:
                print(f"warning: {differed} replays of {planner} differ", file=sys.stderr)
    return 0
