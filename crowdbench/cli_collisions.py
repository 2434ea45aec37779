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

from crowdbench.cli_args import ALLOW_IMPORT_HELP, add_selection, selected


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench collisions`` to an ``add_subparsers()`` object; return its parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "collisions", help="replay the collisions with humans and say how they came about"
    )
    add_selection(p)
    p.add_argument("--allow-import", action="append", default=[], metavar="NAME",
                   help=ALLOW_IMPORT_HELP)  # fmt: skip
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench collisions``: one line per suite and planner; exit 0."""
    import sys

    from crowdbench.contacts import contact_statistics, describe, hit_a_human, replay_contacts
    from crowdbench.registry import only_registered
    from crowdbench.results import collect

    records, manifest = collect(args.results)
    groups = selected(records, args)
    with only_registered(args.allow_import):
        for (suite, planner), mine in groups.items():
            hits = sum(map(hit_a_human, mine))
            contacts, differed = replay_contacts(mine, manifest, progress=True)
            line = (
                describe(contact_statistics(contacts)) if contacts else "no collisions with humans"
            )
            left = f"; {differed} replays did not follow their record" if differed else ""
            print(f"{suite} {planner}: {len(mine)} episodes, {hits / len(mine):.1%} ended in a "
                  f"collision with a human: {line}{left}", flush=True)  # fmt: skip
            if differed:
                print(f"warning: {differed} replays of {planner} differ", file=sys.stderr)
    return 0
