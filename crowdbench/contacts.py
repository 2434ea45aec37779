"""How a planner's collisions with humans came about, from its results records.

A results record keeps the robot's path alone. :func:`collision_contacts` plays each
collision episode again with the whole crowd (:func:`crowdbench.replay.replay`, exact: the
simulation is deterministic) and :func:`contact` reads the collision step: who closed the
gap, how fast the robot went, where the human stood from the robot's heading, and whether
the human had just been placed there by the crowd's flow (a respawn, which the suites keep
clear of the robot's start and goal but not of where it is, ``flow.clear_of: ends``:
docs/definitions.md §2). :func:`contact_statistics` sums them up; ``crowdbench collisions``,
``training/evaluate_snapshots.py --collisions`` and ``bench/fidelity.py --contacts`` print
them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from crowdbench.replay import replay
from crowdbench.results import ResultRecord, collect, unique_records

SLOW = 0.3
"""m/s: a robot slower than this at contact counts as slow."""
AHEAD = 45.0
"""deg: a human hit within this angle of the robot's heading was ahead of it."""
PLACED = 1.0
"""m: a human that moves this far in one step was placed there (a respawn; humans walk at
most ``v_pref dt``, 0.25 m at 1 m/s)."""
FRESH = 4
"""steps (1 s at ``dt`` 0.25 s): a collision this soon after the human's placement counts as
one with a human placed on the robot."""


def contact(
    positions: np.ndarray,
    active: np.ndarray,
    radii: np.ndarray,
    robot: int,
    humans: slice,
    dt: float,
) -> dict[str, float]:
    """How the robot met the human it hit, in the last step of a collision episode.

    ``positions`` ``(T + 1, A, 2)`` (m) and ``active`` ``(T + 1, A)`` every agent's, as
    :class:`crowdbench.replay.Replay` keeps them; ``humans`` the humans' columns. The human hit
    is taken to be the one nearest the robot (surface to surface) as the last step began, of
    those in the scene throughout it. With ``u`` the unit vector from the robot to that human
    then, and each one's velocity over the step: ``robot_closing`` ``v_robot . u`` and
    ``human_closing`` ``-v_human . u`` (m/s each put into closing the gap), ``robot_speed``
    (m/s), ``gap`` their surface distance as the step began (m), ``bearing`` the angle between
    the robot's heading (its last move) and ``u`` (deg, 0 dead ahead, 180 behind; ``nan`` for
    a robot that never moved), and ``placed_ago`` how many steps before the collision step
    the human was placed where it now walks (a respawn: more than :data:`PLACED` m in one
    step, or entering the scene; ``inf`` if it never was in this episode).
    """
    last = len(positions) - 1
    if last < 1:
        raise ValueError("a contact needs at least one step")
    begin = last - 1
    p_r = positions[begin, robot]
    v_r = (positions[last, robot] - p_r) / dt
    columns = np.arange(positions.shape[1])[humans]
    present = columns[active[last, columns] & active[begin, columns]]
    if not len(present):
        raise ValueError("no human was in the scene throughout the last step")
    offsets = positions[begin, present] - p_r
    centres = np.hypot(offsets[:, 0], offsets[:, 1])
    gaps = centres - radii[present] - radii[robot]
    i = int(np.argmin(gaps))
    h = present[i]
    u = offsets[i] / max(centres[i], 1e-12)
    v_h = (positions[last, h] - positions[begin, h]) / dt
    moves = np.diff(positions[:, robot], axis=0)
    moved = np.flatnonzero(np.hypot(moves[:, 0], moves[:, 1]) > 1e-9)
    bearing = float("nan")
    if len(moved):
        heading = moves[moved[-1]] / np.hypot(*moves[moved[-1]])
        bearing = float(np.degrees(np.arccos(np.clip(heading @ u, -1.0, 1.0))))
    steps = np.diff(positions[: begin + 1, h], axis=0)  # the human's moves before the step
    jumped = (np.hypot(steps[:, 0], steps[:, 1]) > PLACED) | ~(
        active[:begin, h] & active[1 : begin + 1, h]
    )
    placed_ago = float(begin - 1 - np.flatnonzero(jumped)[-1]) if jumped.any() else float("inf")
    return {
        "robot_closing": float(v_r @ u),
        "human_closing": float(-v_h @ u),
        "robot_speed": float(np.hypot(*v_r)),
        "gap": float(gaps[i]),
        "bearing": bearing,
        "placed_ago": placed_ago,
    }


def contact_statistics(contacts: list[dict[str, float]]) -> dict[str, float]:
    """Over the collision episodes' :func:`contact` records, how the collisions came about.

    ``contacts``: how many; ``placed``: share with a human placed within :data:`FRESH` steps
    before the collision step (a respawn the robot could hardly have seen coming);
    ``on_robot``: share with a human placed right before the collision step and already
    overlapping the robot then (``placed_ago`` 0, ``gap`` < 0: no action could have avoided
    it), a part of ``placed``; of the
    others (every share below is of them): ``robot_driven``: share where the robot put more
    speed into closing the gap than the human did; ``robot_speed``: the robot's mean speed
    (m/s); ``robot_slow``: share with the robot below :data:`SLOW`; ``ahead`` and ``behind``:
    shares with the human within :data:`AHEAD` degrees of the robot's heading, and behind it
    (more than 90 degrees off); ``robot_closing``, ``human_closing``: mean closing speeds
    (m/s). ``nan`` where there is nothing to share.
    """
    nan = float("nan")
    keys = ("robot_driven", "robot_speed", "robot_slow", "ahead", "behind")
    out = {"contacts": float(len(contacts)), "placed": nan, "on_robot": nan}
    out.update(dict.fromkeys((*keys, "robot_closing", "human_closing"), nan))
    if not contacts:
        return out
    placed = np.array([c["placed_ago"] < FRESH for c in contacts])
    out["placed"] = float(placed.mean())
    out["on_robot"] = float(np.mean([on_robot(c) for c in contacts]))
    walked = [c for c, p in zip(contacts, placed, strict=True) if not p]
    if not walked:
        return out
    column = {k: np.array([c[k] for c in walked]) for k in walked[0]}
    bearing = column["bearing"]
    out.update(
        robot_driven=float((column["robot_closing"] > column["human_closing"]).mean()),
        robot_speed=float(column["robot_speed"].mean()),
        robot_slow=float((column["robot_speed"] < SLOW).mean()),
        ahead=float((bearing <= AHEAD).mean()),  # nan compares False: a robot that never moved
        behind=float((bearing > 90.0).mean()),
        robot_closing=float(column["robot_closing"].mean()),
        human_closing=float(column["human_closing"].mean()),
    )
    return out


def collision_contacts(
    results: Iterable[str | Path],
    keep: Callable[[ResultRecord], bool] | None = None,
    progress: bool = False,
) -> tuple[list[dict[str, float]], int]:
    """:func:`contact` of every collision with a human in these results files or folders.

    ``keep``: only the records it accepts (for instance one planner's, or the seeds and
    episodes of a protocol), default all. ``progress``: a bar of the replays on stderr. One
    record per seed, episode and robot, as a board counts them
    (:func:`crowdbench.results.unique_records`).

    A collision with a human is a ``"collision"`` episode whose last step came within a
    human's surface (its last ``distances`` entry negative); one with a wall or another robot
    is left out. Returns the contacts and how many replays were left out because they did
    not follow their record (a bug: the simulation is deterministic).
    """
    records, manifest = collect(results)
    kept = [r for r in unique_records(records) if keep is None or keep(r)]
    return replay_contacts(kept, manifest, progress)


def replay_contacts(
    records: Iterable[ResultRecord], manifest: dict[str, Any], progress: bool = False
) -> tuple[list[dict[str, float]], int]:
    """:func:`collision_contacts` of records already read, with their scenario manifest."""
    pairs, differed = record_contacts(records, manifest, progress)
    return [c for _, c in pairs], differed


def record_contacts(
    records: Iterable[ResultRecord], manifest: dict[str, Any], progress: bool = False
) -> tuple[list[tuple[ResultRecord, dict[str, float]]], int]:
    """:func:`replay_contacts`, each contact beside the record of its episode."""
    from tqdm import tqdm

    hits = [r for r in records if hit_a_human(r)]
    pairs, differed = [], 0
    for r in tqdm(hits, desc="replays", unit="ep", disable=not progress, dynamic_ncols=True):
        again = replay([r], manifest[r["scenario_hash"]]["definition"])
        if not again.matches:
            differed += 1
            continue
        humans = slice(again.n_robots, None)
        robot = int(r.get("robot", 0))
        pairs.append(
            (r, contact(again.positions, again.active, again.radii, robot, humans, again.dt))
        )
    return pairs, differed


def on_robot(c: dict[str, float]) -> bool:
    """Whether a :func:`contact` is with a human placed onto the robot, overlapping it.

    The human was placed right before the collision step (``placed_ago`` 0) and overlapped
    the robot as that step began (``gap`` < 0): no action of the robot could have avoided it.
    """
    return c["placed_ago"] == 0 and c["gap"] < 0


def score_ceiling(
    records: Iterable[ResultRecord],
    pairs: Iterable[tuple[ResultRecord, dict[str, float]]],
    tau_S: float,
) -> dict[str, float]:
    """The composite ``F`` a planner could reach at most beside the crowd its path met.

    Per seed of ``records`` (one planner's episodes on one suite), the scores of
    :func:`crowdbench.scoring.score` for a seed whose only collisions are those
    :func:`on_robot` finds among ``pairs`` (:func:`record_contacts` of the same records), every
    other episode a success, with no discomfort, a minimum distance of at least ``tau_md``, no
    curvature discontinuity and every success in its optimal time. The placements the planner
    met depend on where its path went, so the ceiling is of this planner's path, not of the
    suite; and an episode that ended in another collision met no placement after it, so for a
    planner that collides often for other reasons the ceiling is too high (the straight line's
    is near 1). ``tau_S``: the suite's collision-rate scale (fraction).

    Returns ``on_robot`` (the share of episodes with such a collision), ``seeds``, and each
    score's mean over the seeds (``F``, ``F_saf``, ...).
    """
    from crowdbench.scoring import score

    def key(r: ResultRecord) -> tuple[int, int]:
        return int(r["episode"]), int(r.get("robot", 0))

    # one record per (episode, robot), as a board counts them: a resumed run may repeat lines
    episodes: dict[int, set[tuple[int, int]]] = {}
    for r in records:
        episodes.setdefault(int(r["seed"]), set()).add(key(r))
    if not episodes:
        raise ValueError("score_ceiling: no episodes")
    unavoidable: dict[int, set[tuple[int, int]]] = {seed: set() for seed in episodes}
    for r, c in pairs:
        if on_robot(c):
            unavoidable[int(r["seed"])].add(key(r))
    perfect = {"M_dr": 0.0, "M_md": math.inf, "M_cdr": 0.0, "M_at": 1.0, "T_star": 1.0}
    per_seed = []
    for seed, eps in episodes.items():
        cr = len(unavoidable[seed]) / len(eps)
        per_seed.append(score({"M_sr": 1.0 - cr, "M_cr": cr, **perfect}, tau_S=tau_S))
    n_unavoidable = sum(map(len, unavoidable.values()))
    out = {"on_robot": n_unavoidable / sum(map(len, episodes.values())), "seeds": len(per_seed)}
    out.update({k: float(np.mean([s[k] for s in per_seed])) for k in per_seed[0]})
    return out


def hit_a_human(record: ResultRecord) -> bool:
    """Whether the episode ended in a collision with a human (its last step within one)."""
    last = record["distances"][-1] if record["distances"] else None  # None: no human sensed
    return record["outcome"] == "collision" and last is not None and last < 0


def describe(stats: dict[str, float]) -> str:
    """:func:`contact_statistics` in one line of words."""
    return (
        f"{stats['contacts']:.0f} collisions with humans, {stats['placed']:.1%} with a human "
        f"placed at most {FRESH} steps before ({stats['on_robot']:.1%} placed onto the robot, "
        f"overlapping it: unavoidable); of the others, the robot closed faster than the "
        f"human in {stats['robot_driven']:.1%} (closing {stats['robot_closing']:.2f} against "
        f"{stats['human_closing']:.2f} m/s), moving at {stats['robot_speed']:.2f} m/s "
        f"({stats['robot_slow']:.1%} below {SLOW} m/s), the human within {AHEAD:g} deg of its "
        f"heading in {stats['ahead']:.1%}, behind it in {stats['behind']:.1%}"
    )
