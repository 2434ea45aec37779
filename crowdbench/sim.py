"""Crowd worlds stepped as arrays: dynamics, sensing, rewards and episode rules.

They are those of docs/definitions.md §1-2 and §5.

A :class:`CrowdBatch` is ``B`` worlds of one scenario: it owns their ``(B, A, ...)`` state
(:class:`crowdbench.batch_state.BatchState`), their pymunk spaces and one set of planners
(:class:`crowdbench.scene.Scene`), each planner called once per step for every world. A
:class:`CrowdSim` is one world of a batch; ``CrowdSim(scenario)`` is a batch of one. The
PettingZoo env and the suite runner step one; the training VecEnv steps many
(:func:`step_many`), and a batch step gives every world what stepping it alone would, bit for
bit. Agents are indexed in the scenario's order: robots first, then humans.

A step:
1. :meth:`CrowdBatch.observe` builds the observations in one compiled call;
2. the planners (or the user) choose desired velocities; :meth:`CrowdBatch.planned` runs the
   planners of the agents the batch drives itself, one call per planner;
3. :meth:`CrowdBatch.step` clips each velocity to ``v_max`` (a unicycle turns toward it),
   steps the worlds in one compiled call, detects events over the whole step, computes
   rewards and applies the crowd's continuous flow; Python looks only at the worlds where
   a robot finished, the time ran out or the flow has work.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from crowdbench.batch_state import BatchState
from crowdbench.events import BatchStep, StepResult, batch_reward_terms, step_events
from crowdbench.groups import Group, PlannerError, call_planner
from crowdbench.kinematics import clip_speed, unicycle_motion
from crowdbench.layouts import Crowd
from crowdbench.observation import observe_worlds, rows_index, take
from crowdbench.planner import Observation, Planner
from crowdbench.scenario import Episode, Scenario
from crowdbench.scene import Scene
from crowdbench.swept import swept_distances_batch
from crowdbench.world import BodyArrays, World, step_bodies

__all__ = [
    "CrowdBatch",
    "CrowdSim",
    "PlannerError",
    "StepResult",
    "observe_many",
    "planned_many",
    "step_many",
]


class CrowdBatch:
    """``size`` worlds of one scenario, stepped together (see the module docstring)."""

    def __init__(
        self,
        scenario: Scenario,
        size: int = 1,
        robot_planner: Planner | None = None,
        controlled: Sequence[int] = (),
    ) -> None:
        """Set up the worlds and the planner groups; :meth:`reset` starts each world.

        Args:
            scenario: the validated suite.
            size: number of worlds ``B``.
            robot_planner: drives every robot whose scenario entry names no planner, in
                every world (its rows are world-major: world ``b``'s are ``b * n .. b * n + n``).
            controlled: indices of agents whose velocities the caller gives to :meth:`step`.
        """
        if size < 1:
            raise ValueError(f"a batch needs at least one world, got {size}")
        self._setup(Scene(scenario, robot_planner, controlled), size)
        for b in range(size):
            self.worlds.append(
                World(scenario.world, self.scene.n_agents, self.scene.is_robot, self.bodies, b)
            )
        self.sims.extend(CrowdSim.world_of(self, b) for b in range(size))

    def _setup(self, scene: Scene, size: int) -> None:
        self.scene = scene
        self.size = size
        self.state = BatchState.zeros(size, scene.n_agents, scene.n_robots)
        self.worlds: list[World] = []
        self.episodes: list[Episode | None] = [None] * size
        self.flow_rngs: list[np.random.Generator | None] = [None] * size
        self.outcomes: list[list[str | None]] = [[None] * scene.n_robots for _ in range(size)]
        self.sims: list[CrowdSim] = []
        self._t_bound = 0  # at least the largest step count of any world

    @property
    def bodies(self) -> BodyArrays:
        """The worlds' bodies (:class:`crowdbench.world.BodyArrays`)."""
        return self.state.bodies

    @classmethod
    def join(cls, sims: Sequence[CrowdSim]) -> CrowdBatch:
        """The batch whose worlds are ``sims``, in order: theirs, or one they now join.

        Sims that are each a batch of one (``CrowdSim(scenario)``) of one scenario structure
        become the worlds of a new batch, their state moved into its arrays: they play on as
        they would have alone, and ``sims[0]``'s planners drive every world.
        """
        if not sims:
            raise ValueError("a batch needs at least one sim")
        first = sims[0]._batch
        if first.sims == list(sims):
            return first
        if len({id(s) for s in sims}) != len(sims):
            raise ValueError("a sim can be only one world of a batch")
        for b, sim in enumerate(sims):
            if sim._batch.scene.key != first.scene.key:
                raise ValueError(
                    f"sims[{b}] does not share sims[0]'s agents, groups, sensing and controlled "
                    "agents: only sims of one scenario structure can be stepped as a batch"
                )
            if sim._batch.size != 1:
                raise ValueError(
                    f"sims[{b}] is a world of a batch of {sim._batch.size}: step a batch's worlds "
                    "together, in order (CrowdBatch.sims)"
                )
        batch = cls.__new__(cls)
        batch._setup(first.scene, len(sims))
        for b, sim in enumerate(sims):
            old = sim._batch
            batch.state.copy_world(b, old.state, 0)
            old.worlds[0].move_to(batch.state.bodies, b)
            batch.worlds.append(old.worlds[0])
            batch.episodes[b] = old.episodes[0]
            batch.flow_rngs[b] = old.flow_rngs[0]
            batch.outcomes[b] = old.outcomes[0]
            sim._bind(batch, b)
        batch.sims = list(sims)
        batch._t_bound = int(batch.state.t_step.max())
        return batch

    def reset(self, b: int, seed: int, k: int) -> None:
        """Start world ``b`` on episode ``k`` of ``seed``, a pure function of ``(seed, k)``.

        docs/definitions.md §2. The planners are not reset (:meth:`reset_planners`).
        """
        sc, st = self.scene, self.state
        ep = sc.scenario.episode(seed, k)
        self.episodes[b] = ep
        self.worlds[b].reset(ep.positions, ep.radii, ep.segments)
        st.radii[b] = ep.radii
        st.goals[b] = ep.goals
        st.v_max[b] = ep.v_max
        to_goal = st.goals[b] - ep.positions
        st.headings[b] = np.arctan2(to_goal[:, 1], to_goal[:, 0])
        self.flow_rngs[b] = np.random.default_rng(ep.flow_seed)
        st.t_step[b] = 0
        st.robot_done[b] = False
        st.robot_time[b] = np.nan
        self.outcomes[b][:] = [None] * sc.n_robots
        st.history[b, 0] = ep.positions[: sc.n_robots]
        st.dist_goal[b] = np.linalg.norm(to_goal[: sc.n_robots], axis=1)

    def reset_planners(self) -> None:
        """``Planner.reset`` of every group, for its rows in every world of the batch."""
        for g in self.scene.groups:
            if g.planner is not None:
                g.planner.reset(self.size * len(g.rows), self.scene.dt)

    def observe(
        self,
        rows: np.ndarray | None = None,
        max_neighbors: int | None = None,
        max_obstacles: int | None = None,
        worlds: slice | None = None,
    ) -> Observation:
        """The observations of agents ``rows`` (default: all) of ``worlds`` (default: all).

        World-major: row ``b * len(rows) + r`` is agent ``rows[r]`` of world ``b``. ``K`` and
        ``M`` default to the most any group observes.
        """
        sc = self.scene
        st = self.state if worlds is None else self.state.select(worlds)
        observers, sensing, sees_robots, is_robot = sc.observers(
            None if rows is None else np.asarray(rows, dtype=np.int64), st.t_step.shape[0]
        )
        bodies = st.bodies
        return observe_worlds(
            bodies.positions,
            bodies.velocities,
            st.goals,
            st.v_max,
            st.headings,
            st.radii,
            observers,
            sensing,
            sees_robots,
            is_robot,
            bodies.active,
            bodies.segments,
            bodies.n_segments,
            sc.k_max if max_neighbors is None else max_neighbors,
            sc.m_max if max_obstacles is None else max_obstacles,
            sc.extent,
        )

    def planned(self, obs: Observation | None = None, worlds: slice | None = None) -> np.ndarray:
        """Desired velocities ``(B, A, 2)`` of the agents the batch drives (zeros elsewhere).

        One call per planner for its agents of every world. ``obs``: the observation of
        every agent of a one-world selection, whose rows a group's planner then gets as
        views (a planner must not write into its observation); otherwise each group's
        observations are built for it.
        """
        sc = self.scene
        n = self.size if worlds is None else worlds.stop - worlds.start
        vel = np.zeros((n, sc.n_agents, 2))
        for g, index, sel in zip(sc.groups, sc.group_index, sc.selectors, strict=True):
            if g.planner is None:
                continue
            if obs is not None and n == 1:
                group_obs = take(obs, index)
            else:
                group_obs = self.observe(g.rows, g.max_neighbors, g.max_obstacles, worlds)
            out = call_planner(g.planner, group_obs, g.key)
            vel[:, sel] = out.reshape(n, len(g.rows), 2)
        return vel

    def step(self, desired: np.ndarray, worlds: slice | None = None) -> BatchStep:
        """Advance ``worlds`` (default: all) one control step with ``desired`` ``(B, A, 2)`` m/s.

        ``desired`` float32 is clipped in float32 (as ``np.linalg.norm`` of it computes);
        any other dtype in float64.
        """
        sc = self.scene
        n_a = sc.n_agents
        if self._t_bound + 2 > self.state.history.shape[1]:  # room for one more position
            self._t_bound = int(self.state.t_step.max())
            self.state.make_room(self._t_bound + 2)
        self._t_bound += 1  # no world's step count exceeds it
        st = self.state if worlds is None else self.state.select(worlds)
        n_b = st.t_step.shape[0]
        if desired.shape != (n_b, n_a, 2):
            raise ValueError(
                f"desired velocities must be ({n_a}, 2) per world, got {desired.shape[1:]}"
            )
        if desired.dtype != np.float32:
            desired = desired.astype(float, copy=False)  # as np.linalg.norm computes it
        vel = np.empty(desired.shape)
        # v = v_des min(1, v_max / max(|v_des|, 1e-12)), |v_des| in the dtype it was given
        if not clip_speed(desired, st.v_max, vel):
            raise ValueError("desired velocities must be finite")
        if sc.unicycles.size:
            turned = unicycle_motion(vel, st.headings, sc.unicycles, sc.turn_step)
        was_active = ~st.robot_done
        bodies = st.bodies
        traj = step_bodies(bodies, vel, sc.substep, sc.substeps)  # (B, substeps + 1, A, 2)
        # swept: every substep's motion; step_end: the end positions alone (a motion of length 0)
        d = swept_distances_batch(
            traj if sc.swept else traj[:, [-1, -1]],
            st.radii,
            sc.robot_rows,
            sc.is_robot,
            bodies.active,
            bodies.segments,
            bodies.n_segments,
            sc.wall_half,
            st.goals,
        )
        v = bodies.velocities
        flags, dist_now, arrived, n_arrived, truncated, attention, n_attention = step_events(
            was_active,
            d,
            st.radii,
            st.goals,
            bodies.positions,
            v,
            np.arctan2(v[..., 1], v[..., 0]),
            st.headings,
            st.t_step,
            sc.dt,
            st.robot_done,
            st.robot_time,
            st.history,
            sc.max_steps,
            sc.flow_enabled,
            sc.switch_period,
        )
        terms = batch_reward_terms(sc.reward, st, d[0], flags[3], flags[4], dist_now)
        st.dist_goal[:] = dist_now
        if sc.unicycles.size:  # a unicycle's heading is its own, whatever contacts do to it
            st.headings[:, sc.unicycles] = turned
        if n_attention:
            first = 0 if worlds is None else worlds.start
            for b in np.flatnonzero(attention).tolist():
                self._finish(first + b, flags[:, b], bool(truncated[b]))
                self._flow(first + b, arrived[b], int(n_arrived[b]))
        return BatchStep(
            rewards=np.where(was_active, terms["total"], 0.0),
            reward_terms=terms,
            distances=d[:3],
            flags=flags,
            truncated=truncated,
            was_active=was_active,
        )

    def _finish(self, b: int, flags: np.ndarray, truncated: bool) -> None:
        """World ``b``'s robots that finished: their outcome, and out of the world."""
        st, outcome = self.state, self.outcomes[b]
        for r in np.flatnonzero(flags[5]).tolist():
            outcome[r] = "collision" if flags[3, r] else "success"
            self.worlds[b].deactivate(r)
        if truncated:
            for r in np.flatnonzero(~st.robot_done[b]).tolist():
                st.robot_done[b, r] = True
                st.robot_time[b, r] = int(st.t_step[b]) * self.scene.dt
                outcome[r] = "timeout"

    def _flow(self, b: int, arrived: np.ndarray, n_arrived: int) -> None:
        """Continuous flow of world ``b`` (docs/definitions.md section 2), in CrowdSim's order.

        Every switch period each human, with probability ``switch_prob``, gets a new goal
        (:meth:`Layout.new_goal`); then every human within its radius of its goal, the goal
        it has now, gets a new goal or is replaced by a freshly placed human
        (``flow.on_arrival``). ``arrived``: ``(H,)`` which humans were within their radius of
        their goal before the switch.
        """
        sc = self.scene
        flow = sc.scenario.flow
        if not flow.enabled:
            return
        switch = int(self.state.t_step[b]) % sc.switch_period == 0
        if not switch and not n_arrived:
            return
        n_r = sc.n_robots
        crowd = self._crowd(b)
        layout = sc.scenario.layout
        rng = self.flow_rngs[b]
        assert rng is not None
        goals, headings, world = self.state.goals[b], self.state.headings[b], self.worlds[b]
        arrived = np.array(arrived, dtype=bool)
        if switch:
            # one draw per human at every switch time, whatever the state: the stream of draws
            # never depends on what the robot did
            switching = rng.random(len(arrived)) < flow.switch_prob
            for j in np.flatnonzero(switching):
                goals[n_r + j] = layout.new_goal(rng, crowd, int(j))
                arrived[j] = np.hypot(*(crowd.goals[j] - crowd.positions[j])) <= crowd.radii[j]
        for j in np.flatnonzero(arrived):
            if flow.on_arrival == "respawn":
                placed = layout.respawn(rng, crowd, int(j))
                if placed is None:  # no clear place now: it tries again at the next step
                    continue
                start, goal = placed
                world.place(n_r + int(j), start)
                goals[n_r + j] = goal
                headings[n_r + j] = np.arctan2(goal[1] - start[1], goal[0] - start[0])
            else:
                goals[n_r + j] = layout.new_goal(rng, crowd, int(j))

    def _crowd(self, b: int) -> Crowd:
        """World ``b``'s humans and its robots' ends, as the layout's flow rules read them."""
        n_r = self.scene.n_robots
        ep = self.episodes[b]
        assert ep is not None
        st, world = self.state, self.worlds[b]
        return Crowd(
            positions=world.positions[n_r:],
            goals=st.goals[b, n_r:],
            radii=st.radii[b, n_r:],
            v_pref=st.v_max[b, n_r:],
            fixed=np.concatenate([ep.positions[:n_r], ep.goals[:n_r]]),
            fixed_r=np.concatenate([ep.radii[:n_r], ep.radii[:n_r]]),
            walls=world.segments,
        )


class CrowdSim:
    """One world of a :class:`CrowdBatch`; ``CrowdSim(scenario, ...)`` is a batch of one.

    Its arrays (:attr:`positions`, :attr:`goals`, ...) are views of the batch's rows: what is
    written there is written into the batch.
    """

    def __init__(
        self,
        scenario: Scenario,
        robot_planner: Planner | None = None,
        controlled: Sequence[int] = (),
    ) -> None:
        """Set up the world and the planner groups (see :class:`CrowdBatch`)."""
        batch = CrowdBatch(scenario, 1, robot_planner, controlled)
        self._bind(batch, 0)
        batch.sims[0] = self

    @classmethod
    def world_of(cls, batch: CrowdBatch, b: int) -> CrowdSim:
        """World ``b`` of ``batch``."""
        sim = cls.__new__(cls)
        sim._bind(batch, b)
        return sim

    def _bind(self, batch: CrowdBatch, b: int) -> None:
        sc = batch.scene
        self._batch, self._b = batch, b
        self._sel = None if batch.size == 1 else slice(b, b + 1)  # its rows of the batch
        self.scene = sc
        self.scenario = sc.scenario
        self.n_robots, self.n_agents = sc.n_robots, sc.n_agents
        self.is_robot, self.controlled = sc.is_robot, sc.controlled
        self.dt, self.max_steps, self.extent = sc.dt, sc.max_steps, sc.extent
        self.robot_planner, self.groups = sc.robot_planner, sc.groups
        self.k_max, self.m_max = sc.k_max, sc.m_max
        self.sensing_range, self.sees_robots, self.shapes = (
            sc.sensing_range,
            sc.sees_robots,
            sc.shapes,
        )
        self.world = batch.worlds[b]
        self.robot_outcome = batch.outcomes[b]

    @property
    def batch(self) -> CrowdBatch:
        """The batch this world belongs to."""
        return self._batch

    def reset(self, seed: int, k: int, reset_planners: bool = True) -> None:
        """Start episode ``k`` of ``seed``, a pure function of ``(seed, k)``.

        docs/definitions.md §2. ``reset_planners`` resets every group's planner for this
        world's rows alone.
        """
        self._batch.reset(self._b, seed, k)
        if reset_planners:
            for g in self.groups:
                if g.planner is not None:
                    g.planner.reset(len(g.rows), self.dt)

    @property
    def episode(self) -> Episode | None:
        """The episode being played."""
        return self._batch.episodes[self._b]

    @property
    def flow_rng(self) -> np.random.Generator | None:
        """The random stream of the crowd's flow in this episode."""
        return self._batch.flow_rngs[self._b]

    @property
    def positions(self) -> np.ndarray:
        """Agent positions ``(A, 2)`` (m), as the pymunk space holds them."""
        return self._batch.state.bodies.positions[self._b]

    @property
    def velocities(self) -> np.ndarray:
        """Agent velocities ``(A, 2)`` (m/s), after the last step's contacts."""
        return self._batch.state.bodies.velocities[self._b]

    @property
    def goals(self) -> np.ndarray:
        """Agent goals ``(A, 2)`` (m)."""
        return self._batch.state.goals[self._b]

    @property
    def v_max(self) -> np.ndarray:
        """Agent speed limits ``(A,)`` (m/s)."""
        return self._batch.state.v_max[self._b]

    @property
    def headings(self) -> np.ndarray:
        """Agent headings ``(A,)`` (rad): the direction of the last non-zero velocity."""
        return self._batch.state.headings[self._b]

    @property
    def radii(self) -> np.ndarray:
        """Agent radii ``(A,)`` (m)."""
        return self._batch.state.radii[self._b]

    @property
    def robot_done(self) -> np.ndarray:
        """``(R,)`` which robots finished."""
        return self._batch.state.robot_done[self._b]

    @property
    def robot_time(self) -> np.ndarray:
        """``(R,)`` when each robot finished (s; NaN while it runs)."""
        return self._batch.state.robot_time[self._b]

    @property
    def dist_goal(self) -> np.ndarray:
        """``(R,)`` each robot's distance to its goal (m)."""
        return self._batch.state.dist_goal[self._b]

    @property
    def robot_history(self) -> list[np.ndarray]:
        """Each robot's positions ``(R, 2)`` after every step so far, the start first (m)."""
        st = self._batch.state
        return list(st.history[self._b, : int(st.t_step[self._b]) + 1].copy())

    @property
    def t_step(self) -> int:
        """Steps since the episode started."""
        return int(self._batch.state.t_step[self._b])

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
        return self._batch.observe(worlds=self._sel)

    @staticmethod
    def rows_of(obs: Observation, rows: np.ndarray, k: int, m: int) -> Observation:
        """The observations of ``rows`` with ``k`` neighbour and ``m`` obstacle rows."""
        return take(obs, rows_index(np.asarray(rows), k, m))

    def group_observation(self, obs: Observation, group: Group) -> Observation:
        """The stacked observation a group's planner receives.

        For a group of consecutive rows (every group the scenario builds) the arrays are
        views of ``obs``: a planner must not write into its observation.
        """
        for g, index in zip(self.groups, self.scene.group_index, strict=True):
            if g is group:
                return take(obs, index)
        return self.rows_of(obs, group.rows, group.max_neighbors, group.max_obstacles)

    def planned(self, obs: Observation) -> np.ndarray:
        """Desired velocities ``(A, 2)`` of the agents the sim drives (zeros elsewhere)."""
        return self._batch.planned(obs, self._sel)[0]

    def step(self, desired: np.ndarray) -> StepResult:
        """Advance one control step with desired velocities ``(A, 2)`` (m/s)."""
        return self._batch.step(np.asarray(desired)[None], self._sel).world(0)

    def planner_params(self) -> dict[str, dict]:
        """Parameters of every planner in the scene, by group key."""
        return self.scene.planner_params()


def observe_many(
    sims: Sequence[CrowdSim],
    rows: np.ndarray | None = None,
    max_neighbors: int | None = None,
    max_obstacles: int | None = None,
) -> Observation:
    """The observations of agents ``rows`` of every sim, stacked world-major in one call.

    Row ``b * len(rows) + r`` is agent ``rows[r]`` of ``sims[b]``: the concatenation of
    ``sim.rows_of(sim.observations(), rows, K, M)`` over the sims, bit for bit. ``K`` and
    ``M`` default to the sims' ``k_max`` / ``m_max``. The sims become one batch's worlds
    (:meth:`CrowdBatch.join`).
    """
    return CrowdBatch.join(sims).observe(rows, max_neighbors, max_obstacles)


def planned_many(sims: Sequence[CrowdSim]) -> np.ndarray:
    """Desired velocities ``(B, A, 2)`` of every sim, one planner call per group for all.

    Equal, bit for bit, to stacking ``sim.planned(sim.observations())`` for stateless planners
    (ORCA, SFM): the batch's planners drive every world; a stateful one must be given the
    batch's rows (``planner.reset(B * len(group.rows), dt)``) by the caller.
    """
    return CrowdBatch.join(sims).planned()


def step_many(sims: Sequence[CrowdSim], actions: np.ndarray | None = None) -> list[StepResult]:
    """Step every sim of a batch once: :func:`planned_many`, then one batched step.

    Each world ends where ``sim.step(desired)`` with its own ``planned`` velocities (and
    ``actions`` for its controlled agents) would take it, bit for bit, and gets the
    :class:`StepResult` that call would return.

    Args:
        sims: a batch's worlds (:attr:`CrowdBatch.sims`), or sims of one scenario structure
            (same agents, groups, sensing and controlled agents), which become one batch's
            worlds (:meth:`CrowdBatch.join`); a ``ValueError`` says when they differ.
        actions: ``(B, C, 2)`` desired velocities (m/s) of the ``C`` controlled agents of each
            sim, in ``sim.controlled`` order; ``None`` leaves them at zero.
    """
    batch = CrowdBatch.join(sims)
    desired = batch.planned()
    if actions is not None:
        controlled = batch.scene.controlled
        actions = np.asarray(actions, dtype=float)
        if actions.shape != (len(sims), len(controlled), 2):
            raise ValueError(
                f"actions must be (B, C, 2) = ({len(sims)}, {len(controlled)}, 2), "
                f"got {actions.shape}"
            )
        desired[:, controlled] = actions
    return batch.step(desired).worlds()
