"""An episode played again from its records, so that a figure can draw the crowd it met.

Results records hold only the robots' paths. To draw the crowd, :func:`replay` plays the
episode again, through the one episode player (:func:`crowdbench.episodes.episode_record`),
from the scenario definition kept beside the results (``scenarios.json``) and the planner's
recorded name and parameters, keeping every agent's position at every step. The simulation is
deterministic, so the replayed robot path must equal the recorded one; :attr:`Replay.deviation`
says by how much it does not. :func:`find_episode` finds an episode's records in results files
and replays it for each planner.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from crowdbench.config import ConfigError
from crowdbench.episodes import build_sim, episode_record
from crowdbench.planner_choice import PlannerChoice
from crowdbench.results import ROUND_DIGITS, ResultRecord, ResultsError, collect
from crowdbench.scenario import Scenario, from_dict
from crowdbench.sim import CrowdSim

REPLAY_TOLERANCE = 0.0
"""Largest difference (m) between the replayed robot path, rounded as results are, and the
recorded one for the replay to count as the same episode: the simulation is deterministic."""


@dataclasses.dataclass(frozen=True)
class Replay:
    """One episode played again from its records, with every agent's positions.

    Attributes:
        planner: the records' planner label.
        scenario: the suite rebuilt from its definition.
        records: the episode's records, one per robot, in robot order.
        positions: ``(T + 1, A, 2)`` every agent's position at every step (m), robots first.
        active: ``(T + 1, A)`` which agents were in the scene at each step.
        radii: ``(A,)`` disc radii (m).
        segments: ``(S, 4)`` the episode's walls (m).
        deviation: largest distance between the replayed and the recorded robot positions (m);
            ``inf`` when the paths differ in length.
        error: the planner error that stopped the replay, if any.
    """

    planner: str
    scenario: Scenario
    records: tuple[ResultRecord, ...]
    positions: np.ndarray
    active: np.ndarray
    radii: np.ndarray
    segments: np.ndarray
    deviation: float
    error: str | None

    @property
    def n_robots(self) -> int:
        """Number of robots."""
        return self.scenario.n_robots

    @property
    def robot_ends(self) -> tuple[np.ndarray, np.ndarray]:
        """The robots' starts and goals ``(R, 2)`` in this episode (m), drawn or fixed."""
        first = self.records[0]
        episode = self.scenario.episode(int(first["seed"]), int(first["episode"]))
        return episode.positions[: self.n_robots], episode.goals[: self.n_robots]

    @property
    def dt(self) -> float:
        """Control step (s)."""
        return self.scenario.world.dt

    @property
    def matches(self) -> bool:
        """The replayed robot paths equal the recorded ones."""
        return self.deviation <= REPLAY_TOLERANCE

    def robot_path(self, r: int = 0) -> np.ndarray:
        """Robot ``r``'s recorded positions ``(N, 2)`` (m)."""
        return np.asarray(self.records[r]["positions"], dtype=float).reshape(-1, 2)

    @property
    def n_steps(self) -> int:
        """Steps drawn: the longest recorded robot path's, or fewer if the replay ended first."""
        recorded = max(len(self.robot_path(r)) for r in range(len(self.records))) - 1
        return min(recorded, len(self.positions) - 1)


def replay(records: Sequence[ResultRecord], definition: Mapping[str, Any]) -> Replay:
    """Play an episode again from its records (one per robot) and its scenario definition.

    Args:
        records: the episode's results records (same planner, seed and episode).
        definition: the scenario definition, as kept in ``scenarios.json`` under
            ``"definition"``.

    Raises:
        ResultsError: a record lacks the planner's name or parameters.
    """
    first = records[0]
    if "planner_name" not in first or "planner_params" not in first:
        raise ResultsError(
            f"{first.get('planner')}: record has no planner_name/planner_params: cannot replay"
        )
    scenario = from_dict(definition, f"scenario {first.get('scenario_hash')}")
    choice = PlannerChoice(first["planner_name"], dict(first["planner_params"]))
    built = build_sim(scenario, choice)
    if isinstance(built, str):
        raise ConfigError(built)
    sim = built.sim
    positions: list[np.ndarray] = []
    active: list[np.ndarray] = []

    def keep(sim: CrowdSim) -> None:  # every agent, where the records keep the robots only
        positions.append(sim.positions.copy())
        active.append(sim.world.active.copy())

    # played as the runner played it (one path for an episode), every agent kept
    seed, k = int(first["seed"]), int(first["episode"])
    played = episode_record(built, scenario, choice, seed, k, on_step=keep)
    error = played[0]["reason"] if played[0]["outcome"] == "planner_error" else None
    pos = np.stack(positions)
    ordered = tuple(sorted((r.copy() for r in records), key=lambda r: int(r.get("robot", 0))))
    deviation = 0.0
    for rec in ordered:
        r = int(rec.get("robot", 0))
        recorded = np.asarray(rec["positions"], dtype=float).reshape(-1, 2)
        again = np.round(pos[: len(recorded), r], ROUND_DIGITS)
        if again.shape != recorded.shape:
            deviation = math.inf
            break
        deviation = max(deviation, float(np.max(np.hypot(*(again - recorded).T), initial=0.0)))
    return Replay(
        planner=str(first["planner"]),
        scenario=scenario,
        records=ordered,
        positions=pos,
        active=np.stack(active),
        radii=sim.radii.copy(),
        segments=np.asarray(sim.world.segments, dtype=float).copy(),
        deviation=deviation,
        error=error,
    )


def find_episode(
    results_paths: str | Path | Sequence[str | Path],
    seed: int,
    k: int,
    planners: Sequence[str] | None = None,
    suite: str | None = None,
) -> list[Replay]:
    """Replay episode ``k`` of ``seed`` for each planner found in results files or folders.

    Args:
        results_paths: ``results.jsonl`` files, or folders holding them (searched below).
        seed, k: the episode.
        planners: planner labels (as in the results' ``planner`` field), in panel order;
            default every planner that has the episode, in the order met.
        suite: the suite, needed when the results hold several.

    Raises:
        ConfigError: the episode, a planner or the suite is not in the results, or the
            planners met different scenario definitions.
        ResultsError: a results file or its scenario manifest is unreadable or missing.
    """
    if isinstance(results_paths, (str, Path)):
        results_paths = [results_paths]
    records, manifest = collect(results_paths)
    where = ", ".join(map(str, results_paths))
    suites = sorted({r["suite"] for r in records})
    if suite is None:
        if len(suites) > 1:
            raise ConfigError(f"{where} holds suites {', '.join(suites)}: choose one (--suite)")
    elif suite not in suites:
        raise ConfigError(f"suite {suite!r} is not in {where} (suites: {', '.join(suites)})")
    chosen = suite or (suites[0] if suites else None)
    mine = [
        r
        for r in records
        if r["suite"] == chosen and int(r["seed"]) == seed and int(r["episode"]) == k
    ]
    if not mine:
        seeds = sorted({int(r["seed"]) for r in records if r["suite"] == chosen})
        raise ConfigError(
            f"no episode {seed}:{k} (seed:episode) of {chosen} in {where} "
            f"(seeds there: {', '.join(map(str, seeds)) or 'none'})"
        )
    by_planner: dict[str, dict[int, ResultRecord]] = {}
    for r in mine:  # a repeated line (a resumed run) counts once
        by_planner.setdefault(r["planner"], {})[int(r.get("robot", 0))] = r
    labels = list(planners) if planners else list(by_planner)
    for label in labels:
        if label not in by_planner:
            raise ConfigError(
                f"planner {label!r} has no episode {seed}:{k} in {where} "
                f"(planners: {', '.join(by_planner)})"
            )
    hashes = {r["scenario_hash"] for label in labels for r in by_planner[label].values()}
    if len(hashes) > 1:
        raise ConfigError(
            f"episode {seed}:{k} of {chosen}: the planners ran different scenario definitions "
            f"({', '.join(sorted(hashes))}): they did not meet the same scene"
        )
    digest = hashes.pop()
    if digest not in manifest:
        raise ResultsError(f"scenario {digest} is not in any scenarios.json beside {where}")
    definition = manifest[digest]["definition"]
    return [replay(list(by_planner[label].values()), definition) for label in labels]
