"""One crowd scene as arrays: the dynamics, sensing, rewards and episode rules of SPEC 1-2, 5.

:class:`CrowdSim` is shared by the PettingZoo env (which maps agent names onto its indices),
the suite runner and the training VecEnv (which steps many of them with one planner call per
planner). Agents are indexed in the scenario's order: robots first, then humans.

A step:
1. :meth:`CrowdSim.observations` builds every agent's observation in one compiled call;
2. the planners (or the user) choose desired velocities; :meth:`CrowdSim.planned` runs the
   planners of the agents the sim drives itself, one batched call per planner;
3. :meth:`CrowdSim.step` clips each velocity to ``v_max``, steps the world, detects events over
   the whole step, computes rewards and applies the crowd's continuous flow.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from crowdbench.observation import ObservationShape, observe
from crowdbench.planner import Observation, Planner, Sensing
from crowdbench.registry import make_planner
from crowdbench.reward import reward_terms
from crowdbench.scenario import Episode, PlannerRef, Scenario
from crowdbench.world import World, swept_distances

DEFAULT_HUMAN_RANGE = 5.0  # m: a human's sensing range when neither group nor planner says
DEFAULT_MAX_NEIGHBORS = 10
DEFAULT_MAX_OBSTACLES = 16


class PlannerError(RuntimeError):
    """A planner raised, or returned velocities of the wrong shape or not finite."""


@dataclasses.dataclass
class Group:
    """Agents that one planner drives, and what they sense.

    Attributes:
        key: a stable identifier of the planner and its parameters.
        planner: the planner instance (``None`` for agents the user controls).
        rows: agent indices, in the order the planner sees them.
        sensing_range: ``(len(rows),)`` sensing ranges (m).
        max_neighbors, max_obstacles: observation sizes ``K`` and ``M``.
    """

    key: str
    planner: Planner | None
    rows: np.ndarray
    sensing_range: np.ndarray
    max_neighbors: int
    max_obstacles: int


@dataclasses.dataclass
class StepResult:
    """What happened to the robots during one step (``(R,)`` arrays, robots in order).

    ``d_human`` is the smallest robot-human surface distance during the step (m, +inf when no
    human is in the world); ``collision`` includes humans, walls and other robots, and the
    three causes are given apart.
    """

    rewards: np.ndarray
    reward_terms: dict[str, np.ndarray]
    d_human: np.ndarray
    d_wall: np.ndarray
    d_robot: np.ndarray
    collision: np.ndarray
    collision_human: np.ndarray
    collision_wall: np.ndarray
    collision_robot: np.ndarray
    success: np.ndarray
    terminated: np.ndarray
    truncated: bool
    was_active: np.ndarray


def planner_key(ref: PlannerRef) -> str:
    """A stable key for a planner name and parameters."""
    params = ",".join(f"{k}={v!r}" for k, v in sorted(ref.params.items()))
    return f"{ref.name}({params})"


class CrowdSim:
    """A scenario's world with its crowd, stepped as arrays (see the module docstring)."""

    def __init__(
        self,
        scenario: Scenario,
        robot_planner: Planner | None = None,
        controlled: Sequence[int] = (),
    ) -> None:
        """Set up the world and the planner groups.

        Args:
            scenario: the validated suite.
            robot_planner: drives every robot whose scenario entry names no planner.
            controlled: indices of agents whose velocities the caller gives to :meth:`step`.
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
        self.world = World(scenario.world, self.n_agents, self.is_robot)
        self.robot_planner = robot_planner
        self.groups = self._make_groups()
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
        self.episode: Episode | None = None

    def _make_groups(self) -> list[Group]:
        """One group per planner (robots and humans apart), plus the user's agents."""
        spec = self.scenario
        controlled = set(self.controlled.tolist())
        # (group key, planner or ref, agent index, (range, K, M) asked by the scenario, robot?)
        entries: list[tuple[str, PlannerRef | Planner | None, int, tuple, bool]] = []
        sense: tuple
        for i, robot in enumerate(spec.robots):
            sense = (robot.sensing_range, robot.max_neighbors, robot.max_obstacles)
            if i in controlled:
                entries.append(("user:robot", None, i, sense, True))
            elif isinstance(robot.planner, PlannerRef):
                key = "robot:" + planner_key(robot.planner)
                entries.append((key, robot.planner, i, sense, True))
            elif self.robot_planner is not None:
                entries.append(("robot:under_test", self.robot_planner, i, sense, True))
            else:
                raise ValueError(
                    f"robot_{i} has no planner: give one in the scenario, pass robot_planner, "
                    "or control it"
                )
        index = self.n_robots
        for group in spec.humans:
            assert isinstance(group.planner, PlannerRef)
            sense = (group.sensing_range, group.max_neighbors, group.max_obstacles)
            for _ in range(group.count):
                if index in controlled:
                    entries.append(("user:human", None, index, sense, False))
                else:
                    key = "human:" + planner_key(group.planner)
                    entries.append((key, group.planner, index, sense, False))
                index += 1
        groups = []
        for key in dict.fromkeys(e[0] for e in entries):
            members = [e for e in entries if e[0] == key]
            ref = members[0][1]
            planner = make_planner(ref.name, **ref.params) if isinstance(ref, PlannerRef) else ref
            wants = planner.sensing() if planner is not None else Sensing()
            senses = [_sensing(wants, sense, robot) for _, _, _, sense, robot in members]
            groups.append(
                Group(
                    key=key,
                    planner=planner,
                    rows=np.array([e[2] for e in members], dtype=np.int64),
                    sensing_range=np.array([r for r, _, _ in senses], dtype=np.float32),
                    max_neighbors=int(max(k for _, k, _ in senses)),
                    max_obstacles=int(max(m for _, _, m in senses)),
                )
            )
        return groups

    def reset(self, seed: int, k: int, reset_planners: bool = True) -> None:
        """Start episode ``k`` of ``seed`` (SPEC 2: a pure function of ``(seed, k)``)."""
        ep = self.scenario.episode(seed, k)
        self.episode = ep
        self.world.reset(ep.positions, ep.radii, ep.segments)
        self.radii = ep.radii.copy()
        self.goals = ep.goals.copy()
        self.v_max = ep.v_max.copy()
        self.headings = np.zeros(self.n_agents)
        to_goal = self.goals - ep.positions
        self.headings[:] = np.arctan2(to_goal[:, 1], to_goal[:, 0])
        self.flow_rng = np.random.default_rng(ep.flow_seed)
        self.t_step = 0
        self.robot_done = np.zeros(self.n_robots, dtype=bool)
        self.robot_time = np.full(self.n_robots, np.nan)
        self.robot_outcome: list[str | None] = [None] * self.n_robots
        self.robot_history = [ep.positions[: self.n_robots].copy()]
        self.dist_goal = np.linalg.norm(to_goal[: self.n_robots], axis=1)
        if reset_planners:
            for g in self.groups:
                if g.planner is not None:
                    g.planner.reset(len(g.rows), self.dt)

    @property
    def positions(self) -> np.ndarray:
        """Agent positions ``(A, 2)`` (m), as the pymunk space holds them."""
        return self.world.positions

    @property
    def velocities(self) -> np.ndarray:
        """Agent velocities ``(A, 2)`` (m/s), after the last step's contacts."""
        return self.world.velocities

    @property
    def time(self) -> float:
        """Time since the episode started (s)."""
        return self.t_step * self.dt

    @property
    def done(self) -> bool:
        """Every robot finished, or the time limit passed."""
        return bool(self.robot_done.all()) or self.t_step >= self.max_steps

    def observations(self) -> Observation:
        """Every agent's observation, stacked ``(A, ...)`` with ``K_max`` / ``M_max`` rows."""
        return observe(
            self.world.positions,
            self.world.velocities,
            self.goals,
            self.v_max,
            self.headings,
            self.radii,
            np.arange(self.n_agents),
            self.sensing_range,
            self.k_max,
            sees_robots=self.sees_robots,
            is_robot=self.is_robot,
            active=self.world.active,
            segments=self.world.segments,
            max_obstacles=self.m_max,
            extent=self.extent,
        )

    @staticmethod
    def rows_of(obs: Observation, rows: np.ndarray, k: int, m: int) -> Observation:
        """The observations of ``rows`` with ``k`` neighbour and ``m`` obstacle rows."""
        out = {}
        for key, value in obs.items():
            v = value[rows]
            if key.startswith("neighbor_"):
                v = v[:, :k]
            elif key.startswith("obstacle_"):
                v = v[:, :m]
            out[key] = v
        return out

    def group_observation(self, obs: Observation, group: Group) -> Observation:
        """The stacked observation a group's planner receives."""
        return self.rows_of(obs, group.rows, group.max_neighbors, group.max_obstacles)

    def planned(self, obs: Observation) -> np.ndarray:
        """Desired velocities ``(A, 2)`` of the agents the sim drives (zeros elsewhere)."""
        vel = np.zeros((self.n_agents, 2))
        for g in self.groups:
            if g.planner is None:
                continue
            vel[g.rows] = call_planner(g.planner, self.group_observation(obs, g), g.key)
        return vel

    def step(self, desired: np.ndarray) -> StepResult:
        """Advance one control step with desired velocities ``(A, 2)`` (m/s)."""
        if not np.all(np.isfinite(desired)):
            raise ValueError("desired velocities must be finite")
        speed = np.linalg.norm(desired, axis=1)
        scale = np.minimum(1.0, self.v_max / np.maximum(speed, 1e-12))
        vel = desired * scale[:, None]
        was_active = ~self.robot_done
        traj = self.world.step(vel)
        self.t_step += 1
        robots = np.arange(self.n_robots)
        d_human, d_wall, d_robot, d_goal = swept_distances(
            traj,
            self.radii,
            robots,
            self.is_robot,
            self.world.active,
            self.world.segments,
            self.scenario.world.wall_thickness / 2,
            self.goals,
        )
        col_h = was_active & (d_human < 0)
        col_w = was_active & (d_wall < 0)
        col_r = was_active & (d_robot < 0)
        collision = col_h | col_w | col_r
        success = was_active & ~collision & (d_goal <= self.radii[: self.n_robots])
        pos = self.world.positions
        self.robot_history.append(pos[: self.n_robots].copy())
        dist_now = np.linalg.norm(self.goals[: self.n_robots] - pos[: self.n_robots], axis=1)
        last4 = np.stack(self.robot_history[-4:], axis=1) if len(self.robot_history) >= 4 else None
        terms = reward_terms(
            self.scenario.reward, d_human, collision, success, self.dist_goal, dist_now, last4
        )
        rewards = np.where(was_active, terms["total"], 0.0)
        self.dist_goal = dist_now
        terminated = collision | success
        for r in np.flatnonzero(terminated):
            self.robot_done[r] = True
            self.robot_time[r] = self.time
            self.robot_outcome[r] = "collision" if collision[r] else "success"
            self.world.deactivate(int(r))
        truncated = self.t_step >= self.max_steps
        if truncated:
            for r in np.flatnonzero(~self.robot_done):
                self.robot_done[r] = True
                self.robot_time[r] = self.time
                self.robot_outcome[r] = "timeout"
        moving = np.linalg.norm(self.world.velocities, axis=1) > 1e-6
        v = self.world.velocities
        self.headings = np.where(moving, np.arctan2(v[:, 1], v[:, 0]), self.headings)
        self._flow()
        return StepResult(
            rewards=rewards,
            reward_terms=terms,
            d_human=d_human,
            d_wall=d_wall,
            d_robot=d_robot,
            collision=collision,
            collision_human=col_h,
            collision_wall=col_w,
            collision_robot=col_r,
            success=success,
            terminated=terminated,
            truncated=truncated,
            was_active=was_active,
        )

    def _flow(self) -> None:
        """Continuous flow (SPEC 2): new goals on arrival, and random switches every period."""
        flow = self.scenario.flow
        if not flow.enabled:
            return
        h = slice(self.n_robots, self.n_agents)
        pos = self.world.positions[h]
        arrived = np.linalg.norm(self.goals[h] - pos, axis=1) <= self.radii[h]
        period = max(1, int(round(flow.switch_period / self.dt)))
        if self.t_step % period == 0:
            # one draw per human at every switch time, whatever the state: the stream of draws
            # never depends on what the robot did
            arrived |= self.flow_rng.random(self.n_agents - self.n_robots) < flow.switch_prob
        layout = self.scenario.layout
        for j in np.flatnonzero(arrived):
            self.goals[self.n_robots + j] = layout.new_goal(self.flow_rng, pos[j])

    def planner_params(self) -> dict[str, dict]:
        """Parameters of every planner in the scene, by group key."""
        return {g.key: g.planner.params_dict() for g in self.groups if g.planner is not None}


def call_planner(planner: Planner, obs: Observation, key: str) -> np.ndarray:
    """Call ``planner.act`` and check its answer: ``(N, 2)`` finite velocities."""
    n = obs["position"].shape[0]
    try:
        out = planner.act(obs)
    except Exception as exc:  # noqa: BLE001 - any failure of a plugin is a planner error
        raise PlannerError(f"planner {key} raised {type(exc).__name__}: {exc}") from exc
    out = np.asarray(out, dtype=float)
    if out.shape != (n, 2):
        raise PlannerError(f"planner {key} returned shape {out.shape}, expected ({n}, 2)")
    if not np.all(np.isfinite(out)):
        raise PlannerError(f"planner {key} returned non-finite velocities")
    return out


def _sensing(wants: Sensing, asked: tuple, robot: bool) -> tuple[float, int, int]:
    """Range, K and M of one agent from what the scenario asks and its planner wants.

    A robot always senses within its own range (SPEC section 1: 5 m), taking K and M from
    its planner where the planner says; a human takes the scenario's values where given,
    else its planner's (ORCA: its neighbour distance), else the module defaults.
    """
    rng, k, m = asked
    if robot:
        return (
            float(rng),
            int(_first(wants.max_neighbors, k)),
            int(_first(wants.max_obstacles, m)),
        )
    return (
        float(_first(rng, wants.range, DEFAULT_HUMAN_RANGE)),
        int(_first(k, wants.max_neighbors, DEFAULT_MAX_NEIGHBORS)),
        int(_first(m, wants.max_obstacles, DEFAULT_MAX_OBSTACLES)),
    )


def _first(*values: float | int | None) -> float | int:
    for v in values:
        if v is not None:
            return v
    raise ValueError("no value")


