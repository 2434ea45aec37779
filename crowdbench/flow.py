"""The crowd's continuous flow (docs/definitions.md §2), one world at a time, in CrowdSim's order.

Every switch period each human, with probability ``flow.switch_prob``, gets a new goal from
its layout (:meth:`crowdbench.layouts.Layout.new_goals`); then every human within its radius
of its goal, the goal it has now, gets a new goal or is replaced by a freshly placed human
(``flow.on_arrival``). The batch calls :func:`apply_flow` only for the worlds where the
compiled step found work for it.
"""

from __future__ import annotations

import numpy as np

from crowdbench.layouts import Crowd
from crowdbench.scenario import Episode, Scenario
from crowdbench.world import World


def robot_ends(episode: Episode, n_robots: int) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's start then goal ``(2R, 2)`` (m), and their robots' radii ``(2R,)`` (m).

    The points the flow's new goals and placements keep clear of, fixed for an episode.
    """
    n_r = n_robots
    return (
        np.concatenate([episode.positions[:n_r], episode.goals[:n_r]]),
        np.concatenate([episode.radii[:n_r], episode.radii[:n_r]]),
    )


def with_robots(
    ends: tuple[np.ndarray, np.ndarray], world: World, radii: np.ndarray, n_robots: int
) -> tuple[np.ndarray, np.ndarray]:
    """``ends`` and every robot still in the world where it is now, with its radius.

    The points the flow keeps clear of under ``flow.clear_of: robots`` (CrowdSim's rule:
    ``generate_circle_crossing_human`` and ``update_human_goals_randomly`` in its
    ``crowd_sim.py`` reject a draw within ``r_human + r_robot + discomfort_dist`` of the
    robot's current position as of its goal). ``radii``: the world's ``(A,)`` radii (m).
    """
    here = np.flatnonzero(world.active[:n_robots])
    return (
        np.concatenate([ends[0], world.positions[here]]),
        np.concatenate([ends[1], radii[here]]),
    )


def crowd_of(
    world: World,
    goals: np.ndarray,
    radii: np.ndarray,
    v_max: np.ndarray,
    ends: tuple[np.ndarray, np.ndarray],
    n_robots: int,
) -> Crowd:
    """A world's humans and its robots' ends, as the layout's flow rules read them.

    ``goals`` ``(A, 2)``, ``radii`` and ``v_max`` ``(A,)`` are the world's own rows (m, m/s):
    the crowd's arrays are views of them, so a rule's new goals land in the world. ``ends``:
    :func:`robot_ends` of the episode.
    """
    n_r = n_robots
    return Crowd(
        positions=world.positions[n_r:],
        goals=goals[n_r:],
        radii=radii[n_r:],
        v_pref=v_max[n_r:],
        fixed=ends[0],
        fixed_r=ends[1],
        walls=world.segments,
    )


def apply_flow(
    scenario: Scenario,
    switch: bool,
    rng: np.random.Generator,
    crowd: Crowd,
    world: World,
    goals: np.ndarray,
    headings: np.ndarray,
    arrived: np.ndarray,
) -> None:
    """One step of the flow in one world, after its agents moved.

    Args:
        scenario: its ``flow`` and ``layout`` rule the crowd.
        switch: whether this step is a goal-switch time.
        rng: the world's flow stream (one draw per human at every switch time).
        crowd: :func:`crowd_of` the world.
        world: where a replaced human is placed.
        goals: ``(A, 2)`` the world's goals (m), rewritten for the humans that get new ones.
        headings: ``(A,)`` (rad), set for a replaced human toward its new goal.
        arrived: ``(H,)`` which humans were within their radius of their goal before the
            switch.
    """
    flow, layout = scenario.flow, scenario.layout
    n_r = scenario.n_robots
    arrived = np.array(arrived, dtype=bool)
    if switch:
        # one draw per human at every switch time, whatever the state: the stream of draws
        # never depends on what the robot did
        switching = np.flatnonzero(rng.random(len(arrived)) < flow.switch_prob)
        if switching.size:
            goals[n_r + switching] = layout.new_goals(rng, crowd, switching)
            to_goal = crowd.goals[switching] - crowd.positions[switching]
            arrived[switching] = np.hypot(to_goal[:, 0], to_goal[:, 1]) <= crowd.radii[switching]
    if flow.on_arrival != "respawn":
        done = np.flatnonzero(arrived)
        if done.size:
            goals[n_r + done] = layout.new_goals(rng, crowd, done)
        return
    for j in np.flatnonzero(arrived).tolist():
        placed = layout.respawn(rng, crowd, j)
        if placed is None:  # no clear place now: it tries again at the next step
            continue
        start, goal = placed
        world.place(n_r + j, start)
        goals[n_r + j] = goal
        headings[n_r + j] = np.arctan2(goal[1] - start[1], goal[0] - start[0])
