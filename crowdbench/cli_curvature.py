"""``crowdbench curvature``: where each planner's curvature discontinuities fall.

For each suite and planner in the results, ``M_cdr`` and one row per context of
:mod:`crowdbench.discontinuities` (setting off, arriving, slow, near a human, clear of
them): its share of the windows, the share of its windows that are discontinuous, and its
share of all the discontinuous windows. It reads the records alone; nothing is played again.
"""

from __future__ import annotations

import argparse
from typing import Any

from crowdbench.discontinuities import ContextParams


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench curvature`` to an ``add_subparsers()`` object; return its parser."""
    defaults = ContextParams()
    p: argparse.ArgumentParser = sub.add_parser(
        "curvature", help="say where each planner's curvature discontinuities fall"
    )
    p.add_argument("results", nargs="+", help="results.jsonl files or folders holding them")
    p.add_argument("--planner", action="append", default=[], metavar="LABEL",
                   help="only this planner (its label in the results; repeatable)")  # fmt: skip
    p.add_argument("--suite", action="append", default=[], metavar="NAME",
                   help="only this suite (repeatable)")  # fmt: skip
    p.add_argument("--ends", type=int, default=defaults.ends, metavar="STEPS",
                   help="steps at either end of an episode that count as start or arrival "
                   f"({defaults.ends})")  # fmt: skip
    p.add_argument("--slow", type=float, default=defaults.slow, metavar="SHARE",
                   help="a step shorter than this share of v_max x dt is slow "
                   f"({defaults.slow})")  # fmt: skip
    p.add_argument("--near", type=float, default=defaults.near, metavar="M",
                   help="surface distance within which a human is near, m "
                   f"({defaults.near})")  # fmt: skip
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench curvature``: a table per suite and planner; exit 0."""
    from crowdbench.config import ConfigError, build
    from crowdbench.discontinuities import ContextCounts, window_contexts
    from crowdbench.results import collect

    params = build(
        ContextParams, {"ends": args.ends, "slow": args.slow, "near": args.near}, "command line"
    )
    records, manifest = collect(args.results)
    groups: dict[tuple[str, str], ContextCounts] = {}
    for r in records:
        if (args.suite and r["suite"] not in args.suite) or (
            args.planner and r["planner"] not in args.planner
        ):
            continue
        definition = manifest.get(r["scenario_hash"], {}).get("definition")
        if definition is None:
            raise ConfigError(
                f"{r['suite']}: scenario {r['scenario_hash']} is not in the scenario manifest "
                "beside the results (its dt and v_max are needed)"
            )
        robots = definition["robots"]
        if not 0 <= r["robot"] < len(robots):
            raise ConfigError(f"{r['suite']}: robot {r['robot']} is not in its scenario")
        v_max = float(robots[r["robot"]]["v_max"])
        distances = [float("inf") if d is None else d for d in r["distances"]]
        counts = groups.setdefault((r["suite"], r["planner"]), ContextCounts())
        counts.add(*window_contexts(
            r["positions"], distances, float(definition["world"]["dt"]), v_max, params
        ))  # fmt: skip
    for name, asked, known in (
        ("--suite", args.suite, {s for s, _ in groups}),
        ("--planner", args.planner, {p for _, p in groups}),
    ):
        missing = sorted(set(asked) - known)
        if missing:
            raise ConfigError(f"{name} {', '.join(missing)}: not in the results")
    if not groups:
        raise ConfigError(f"{', '.join(args.results)}: no episodes")
    for (suite, planner), counts in sorted(groups.items()):
        windows = int(counts.windows.sum())
        print(f"{suite} {planner}: {counts.episodes} episodes, M_cdr {counts.m_cdr:.1%}, "
              f"{windows:,} windows, {counts.discontinuous.sum() / max(windows, 1):.1%} of them "
              "discontinuous")  # fmt: skip
        print(f"  {'context':<8} {'windows':>8} {'discontinuous':>14} {'of all discont.':>16}")
        for context, share, broken, of_all in counts.table():
            print(f"  {context:<8} {share:>8.1%} {broken:>14.1%} {of_all:>16.1%}")
    return 0
