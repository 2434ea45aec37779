"""``crowdbench verify``: a results file checked complete, and a sample of it played again.

Every episode a run asked for (the grids kept in ``scenarios.json``) must be in the file once,
with one record per robot; a random sample of episodes is then played again from the scenario
definition kept by hash and the planner's recorded name and parameters, and every field a
score reads must come out equal (the simulation is deterministic, docs/definitions.md §8).
The replays run in the suite runner's process pool (:func:`crowdbench.runner.execute_local`),
under its watchdog.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from crowdbench import registry
from crowdbench.episodes import PLANNER_TIMEOUT, Job
from crowdbench.planner_choice import PlannerChoice
from crowdbench.provenance import code_version
from crowdbench.registry import resolve
from crowdbench.results import (
    RESULTS_NAME,
    ResultRecord,
    ResultsError,
    load_manifest,
    read_results,
)
from crowdbench.runner import execute_local
from crowdbench.scenario import from_dict

# every field a score is computed from (metrics.EpisodeRecord), and what names the row
COMPARED = (
    "outcome",
    "time",
    "optimal_time",
    "positions",
    "distances",
    "reason",
    "training",
    "training_run",
)


def verify(
    path: str | Path,
    *,
    sample: int = 20,
    rng_seed: int = 0,
    allow_import: Sequence[str] = (),
) -> tuple[int, list[str], dict[str, str]]:
    """Check a results file is complete and play a random sample of its episodes again.

    Returns ``(episodes replayed, one line per problem, code version now)``. Problems are a
    torn last line, an episode missing from a grid a run asked for (kept in
    ``scenarios.json``) or from the seeds x episodes rectangle the file covers, a robot's
    record missing or written twice, and a replayed episode whose record differs in any
    field a score reads (:data:`COMPARED`). The scenario is rebuilt from the definition kept
    beside the results (by hash), the planner from its recorded name and parameters; a
    ``"pkg.mod:Class"`` planner that is not registered is imported only if ``allow_import``
    names it (results are data, not a list of code to run).
    """
    path = Path(path)
    if path.is_dir():
        path = path / RESULTS_NAME
    problems: list[str] = []
    records = read_results(path, warn=problems.append)
    if not records:
        raise ResultsError(f"{path}: no episodes to verify")
    manifest = load_manifest(path.parent)
    episodes: dict[tuple, dict[int, list[ResultRecord]]] = {}
    for r in records:
        key = (r["scenario_hash"], r["planner"], r["seed"], r["episode"])
        episodes.setdefault(key, {}).setdefault(r["robot"], []).append(r)
    for digest in sorted({k[0] for k in episodes}):
        if digest not in manifest:
            raise ResultsError(f"{path}: scenario {digest} is not in scenarios.json beside it")
    problems += _completeness(episodes, manifest)
    keys = sorted(episodes, key=str)
    pick = np.random.default_rng(rng_seed).permutation(len(keys))[: max(1, sample)]
    groups: dict[tuple[str, str], list[tuple]] = {}
    for i in sorted(pick):
        groups.setdefault(keys[i][:2], []).append(keys[i])
    with registry.only_registered(allow_import):
        for (digest, label), chosen in groups.items():
            first = next(iter(episodes[chosen[0]].values()))[0]
            scenario = from_dict(manifest[digest]["definition"], f"{path} scenario {digest}")
            choice = PlannerChoice(first["planner_name"], dict(first["planner_params"]))
            resolve(choice.name)  # refuse an untrusted name here, before any worker starts
            jobs = [Job(0, int(seed), int(k)) for _, _, seed, k in chosen]
            again = execute_local(scenario, [choice], jobs, 1, PLANNER_TIMEOUT)
            for new in again:
                head = new[0]
                robots = episodes[(digest, label, head["seed"], head["episode"])]
                for robot, old in sorted(robots.items()):
                    was: Mapping[str, Any] = old[0]
                    now: Mapping[str, Any] = new[robot] if 0 <= robot < len(new) else {}
                    for field in COMPARED:
                        if was.get(field) != now.get(field):
                            problems.append(
                                f"{label} seed {head['seed']} episode {head['episode']} "
                                f"robot {robot}: {field} differs"
                            )
                            break
    return len(pick), problems, code_version()


def _completeness(
    episodes: dict[tuple, dict[int, list[ResultRecord]]], manifest: dict[str, Any]
) -> list[str]:
    """Episodes and robots missing or written twice (see :func:`verify`)."""
    problems = []
    by_row: dict[tuple[str, str], set[tuple[int, int]]] = {}
    for (digest, label, seed, k), robots in episodes.items():
        by_row.setdefault((digest, label), set()).add((seed, k))
        n_robots = len(manifest[digest]["definition"].get("robots", [])) or 1
        for robot, copies in sorted(robots.items()):
            if len(copies) > 1:
                problems.append(
                    f"{label} seed {seed} episode {k} robot {robot}: recorded {len(copies)} times"
                )
        missing_robots = sorted(set(range(n_robots)) - set(robots))
        if missing_robots:
            problems.append(f"{label} seed {seed} episode {k}: robots {missing_robots} missing")
    for (digest, label), have in sorted(by_row.items()):
        grids = manifest[digest].get("planned", {}).get(label)
        if grids:
            want = {
                (s, k) for s0, n_s, n_e in grids for s in range(s0, s0 + n_s) for k in range(n_e)
            }
        else:  # an older manifest: the rectangle of seeds x episodes the results span
            seeds = [s for s, _ in have]
            want = {
                (s, k)
                for s in range(min(seeds), max(seeds) + 1)
                for k in range(max(k for _, k in have) + 1)
            }
        missing = sorted(want - have)
        if missing:
            shown = ", ".join(f"{s}:{k}" for s, k in missing[:10])
            more = f" and {len(missing) - 10} more" if len(missing) > 10 else ""
            problems.append(
                f"{label}: {len(missing)} episodes missing (seed:episode {shown}{more})"
            )
    return problems
