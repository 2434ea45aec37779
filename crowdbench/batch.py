"""``B`` crowd worlds of one scenario, stepped as arrays: dynamics, sensing, rewards, rules.

They are those of docs/definitions.md §1-2 and §5. A :class:`CrowdBatch` owns its worlds'
``(B, A, ...)`` state (:class:`crowdbench.batch_state.BatchState`), their pymunk spaces and one
set of planners (:class:`crowdbench.scene.Scene`), each planner called once per step for every
world; one world is a batch of one (:class:`crowdbench.sim.CrowdSim` is a view of a world).
A batch step gives every world what stepping it alone would, bit for bit. Agents are indexed
in the scenario's order: robots first, then humans.

A step:
1. :meth:`CrowdBatch.observe` builds the observations in one compiled call;
2. the planners (or the user) choose desired velocities; :meth:`CrowdBatch.planned` runs the
   planners of the agents the batch drives itself, one call per planner;
3. :meth:`CrowdBatch.step` clips each velocity to ``v_max`` (a unicycle turns toward it),
   steps the worlds in one compiled call, detects events over the whole step
   (:mod:`crowdbench.events`), computes rewards and applies the crowd's continuous flow
   (:mod:`crowdbench.flow`); Python looks only at the worlds where a robot finished, the
   time ran out or the flow has work.

Every method that takes ``worlds`` (a slice ``b0:b1`` of consecutive worlds) works on those
worlds' rows alone; ``None`` means all.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from crowdbench.batch_state import BatchState
from crowdbench.events import BatchStep, batch_reward_terms, step_events
from crowdbench.flow import apply_flow, crowd_of, robot_ends, with_robots
from crowdbench.groups import call_planner
from crowdbench.kinematics import clip_speed, unicycle_motion
from crowdbench.observation import observe_worlds, take
from crowdbench.planner import Observation, Planner
from crowdbench.scenario import Episode, Scenario
from crowdbench.scene import Scene
from crowdbench.swept import swept_batch_kernel
from crowdbench.world import BodyArrays, World, step_bodies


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

    def _setup(self, scene: Scene, size: int) -> None:
        self.scene = scene
        self.size = size
        self.state = BatchState.zeros(size, scene.n_agents, scene.n_robots)
        self.worlds: list[World] = []
        self.episodes: list[Episode | None] = [None] * size
        self.flow_rngs: list[np.random.Generator | None] = [None] * size
        self.robot_ends: list[tuple[np.ndarray, np.ndarray] | None] = [None] * size
        self.outcomes: list[list[str | None]] = [[None] * scene.n_robots for _ in range(size)]
        self._t_bound = 0  # at least the largest step count of any world

    @property
    def bodies(self) -> BodyArrays:
        """The worlds' bodies (:class:`crowdbench.world.BodyArrays`)."""
        return self.state.bodies

    @classmethod
    def merge(cls, batches: Sequence[CrowdBatch]) -> CrowdBatch:
        """One batch of the worlds of ``batches``, each a batch of one of one scene structure.

        Their state moves into the new batch's arrays and their pymunk spaces with it: each
        world plays on as it would have alone, and ``batches[0]``'s planners drive them all.
        The batches given are spent (see :func:`crowdbench.sim.step_many`, which checks).
        """
        first = batches[0]
        batch = cls.__new__(cls)
        batch._setup(first.scene, len(batches))
        for b, old in enumerate(batches):
            assert old.size == 1 and old.scene.key == first.scene.key
            batch.state.copy_world(b, old.state, 0)
            old.worlds[0].move_to(batch.state.bodies, b)
            batch.worlds.append(old.worlds[0])
            batch.episodes[b] = old.episodes[0]
            batch.flow_rngs[b] = old.flow_rngs[0]
            batch.robot_ends[b] = old.robot_ends[0]
            batch.outcomes[b] = old.outcomes[0]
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
        self.robot_ends[b] = robot_ends(ep, sc.n_robots)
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
        if obs is not None and n == 1:
            one = vel[0]
            for planner, g, index, sel in sc.driven:
                one[sel] = call_planner(planner, take(obs, index), g.key)
            return vel
        for planner, g, _, sel in sc.driven:
            group_obs = self.observe(g.rows, g.max_neighbors, g.max_obstacles, worlds)
            out = call_planner(planner, group_obs, g.key)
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
        bodies = st.bodies
        traj = step_bodies(bodies, vel, sc.substep, sc.substeps)  # (B, substeps + 1, A, 2)
        # swept: every substep's motion; step_end: the end positions alone (a motion of length 0)
        d = swept_batch_kernel(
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
        n_r = sc.n_robots
        flags = np.zeros((7, n_b, n_r), np.bool_)
        dist_now = np.empty((n_b, n_r))
        arrived = np.zeros((n_b, n_a - n_r), np.bool_)
        world = np.zeros((3, n_b), np.bool_)
        n_attention = step_events(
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
            flags,
            dist_now,
            arrived,
            world,
        )
        terms = batch_reward_terms(sc.reward, st, d[0], flags[3], flags[4], dist_now)
        st.dist_goal[:] = dist_now
        if sc.unicycles.size:  # a unicycle's heading is its own, whatever contacts do to it
            st.headings[:, sc.unicycles] = turned
        if n_attention:
            first = 0 if worlds is None else worlds.start
            for b in np.flatnonzero(world[2]).tolist():
                self._finish(first + b, flags[:, b], bool(world[1, b]))
                self._flow(first + b, arrived[b], bool(world[0, b]))
        return BatchStep(
            rewards=np.where(flags[6], terms["total"], 0.0),
            reward_terms=terms,
            distances=d[:3],
            flags=flags,
            truncated=world[1],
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

    def _flow(self, b: int, arrived: np.ndarray, any_arrived: bool) -> None:
        """The crowd's continuous flow in world ``b`` (:mod:`crowdbench.flow`)."""
        sc, st = self.scene, self.state
        if not sc.flow_enabled:
            return
        switch = int(st.t_step[b]) % sc.switch_period == 0
        if not switch and not any_arrived:
            return
        ends, rng, world = self.robot_ends[b], self.flow_rngs[b], self.worlds[b]
        assert ends is not None and rng is not None
        if sc.scenario.flow.clear_of == "robots":
            ends = with_robots(ends, world, st.radii[b], sc.n_robots)
        crowd = crowd_of(world, st.goals[b], st.radii[b], st.v_max[b], ends, sc.n_robots)
        apply_flow(sc.scenario, switch, rng, crowd, world, st.goals[b], st.headings[b], arrived)
