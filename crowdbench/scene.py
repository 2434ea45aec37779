"""What every world of a batch shares: the scenario's agents, planner groups, sensing, rules.

A :class:`Scene` is built once per batch (:class:`crowdbench.sim.CrowdBatch`) from a scenario,
the planner of the robots under test and the agents the caller controls. It owns the groups'
planners, each called once per step for every world of the batch, and the arrays a step reads
whole: which agents are robots, each agent's sensing, the unicycles' turn limits, and the
observation indices of each group (:func:`crowdbench.observation.rows_index`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from crowdbench.groups import Group, fused, make_groups
from crowdbench.observation import ObservationShape, rows_index
from crowdbench.planner import Planner
from crowdbench.scenario import Scenario


class Scene:
    """A scenario's agents and planners, shared by the worlds of one batch."""

    def __init__(
        self,
        scenario: Scenario,
        robot_planner: Planner | None = None,
        controlled: Sequence[int] = (),
    ) -> None:
        """Build the planner groups and the per-agent arrays.

        Args:
            scenario: the validated suite.
            robot_planner: drives every robot whose scenario entry names no planner.
            controlled: indices of agents whose velocities the caller gives to a step.
        """
        self.scenario = scenario
        self.n_robots = scenario.n_robots
        self.n_agents = scenario.n_robots + scenario.n_humans
        self.is_robot = np.zeros(self.n_agents, dtype=bool)
        self.is_robot[: self.n_robots] = True
        self.controlled = np.array(sorted(set(int(c) for c in controlled)), dtype=np.int64)
        self.dt = scenario.world.dt
        self.max_steps = int(round(scenario.world.time_limit / self.dt))
        self.extent = scenario.extent()
        self.robot_planner = robot_planner
        self.groups: list[Group] = make_groups(scenario, robot_planner, self.controlled.tolist())
        self.k_max = max([g.max_neighbors for g in self.groups] + [0])
        self.m_max = max([g.max_obstacles for g in self.groups] + [0])
        self.sensing_range = np.zeros(self.n_agents, dtype=np.float32)
        self.sees_robots = np.ones(self.n_agents, dtype=bool)
        self.sees_robots[self.n_robots :] = scenario.robot_visible
        self.shapes: list[ObservationShape] = [ObservationShape(0, 0, self.extent)] * self.n_agents
        for g in self.groups:
            self.sensing_range[g.rows] = g.sensing_range
            for r in g.rows:
                self.shapes[r] = ObservationShape(g.max_neighbors, g.max_obstacles, self.extent)
        self.all_rows = np.arange(self.n_agents)
        self.robot_rows = np.arange(self.n_robots)
        self.unicycles = np.array(
            [i for i, r in enumerate(scenario.robots) if r.kinematics == "unicycle"], dtype=np.int64
        )
        self.turn_step = np.array(
            [scenario.robots[i].max_turn_rate * self.dt for i in self.unicycles]
        )
        # each group's rows of a one-world observation of every agent: views when consecutive
        self.selectors = [g.selector for g in self.groups]
        # the calls a step makes: (planner, group, its index, its selector), a stateless
        # planner's neighbouring groups joined (groups.fused)
        self.driven: list[tuple[Planner, Group, dict[str, tuple], slice | np.ndarray]] = []
        self.group_index = [
            rows_index(
                sel,
                None if g.max_neighbors == self.k_max else g.max_neighbors,
                None if g.max_obstacles == self.m_max else g.max_obstacles,
            )
            for g, sel in zip(self.groups, self.selectors, strict=True)
        ]
        for g in fused([g for g in self.groups if g.planner is not None]):
            index = rows_index(
                g.selector,
                None if g.max_neighbors == self.k_max else g.max_neighbors,
                None if g.max_obstacles == self.m_max else g.max_obstacles,
            )
            assert g.planner is not None
            self.driven.append((g.planner, g, index, g.selector))
        world = scenario.world
        self.wall_half = world.wall_thickness / 2
        self.swept = world.collision_check == "swept"
        self.substeps = world.substeps
        self.substep = world.dt / world.substeps
        self.switch_period = max(1, int(round(scenario.flow.switch_period / self.dt)))  # steps
        # what sims must share to be stepped as one batch
        self.key = (
            self.n_agents,
            tuple(self.controlled.tolist()),
            tuple(
                (g.key, tuple(g.rows.tolist()), tuple(g.sensing_range.tolist()))
                + (g.max_neighbors, g.max_obstacles)
                for g in self.groups
            ),
            tuple(self.sees_robots.tolist()),
            self.extent,
            world,
            scenario.reward,
            scenario.flow,
        )
        self.flow_enabled = scenario.flow.enabled
        self.reward = scenario.reward
        self._observers: dict[tuple, tuple[np.ndarray, ...]] = {}

    def observers(self, rows: np.ndarray | None, n_worlds: int) -> tuple[np.ndarray, ...]:
        """What an observation of ``rows`` (default: every agent) in ``n_worlds`` worlds reads.

        ``(rows, sensing_range, sees_robots, is_robot)``: the int64 agent indices, their
        ``(n_worlds, N)`` sensing ranges (m) and robot visibility, and the ``(n_worlds, A)``
        robot flags; read-only broadcasts, made once and kept.
        """
        key = (None if rows is None else rows.tobytes(), n_worlds)
        out = self._observers.get(key)
        if out is None:
            rows = self.all_rows if rows is None else np.asarray(rows, dtype=np.int64)
            n = (n_worlds, len(rows))
            out = (
                rows,
                np.broadcast_to(self.sensing_range[rows], n),
                np.broadcast_to(self.sees_robots[rows], n),
                np.broadcast_to(self.is_robot, (n_worlds, self.n_agents)),
            )
            self._observers[key] = out
        return out

    def planner_params(self) -> dict[str, dict]:
        """Parameters of every planner in the scene, by group key."""
        return {g.key: g.planner.params_dict() for g in self.groups if g.planner is not None}
