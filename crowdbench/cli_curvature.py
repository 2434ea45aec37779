"""``crowdbench curvature``: where each planner's curvature discontinuities fall.

For each suite and planner in the results, ``M_cdr`` and one row per context of
:mod:`crowdbench.discontinuities` (setting off, arriving, slow, near a human, clear of
them): its share of the windows, the share of its windows that are discontinuous, and its
share of all the discontinuous windows. It reads the records alone; nothing is played again.
"""

from __future__ import annotations

import argparse
from typing import Any

from crowdbench.cli_args import add_selection, selected
from crowdbench.discontinuities import ContextParams


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench curvature`` to an ``add_subparsers()`` object; return its parser."""
    defaults = ContextParams()
    p: argparse.ArgumentParser = sub.add_parser(
        "curvature", help="say where each planner's curvature discontinuities fall"
    )
    add_selection(p)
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
    from crowdbench.config import build
    from crowdbench.discontinuities import ContextCounts, window_contexts
    from crowdbench.results import collect

    params = build(
        ContextParams, {"ends": args.ends, "slow": args.slow, "near": args.near}, "command line"
    )
    records, manifest = collect(args.results)
    for (suite, planner), mine in selected(records, args).items():
        counts = ContextCounts()
        for r in mine:
            dt, v_max = _dt_and_v_max(r, manifest)
            distances = [float("inf") if d is None else d for d in r["distances"]]
            counts.add(*window_contexts(r["positions"], distances, dt, v_max, params))
        windows = int(counts.windows.sum())
        print(f"{suite} {planner}: {counts.episodes} episodes, M_cdr {counts.m_cdr:.1%}, "
              f"{windows:,} windows, {counts.discontinuous.sum() / max(windows, 1):.1%} of them "
              "discontinuous")  # fmt: skip
        print(f"  {'context':<8} {'windows':>8} {'discontinuous':>14} {'of all discont.':>16}")
        for context, share, broken, of_all in counts.table():
            print(f"  {context:<8} {share:>8.1%} {broken:>14.1%} {of_all:>16.1%}")
    return 0


def _dt_and_v_max(record: dict[str, Any], manifest: dict[str, Any]) -> tuple[float, float]:
    """The control step (s) and the robot's speed limit (m/s) of a record's scenario."""
    from crowdbench.config import ConfigError

    definition = manifest.get(record["scenario_hash"], {}).get("definition")
    if definition is None:
        raise ConfigError(
            f"{record['suite']}: scenario {record['scenario_hash']} is not in the scenario "
            "manifest beside the results (its dt and v_max are needed)"
        )
    robots = definition["robots"]
    if not 0 <= record["robot"] < len(robots):
        raise ConfigError(f"{record['suite']}: robot {record['robot']} is not in its scenario")
    return float(definition["world"]["dt"]), float(robots[record["robot"]]["v_max"])
