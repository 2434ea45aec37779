"""``crowdbench run``: a suite for one or more planners, appended to a results folder."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from crowdbench.cli_args import UsageError, protocol_int, timeout_seconds, workers_int


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench run`` to an ``add_subparsers()`` object and return its parser."""
    run: argparse.ArgumentParser = sub.add_parser(
        "run", help="run a suite for one or more planners"
    )
    run.add_argument("suite", help="suite YAML file, or a shipped suite's name (low_density)")
    run.add_argument(
        "--planner",
        action="append",
        metavar="NAME",
        help="planner under test (repeatable): a registered name, 'pkg.mod:Class', or "
        "NAME:key=value,key=value for parameters; default: the suite's 'planners' list",
    )
    run.add_argument(
        "--seeds", type=protocol_int("seeds"), help="number of seeds S (default: the suite's)"
    )
    run.add_argument(
        "--episodes",
        type=protocol_int("episodes"),
        help="episodes per seed E (default: the suite's)",
    )
    run.add_argument(
        "--first-seed", type=protocol_int("first_seed"), help="first seed (default: the suite's)"
    )
    run.add_argument(
        "--workers", type=workers_int, help="worker processes, up to 256 (default: every core)"
    )
    run.add_argument("--out", required=True, help="output folder (a rerun resumes it)")
    run.add_argument(
        "--planner-timeout",
        type=timeout_seconds,
        default=30.0,
        metavar="S",
        help="limit on one planner call in seconds, up to 86400; a call past it is a "
        "planner_error; 0: no limit (30)",
    )
    run.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help="where episodes run: a process pool here, or a Ray cluster (local)",
    )
    run.add_argument(
        "--address",
        metavar="HOST:PORT",
        help="Ray cluster for --backend ray (default: RAY_ADDRESS, the cluster `ray start` "
        "runs on this machine, or a new local one)",
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    return run


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench run``; user errors raise :class:`UsageError` or ``ConfigError``."""
    from crowdbench.runner import parse_planner, run_suite, suite_planners
    from crowdbench.scenario import resolve_scenario

    scenario = resolve_scenario(args.suite)
    try:
        if args.planner:
            planners = [parse_planner(p) for p in args.planner]
        else:
            planners = suite_planners(scenario)
    except ValueError as exc:
        raise UsageError(f"crowdbench run: {exc}") from None
    if not planners:
        raise UsageError(f"crowdbench run: {args.suite} lists no planners: give --planner NAME")
    if len({p.label for p in planners}) != len(planners):
        raise UsageError(f"crowdbench run: a planner is listed twice: {args.planner}")
    if args.address is not None and args.backend != "ray":
        raise UsageError("crowdbench run: --address needs --backend ray")
    path = run_suite(
        scenario,
        planners,
        args.out,
        seeds=args.seeds,
        episodes=args.episodes,
        first_seed=args.first_seed,
        workers=args.workers,
        progress=not args.no_progress,
        planner_timeout=args.planner_timeout,
        backend=args.backend,
        address=args.address,
    )
    print(f"results: {path}")
    n_seeds = args.seeds if args.seeds is not None else scenario.protocol.seeds
    n_eps = args.episodes if args.episodes is not None else scenario.protocol.episodes
    s0 = args.first_seed if args.first_seed is not None else scenario.protocol.first_seed
    return planner_errors(path, scenario.digest(), [p.label for p in planners], s0, n_seeds, n_eps)


def planner_errors(
    path: Path, digest: str, labels: list[str], first_seed: int, seeds: int, episodes: int
) -> int:
    """Say on stderr which planners ended episodes of the protocol in ``planner_error``.

    One line per such planner: how many of its episodes, and the first one's reason (the
    records hold every one). Returns the exit status: 2 when a planner could not be built
    (a bad value, such as a checkpoint path that names no file: the same for every episode),
    1 when a planner failed every episode another way (its code raises), else 0, warnings
    or not.
    """
    import sys

    from crowdbench.episodes import NOT_BUILT
    from crowdbench.results import in_protocol, read_results, unique_records

    keep = in_protocol(first_seed, seeds, episodes)
    records = [
        r for r in unique_records(read_results(path)) if r["scenario_hash"] == digest and keep(r)
    ]
    status = 0
    for label in labels:
        mine = [r for r in records if r["planner"] == label]
        failed = [r for r in mine if r["outcome"] == "planner_error"]
        if not failed:
            continue
        first = min(failed, key=lambda r: (r["seed"], r["episode"], r["robot"]))
        print(
            f"crowdbench run: {label}: {len(failed)} of {len(mine)} robot-episodes ended in "
            f"planner_error; the first (seed {first['seed']}, episode {first['episode']}): "
            f"{first['reason']}",
            file=sys.stderr,
        )
        if len(failed) == len(mine):
            unbuilt = all(NOT_BUILT in (r["reason"] or "") for r in failed)
            status = max(status, 2 if unbuilt else 1)
    return status
