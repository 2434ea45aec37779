"""``crowdbench collisions``: how each planner's collisions with humans came about.

Each collision with a human in the results is played again with the whole crowd
(:mod:`crowdbench.contacts`), and for each suite and planner one line says how many came
within a second of the crowd's flow placing the human on the robot's way, and of the others,
who closed the gap (the robot or the human), how fast the robot went, and whether the human
was ahead of the robot or behind it. ``--ceiling`` adds a line per planner: the composite
``F`` it could reach at most on these episodes, were its only collisions those with a human
placed onto it, which no action could avoid (:func:`crowdbench.contacts.score_ceiling`).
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
    p.add_argument("--ceiling", action="store_true",
                   help="also print the composite F each planner could reach at most, were its "
                   "only collisions those with a human placed onto it (everything else "
                   "perfect)")  # fmt: skip
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench collisions``: one line per suite and planner (two with ``--ceiling``)."""
    import sys

    from crowdbench.contacts import (
        contact_statistics,
        describe,
        hit_a_human,
        record_contacts,
        score_ceiling,
    )
    from crowdbench.registry import only_registered
    from crowdbench.results import collect

    records, manifest = collect(args.results)
    groups = selected(records, args)
    taus = (
        {suite: _tau_s(suite, mine, manifest) for (suite, _), mine in groups.items()}
        if args.ceiling
        else {}
    )
    with only_registered(args.allow_import):
        for (suite, planner), mine in groups.items():
            hits = sum(map(hit_a_human, mine))
            pairs, differed = record_contacts(mine, manifest, progress=True)
            contacts = [c for _, c in pairs]
            line = (
                describe(contact_statistics(contacts)) if contacts else "no collisions with humans"
            )
            left = f"; {differed} replays did not follow their record" if differed else ""
            print(f"{suite} {planner}: {len(mine)} episodes, {hits / len(mine):.1%} ended in a "
                  f"collision with a human: {line}{left}", flush=True)  # fmt: skip
            if args.ceiling:
                top = score_ceiling(mine, pairs, taus[suite])
                seeds = f"{top['seeds']} seed{'s' if top['seeds'] != 1 else ''}"
                print(f"  ceiling: {top['on_robot']:.2%} of the episodes met a human placed onto "
                      f"the robot; with only those collisions and nothing else wrong, F at most "
                      f"{top['F']:.3f} (F_saf {top['F_saf']:.3f}, tau_S {taus[suite]:g}; mean "
                      f"over {seeds})", flush=True)  # fmt: skip
            if differed:
                print(f"warning: {differed} replays of {planner} differ", file=sys.stderr)
    return 0


def _tau_s(suite: str, records: list[Any], manifest: dict[str, Any]) -> float:
    """The suite's ``scoring.tau_S``, from the scenario definitions kept beside the results."""
    from crowdbench.config import ConfigError

    values = set()
    for h in {r["scenario_hash"] for r in records}:
        try:
            values.add(float(manifest[h]["definition"]["scoring"]["tau_S"]))
        except (KeyError, TypeError, ValueError):
            raise ConfigError(
                f"suite {suite}: scenario {h} has no scoring.tau_S in a scenarios.json beside "
                "the results"
            ) from None
    if len(values) > 1:
        raise ConfigError(f"suite {suite}: the results mix tau_S values {sorted(values)}")
    return values.pop()
