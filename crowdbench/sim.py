"""One crowd scene as arrays: dynamics, sensing, rewards and episode rules.

They are those of docs/definitions.md §1-2 and §5.

:class:`CrowdSim` is shared by the PettingZoo env (which maps agent names onto its indices),
the suite runner and the training VecEnv (which steps many of them with one planner call per
planner). Agents are indexed in the scenario's order: robots first, then humans.

A step:
1. :meth:`CrowdSim.observations` builds every agent's observation in one compiled call;
2. the planners (or the user) choose desired velocities; :meth:`CrowdSim.planned` runs the
   planners of the agents the sim drives itself, one batched call per planner;
3. :meth:`CrowdSim.step` clips each velocity to ``v_max``, steps the world, detects events over
   the whole step, computes rewards and applies the crowd's continuous flow.

:func:`step_many` does the same for a batch of sims of one scenario (the training VecEnv's
worlds) with one planner call per group for the whole batch, and gives every world the
velocities that stepping it alone would; :func:`observe_many` stacks their observations.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numba as nb
import numpy as np

from crowdbench.layouts import Crowd
from crowdbench.observation import ObservationShape, observe, observe_batch
from crowdbench.planner import Observation, Planner, Sensing
from crowdbench.registry import make_planner
from crowdbench.reward import reward_terms
from crowdbench.scenario import Episode, PlannerRef, Scenario
from crowdbench.world import World, step_worlds, swept_distances_batch
from crowdbench.world import stack_batch as _stack

DEFAULT_HUMAN_RANGE = 5.0  # m: a human's sensing range when neither group nor planner says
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


_LAYOUTS: dict[tuple, tuple] = {}  # one instance of each batch layout (CrowdSim._batch_layout)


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
        self._all_rows = np.arange(self.n_agents)
        self._robot_rows = np.arange(self.n_robots)
        self._unicycle = np.array(
            [i for i, r in enumerate(scenario.robots) if r.kinematics == "unicycle"], dtype=np.int64
        )
        self._turn_step = np.array(
            [scenario.robots[i].max_turn_rate * self.dt for i in self._unicycle]
        )
        # a group's rows as a slice when they are consecutive (robots first, then each crowd
        # group in order: always, in practice), so that its observation is a view, not a copy
        self._selectors = [_selector(g.rows) for g in self.groups]
        self._wall_half = scenario.world.wall_thickness / 2
        self._swept = scenario.world.collision_check == "swept"
        self._switch_period = max(1, int(round(scenario.flow.switch_period / self.dt)))  # steps
        # what sims must share to be stepped as one batch (see step_many), interned so that
        # the batch check is an identity test
        layout = (
            self.n_agents,
            tuple(self.controlled.tolist()),
            tuple(
                (g.key, tuple(g.rows.tolist()), tuple(g.sensing_range.tolist()))
                + (g.max_neighbors, g.max_obstacles)
                for g in self.groups
            ),
            tuple(self.sees_robots.tolist()),
            self.extent,
            scenario.world,
            scenario.reward,
            scenario.flow,
        )
        self._batch_layout = _LAYOUTS.setdefault(layout, layout)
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
            others = self.n_agents - 1
            senses = [_sensing(wants, sense, robot, others) for _, _, _, sense, robot in members]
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
        """Start episode ``k`` of ``seed``, a pure function of ``(seed, k)``.

        docs/definitions.md §2.
        """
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
            self._all_rows,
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
        """The stacked observation a group's planner receives.

        For a group of consecutive rows (every group the scenario builds) the arrays are
        views of ``obs``: a planner must not write into its observation.
        """
        for g, sel in zip(self.groups, self._selectors, strict=True):
            if g is group and isinstance(sel, slice):
                return _sliced(obs, sel, group.max_neighbors, group.max_obstacles)
        return self.rows_of(obs, group.rows, group.max_neighbors, group.max_obstacles)

    def planned(self, obs: Observation) -> np.ndarray:
        """Desired velocities ``(A, 2)`` of the agents the sim drives (zeros elsewhere)."""
        vel = np.zeros((self.n_agents, 2))
        for g, sel in zip(self.groups, self._selectors, strict=True):
            if g.planner is None:
                continue
            if isinstance(sel, slice):
                group_obs = _sliced(obs, sel, g.max_neighbors, g.max_obstacles)
            else:
                group_obs = self.rows_of(obs, g.rows, g.max_neighbors, g.max_obstacles)
            vel[sel] = call_planner(g.planner, group_obs, g.key)
        return vel

    def step(self, desired: np.ndarray) -> StepResult:
        """Advance one control step with desired velocities ``(A, 2)`` (m/s)."""
        return _step_sims([self], np.asarray(desired)[None])[0]

    def _flow(self, arrived: np.ndarray, n_arrived: int) -> None:
        """Continuous flow (docs/definitions.md section 2), in CrowdSim's order.

        Every switch period each human, with probability ``switch_prob``, gets a new goal
        (:meth:`Layout.new_goal`); then every human within its radius of its goal, the goal
        it has now, gets a new goal or is replaced by a freshly placed human
        (``flow.on_arrival``). ``arrived``: ``(H,)`` which humans were within their radius of
        their goal before the switch.
        """
        flow = self.scenario.flow
        if not flow.enabled:
            return
        switch = self.t_step % self._switch_period == 0
        if not switch and not n_arrived:
            return
        n_r = self.n_robots
        crowd = self._crowd()
        layout = self.scenario.layout
        arrived = np.array(arrived, dtype=bool)
        if switch:
            # one draw per human at every switch time, whatever the state: the stream of draws
            # never depends on what the robot did
            switching = self.flow_rng.random(len(arrived)) < flow.switch_prob
            for j in np.flatnonzero(switching):
                self.goals[n_r + j] = layout.new_goal(self.flow_rng, crowd, int(j))
                arrived[j] = np.hypot(*(crowd.goals[j] - crowd.positions[j])) <= crowd.radii[j]
        for j in np.flatnonzero(arrived):
            if flow.on_arrival == "respawn":
                placed = layout.respawn(self.flow_rng, crowd, int(j))
                if placed is None:  # no clear place now: it tries again at the next step
                    continue
                start, goal = placed
                self.world.place(n_r + int(j), start)
                self.goals[n_r + j] = goal
                self.headings[n_r + j] = np.arctan2(goal[1] - start[1], goal[0] - start[0])
            else:
                self.goals[n_r + j] = layout.new_goal(self.flow_rng, crowd, int(j))

    def _crowd(self) -> Crowd:
        """The humans' state and the robots' ends, as the layout's flow rules read them."""
        n_r = self.n_robots
        assert self.episode is not None
        ep = self.episode
        return Crowd(
            positions=self.world.positions[n_r:],
            goals=self.goals[n_r:],
            radii=self.radii[n_r:],
            v_pref=self.v_max[n_r:],
            fixed=np.concatenate([ep.positions[:n_r], ep.goals[:n_r]]),
            fixed_r=np.concatenate([ep.radii[:n_r], ep.radii[:n_r]]),
            walls=self.world.segments,
        )

    def planner_params(self) -> dict[str, dict]:
        """Parameters of every planner in the scene, by group key."""
        return {g.key: g.planner.params_dict() for g in self.groups if g.planner is not None}


def call_planner(planner: Planner, obs: Observation, key: str) -> np.ndarray:
    """Call ``planner.act`` and check its answer: ``(N, 2)`` finite velocities."""
    n = obs["position"].shape[0]
    try:
        # the conversion too runs plugin code (an __array__, a ragged list, strings)
        out = np.asarray(planner.act(obs), dtype=float)
    except Exception as exc:  # noqa: BLE001 - any failure of a plugin is a planner error
        raise PlannerError(f"planner {key} raised {type(exc).__name__}: {exc}") from exc
    if out.shape != (n, 2):
        raise PlannerError(f"planner {key} returned shape {out.shape}, expected ({n}, 2)")
    if not np.all(np.isfinite(out)):
        raise PlannerError(f"planner {key} returned non-finite velocities")
    return out


def observe_many(
    sims: Sequence[CrowdSim],
    rows: np.ndarray | None = None,
    max_neighbors: int | None = None,
    max_obstacles: int | None = None,
) -> Observation:
    """The observations of agents ``rows`` of every sim, stacked world-major in one call.

    Row ``b * len(rows) + r`` is agent ``rows[r]`` of ``sims[b]``: the concatenation of
    ``sim.rows_of(sim.observations(), rows, K, M)`` over the sims, bit for bit. ``K`` and
    ``M`` default to the sims' ``k_max`` / ``m_max``; the sims must share a layout (same
    scenario structure, see :func:`step_many`).
    """
    ref = _check_batch(sims)
    rows = ref._all_rows if rows is None else np.asarray(rows, dtype=np.int64)
    k = ref.k_max if max_neighbors is None else max_neighbors
    m = ref.m_max if max_obstacles is None else max_obstacles
    return _observe_rows(sims, _BatchState(sims), rows, ref.sensing_range[rows], k, m)


def planned_many(sims: Sequence[CrowdSim]) -> np.ndarray:
    """Desired velocities ``(B, A, 2)`` of every sim, one planner call per group for all.

    Equal, bit for bit, to stacking ``sim.planned(sim.observations())``: each group's
    observations are built for the whole batch at once (:func:`observe_batch`) and go to the
    planner of ``sims[0]``'s group, which therefore drives that group in every world. That is
    exact for stateless planners (ORCA, SFM); a stateful one must be given the batch's rows
    (``planner.reset(B * len(group.rows), dt)``) by the caller.
    """
    ref = _check_batch(sims)
    state = _BatchState(sims)
    desired = np.zeros((len(sims), ref.n_agents, 2))
    for g in ref.groups:
        if g.planner is None:
            continue
        obs = _observe_rows(sims, state, g.rows, g.sensing_range, g.max_neighbors, g.max_obstacles)
        out = call_planner(g.planner, obs, g.key)
        desired[:, g.rows] = out.reshape(len(sims), len(g.rows), 2)
    return desired


def step_many(sims: Sequence[CrowdSim], actions: np.ndarray | None = None) -> list[StepResult]:
    """Step every sim of a batch once: :func:`planned_many`, then one batched step.

    Each world ends where ``sim.step(desired)`` with its own ``planned`` velocities (and
    ``actions`` for its controlled agents) would take it, bit for bit, and gets the
    :class:`StepResult` that call would return.

    Args:
        sims: sims of one scenario structure (same agents, groups, sensing and controlled
            agents); a ``ValueError`` says when they differ.
        actions: ``(B, C, 2)`` desired velocities (m/s) of the ``C`` controlled agents of each
            sim, in ``sim.controlled`` order; ``None`` leaves them at zero.
    """
    desired = planned_many(sims)
    if actions is not None:
        controlled = sims[0].controlled
        actions = np.asarray(actions, dtype=float)
        if actions.shape != (len(sims), len(controlled), 2):
            raise ValueError(
                f"actions must be (B, C, 2) = ({len(sims)}, {len(controlled)}, 2), "
                f"got {actions.shape}"
            )
        desired[:, controlled] = actions
    return _step_sims(sims, desired)


def _unicycle(vel: np.ndarray, headings: np.ndarray, ref: CrowdSim) -> np.ndarray:
    """Turn unicycle robots' desired velocities into motion along their heading (in place).

    A unicycle turns toward the desired direction by at most ``max_turn_rate * dt`` and moves
    along its new heading at the desired speed times ``cos`` of the turn still missing (never
    backwards). Returns the new headings ``(B, U)`` (rad).
    """
    rows = ref._unicycle
    v = vel[:, rows]
    speed = np.hypot(v[..., 0], v[..., 1])
    theta = headings[:, rows]
    error = np.angle(np.exp(1j * (np.arctan2(v[..., 1], v[..., 0]) - theta)))  # wrapped
    turn = np.clip(error, -ref._turn_step, ref._turn_step)
    turn = np.where(speed > 1e-9, turn, 0.0)
    new = theta + turn
    forward = speed * np.maximum(np.cos(error - turn), 0.0)
    vel[:, rows, 0] = forward * np.cos(new)
    vel[:, rows, 1] = forward * np.sin(new)
    return np.angle(np.exp(1j * new))


def _step_sims(sims: Sequence[CrowdSim], desired: np.ndarray) -> list[StepResult]:
    """Step sim ``b`` with desired velocities ``desired[b]`` ``(A, 2)`` (m/s), for every ``b``.

    This is :meth:`CrowdSim.step` (a batch of one) and :func:`step_many`. pymunk and each
    episode's bookkeeping run world by world; the rest runs once for the whole batch, in
    compiled kernels that treat each world alone, so that a world's step is the same, bit for
    bit, whether it is stepped alone or in a batch.
    """
    ref = sims[0]
    n_b, n_r = len(sims), ref.n_robots
    if desired.shape != (n_b, ref.n_agents, 2):
        raise ValueError(
            f"desired velocities must be ({ref.n_agents}, 2) per world, got {desired.shape[1:]}"
        )
    tiny: float | np.float32 = _TINY32
    if desired.dtype != np.float32:
        desired = desired.astype(float, copy=False)  # as np.linalg.norm computes it
        tiny = 1e-12
    vel = np.empty(desired.shape)
    # v = v_des min(1, v_max / max(|v_des|, 1e-12)), |v_des| in the dtype it was given
    if not _clip_speed(desired, _stack([sim.v_max for sim in sims]), tiny, vel):
        raise ValueError("desired velocities must be finite")
    if ref._unicycle.size:
        turned = _unicycle(vel, _stack([sim.headings for sim in sims]), ref)
    was_active = ~_stack([sim.robot_done for sim in sims])
    traj = step_worlds([sim.world for sim in sims], vel)  # (B, substeps + 1, A, 2)
    for sim in sims:
        sim.t_step += 1
    positions = traj[:, -1]  # each world's positions now
    radii = _stack([sim.radii for sim in sims])
    goals = _stack([sim.goals for sim in sims])
    segments, n_segments = _stack_segments(sims)
    # swept: every substep's motion; step_end: the end positions alone (a motion of length 0)
    checked = traj if ref._swept else traj[:, [-1, -1]]
    d_human, d_wall, d_robot, d_goal = swept_distances_batch(
        checked,
        radii,
        ref._robot_rows,
        ref.is_robot,
        _stack([sim.world.active for sim in sims]),
        segments,
        n_segments,
        ref._wall_half,
        goals,
    )
    flags, dist_now, n_done = _robot_events(
        was_active, d_human, d_wall, d_robot, d_goal, radii, goals, positions
    )
    col_h, col_w, col_r, collision, success, terminated = flags
    for sim, pos in zip(sims, positions, strict=True):
        sim.robot_history.append(pos[:n_r].copy())
    terms = _batch_reward_terms(
        sims, d_human, collision, success, _stack([sim.dist_goal for sim in sims]), dist_now
    )
    rewards = np.where(was_active, terms["total"], 0.0)
    v = _stack([sim.world.velocities for sim in sims])
    # the heading follows the velocity while |v| > 1e-6 m/s
    headings = _headings(v, np.arctan2(v[..., 1], v[..., 0]), _stack([s.headings for s in sims]))
    if ref._unicycle.size:  # a unicycle's heading is its own, whatever contacts do to it
        headings[:, ref._unicycle] = turned
    arrived, n_arrived = _arrived(goals, positions, radii, n_r)
    # each world's rows of the batch arrays (views), then its bookkeeping
    per_world = zip(
        rewards,
        d_human,
        d_wall,
        d_robot,
        collision,
        col_h,
        col_w,
        col_r,
        success,
        terminated,
        was_active,
        dist_now,
        headings,
        arrived,
        n_done.tolist(),
        n_arrived.tolist(),
        strict=True,
    )
    term_rows = zip(*terms.values(), strict=True)
    results = []
    for sim, row, t in zip(sims, per_world, term_rows, strict=True):
        rew, d_h, d_w, d_r, col, c_h, c_w, c_r, succ, term, live, dist, heading, arr, *counts = row
        done, n_arr = counts
        sim.dist_goal = dist
        for r in np.flatnonzero(term) if done else ():
            sim.robot_done[r] = True
            sim.robot_time[r] = sim.time
            sim.robot_outcome[r] = "collision" if col[r] else "success"
            sim.world.deactivate(int(r))
        truncated = sim.t_step >= sim.max_steps
        if truncated:
            for r in np.flatnonzero(~sim.robot_done):
                sim.robot_done[r] = True
                sim.robot_time[r] = sim.time
                sim.robot_outcome[r] = "timeout"
        sim.headings = heading
        sim._flow(arr, n_arr)
        results.append(
            StepResult(
                rewards=rew,
                reward_terms=dict(zip(terms, t, strict=True)),
                d_human=d_h,
                d_wall=d_w,
                d_robot=d_r,
                collision=col,
                collision_human=c_h,
                collision_wall=c_w,
                collision_robot=c_r,
                success=succ,
                terminated=term,
                truncated=truncated,
                was_active=live,
            )
        )
    return results


def _batch_reward_terms(
    sims: Sequence[CrowdSim],
    d_human: np.ndarray,
    collision: np.ndarray,
    success: np.ndarray,
    dist_prev: np.ndarray,
    dist_now: np.ndarray,
) -> dict[str, np.ndarray]:
    """:func:`reward_terms` of every robot of the batch ``(B, R)`` in one call where it can.

    The curvature term needs each robot's last four positions: worlds that have them and
    worlds that do not yet (an episode's first steps) go in two calls.
    """
    spec = sims[0].scenario.reward
    n_b, n_r = d_human.shape
    ready = [spec.w_smooth > 0 and len(sim.robot_history) >= 4 for sim in sims]
    if all(ready) or not any(ready):
        last4 = None  # only the curvature term reads the last four positions
        if ready[0]:
            # (B, R, 4, 2): each world's last four (R, 2) robot positions
            last4 = np.concatenate([p for s in sims for p in s.robot_history[-4:]])
            last4 = np.ascontiguousarray(last4.reshape(n_b, 4, n_r, 2).transpose(0, 2, 1, 3))
        return reward_terms(spec, d_human, collision, success, dist_prev, dist_now, last4)
    terms: dict[str, np.ndarray] = {}
    for part in (np.flatnonzero(ready), np.flatnonzero(np.logical_not(ready))):
        rows = [sims[int(b)] for b in part]
        got = _batch_reward_terms(
            rows, d_human[part], collision[part], success[part], dist_prev[part], dist_now[part]
        )
        for k, v in got.items():
            terms.setdefault(k, np.empty((n_b, n_r)))[part] = v
    return terms


def _stack_segments(sims: Sequence[CrowdSim]) -> tuple[np.ndarray, np.ndarray]:
    """Every world's walls ``(B, S, 4)``, padded to the most walls, and each one's count."""
    worlds = [sim.world for sim in sims]
    counts = [w.segments.shape[0] for w in worlds]
    if min(counts) == max(counts):
        return _stack([w.segments for w in worlds]), np.array(counts, dtype=np.int64)
    segments = np.zeros((len(worlds), max(counts), 4))
    for b, w in enumerate(worlds):
        segments[b, : counts[b]] = w.segments
    return segments, np.array(counts, dtype=np.int64)


class _BatchState:
    """The stacked state arrays of a batch of sims, as :func:`observe_batch` takes them."""

    def __init__(self, sims: Sequence[CrowdSim]) -> None:
        worlds = [sim.world for sim in sims]
        self.positions = _stack([w.positions for w in worlds])
        self.velocities = _stack([w.velocities for w in worlds])
        self.goals = _stack([sim.goals for sim in sims])
        self.v_max = _stack([sim.v_max for sim in sims])
        self.headings = _stack([sim.headings for sim in sims])
        self.radii = _stack([sim.radii for sim in sims])
        self.active = _stack([w.active for w in worlds])
        self.segments, self.n_segments = _stack_segments(sims)


def _observe_rows(
    sims: Sequence[CrowdSim],
    state: _BatchState,
    rows: np.ndarray,
    sensing_range: np.ndarray,
    k: int,
    m: int,
) -> Observation:
    ref = sims[0]
    return observe_batch(
        state.positions,
        state.velocities,
        state.goals,
        state.v_max,
        state.headings,
        state.radii,
        rows,
        sensing_range,
        k,
        sees_robots=ref.sees_robots[rows],
        is_robot=ref.is_robot,
        active=state.active,
        segments=state.segments,
        n_segments=state.n_segments,
        max_obstacles=m,
        extent=ref.extent,
    )


def _check_batch(sims: Sequence[CrowdSim]) -> CrowdSim:
    """``sims[0]``, once every sim is known to share its layout."""
    if not sims:
        raise ValueError("a batch needs at least one sim")
    ref = sims[0]
    for b, sim in enumerate(sims):
        if sim._batch_layout is not ref._batch_layout:
            raise ValueError(
                f"sims[{b}] does not share sims[0]'s agents, groups, sensing and controlled "
                "agents: only sims of one scenario structure can be stepped as a batch"
            )
    return ref


def _sensing(wants: Sensing, asked: tuple, robot: bool, others: int) -> tuple[float, int, int]:
    """Range, K and M of one agent from what the scenario asks and its planner wants.

    A robot always senses within its own range (docs/definitions.md section 1: 5 m), taking
    K and M from its planner where the planner says; a human takes the scenario's values
    where given, else its planner's (ORCA: its neighbour distance), else the module
    defaults: 5 m, and every one of the ``others`` agents of the scene as a neighbour (as
    CrowdSim's humans observe the whole crowd).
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
        int(_first(k, wants.max_neighbors, others)),
        int(_first(m, wants.max_obstacles, DEFAULT_MAX_OBSTACLES)),
    )


def _first(*values: float | int | None) -> float | int:
    for v in values:
        if v is not None:
            return v
    raise ValueError("no value")


def _selector(rows: np.ndarray) -> slice | np.ndarray:
    """``rows`` as a slice when they are consecutive, else the index array itself."""
    if len(rows) and np.array_equal(rows, np.arange(rows[0], rows[0] + len(rows))):
        return slice(int(rows[0]), int(rows[0]) + len(rows))
    return rows


def _sliced(obs: Observation, rows: slice, k: int, m: int) -> Observation:
    """:meth:`CrowdSim.rows_of` for consecutive rows, as views."""
    out = {}
    for key, value in obs.items():
        if key.startswith("neighbor_"):
            out[key] = value[rows, :k]
        elif key.startswith("obstacle_"):
            out[key] = value[rows, :m]
        else:
            out[key] = value[rows]
    return out


_TINY32 = np.float32(1e-12)  # np.maximum(speed, 1e-12) of a float32 speed, in float32


@nb.njit(cache=True)
def _clip_speed(desired, v_max, tiny, out):  # pragma: no cover - compiled
    """Write ``desired`` ``(B, A, 2)`` clipped to ``v_max`` into ``out``.

    Returns ``False`` (writing nothing) if a value is not finite. The arithmetic is
    ``np.linalg.norm`` / ``np.maximum`` / ``np.minimum``'s, in their order and dtypes, so the
    result is the one the vectorised expression gives.
    """
    n_b, n_a = desired.shape[:2]
    for b in range(n_b):
        for i in range(n_a):
            if not (np.isfinite(desired[b, i, 0]) and np.isfinite(desired[b, i, 1])):
                return False
    for b in range(n_b):
        for i in range(n_a):
            dx = desired[b, i, 0]
            dy = desired[b, i, 1]
            speed = np.sqrt(dx * dx + dy * dy)
            if speed == np.inf:  # dx * dx overflowed: the direction, scaled first, at v_max
                m = max(abs(dx), abs(dy))
                norm = np.sqrt((dx / m) * (dx / m) + (dy / m) * (dy / m))
                out[b, i, 0] = dx / m / norm * v_max[b, i]
                out[b, i, 1] = dy / m / norm * v_max[b, i]
                continue
            floor = speed if speed > tiny else tiny
            q = v_max[b, i] / floor
            scale = q if q < 1.0 else 1.0
            out[b, i, 0] = dx * scale
            out[b, i, 1] = dy * scale
    return True


@nb.njit(cache=True)
def _robot_events(
    was_active, d_human, d_wall, d_robot, d_goal, radii, goals, positions
):  # pragma: no cover - compiled
    """The events of each robot's step ``(B, R)``, from its swept distances (m).

    Returns ``flags`` ``(6, B, R)``: collision with a human, a wall, a robot, any collision,
    success, terminated; the distance from each robot's centre to its goal now ``(B, R)``
    (m); and how many robots terminated in each world ``(B,)``.
    """
    n_b, n_r = was_active.shape
    flags = np.zeros((6, n_b, n_r), np.bool_)
    dist_now = np.empty((n_b, n_r))
    n_done = np.zeros(n_b, np.int64)
    for b in range(n_b):
        for r in range(n_r):
            live = was_active[b, r]
            col_h = live and d_human[b, r] < 0
            col_w = live and d_wall[b, r] < 0
            col_r = live and d_robot[b, r] < 0
            collision = col_h or col_w or col_r
            # reached: centre within the robot radius of the goal at some time of the step
            success = live and not collision and d_goal[b, r] <= radii[b, r]
            flags[0, b, r] = col_h
            flags[1, b, r] = col_w
            flags[2, b, r] = col_r
            flags[3, b, r] = collision
            flags[4, b, r] = success
            flags[5, b, r] = collision or success
            n_done[b] += collision or success
            dx = goals[b, r, 0] - positions[b, r, 0]
            dy = goals[b, r, 1] - positions[b, r, 1]
            dist_now[b, r] = np.sqrt(dx * dx + dy * dy)
    return flags, dist_now, n_done


@nb.njit(cache=True)
def _headings(v, angle, headings):  # pragma: no cover - compiled
    """``angle`` ``(B, A)`` where the speed exceeds 1e-6 m/s, else the previous heading (rad)."""
    out = np.empty(headings.shape)
    for b in range(v.shape[0]):
        for i in range(v.shape[1]):
            moving = np.sqrt(v[b, i, 0] * v[b, i, 0] + v[b, i, 1] * v[b, i, 1]) > 1e-6
            out[b, i] = angle[b, i] if moving else headings[b, i]
    return out


@nb.njit(cache=True)
def _arrived(goals, positions, radii, first):  # pragma: no cover - compiled
    """Which agents ``first ..`` of each world are within their radius of their goal.

    Returns ``(B, A - first)`` flags and their count in each world ``(B,)``.
    """
    n_b, n_a = radii.shape
    out = np.empty((n_b, n_a - first), np.bool_)
    count = np.zeros(n_b, np.int64)
    for b in range(n_b):
        for i in range(first, n_a):
            dx = goals[b, i, 0] - positions[b, i, 0]
            dy = goals[b, i, 1] - positions[b, i, 1]
            out[b, i - first] = np.sqrt(dx * dx + dy * dy) <= radii[b, i]
            count[b] += out[b, i - first]
    return out, count
