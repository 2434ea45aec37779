"""One crowd world as a view of a batch, and the batch helpers the training VecEnv calls.

:class:`CrowdSim` is world ``b`` of a :class:`crowdbench.batch.CrowdBatch` (its arrays are
views of the batch's rows); ``CrowdSim(scenario)`` is a batch of one. The PettingZoo env and
the suite runner step one; the training VecEnv steps many with :func:`step_many` and observes
them with :func:`observe_many`: sims built alone join one batch at the first call
(:func:`join`), their state moved into its arrays, and play on bit for bit as they would
have alone.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from crowdbench.batch import CrowdBatch
from crowdbench.events import StepResult
from crowdbench.groups import Group, PlannerError
from crowdbench.observation import rows_index, take
from crowdbench.planner import Observation, Planner
from crowdbench.scenario import Episode, Scenario

__all__ = [
    "CrowdBatch",
    "CrowdSim",
    "PlannerError",
    "StepResult",
    "join",
    "observe_many",
    "planned_many",
    "step_many",
    "worlds_of",
]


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

    @property
    def index(self) -> int:
        """The index of this world in :attr:`batch`."""
        return self._b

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
        st, b = self._batch.state, self._b
        return all(st.robot_done[b].tolist()) or int(st.t_step[b]) >= self.max_steps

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


def worlds_of(batch: CrowdBatch) -> list[CrowdSim]:
    """Every world of ``batch``, in order, as a :class:`CrowdSim`."""
    return [CrowdSim.world_of(batch, b) for b in range(batch.size)]


def join(sims: Sequence[CrowdSim]) -> CrowdBatch:
    """The batch whose worlds are ``sims``, in order: theirs, or one they now join.

    Sims that are each a batch of one (``CrowdSim(scenario)``) of one scenario structure
    become the worlds of a new batch (:meth:`CrowdBatch.merge`): they play on as they would
    have alone, and ``sims[0]``'s planners drive every world.
    """
    if not sims:
        raise ValueError("a batch needs at least one sim")
    first = sims[0].batch
    if len(sims) == first.size and all(
        s.batch is first and s.index == b for b, s in enumerate(sims)
    ):
        return first
    if len({id(s) for s in sims}) != len(sims):
        raise ValueError("a sim can be only one world of a batch")
    for b, sim in enumerate(sims):
        if sim.batch.scene.key != first.scene.key:
            raise ValueError(
                f"sims[{b}] does not share sims[0]'s agents, groups, sensing and controlled "
                "agents: only sims of one scenario structure can be stepped as a batch"
            )
        if sim.batch.size != 1:
            raise ValueError(
                f"sims[{b}] is a world of a batch of {sim.batch.size}: step a batch's worlds "
                "together, in order (worlds_of(batch))"
            )
    batch = CrowdBatch.merge([s.batch for s in sims])
    for b, sim in enumerate(sims):
        sim._bind(batch, b)
    return batch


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
    (:func:`join`).
    """
    return join(sims).observe(rows, max_neighbors, max_obstacles)


def planned_many(sims: Sequence[CrowdSim]) -> np.ndarray:
    """Desired velocities ``(B, A, 2)`` of every sim, one planner call per group for all.

    Equal, bit for bit, to stacking ``sim.planned(sim.observations())`` for stateless planners
    (ORCA, SFM): the batch's planners drive every world; a stateful one must be given the
    batch's rows (``planner.reset(B * len(group.rows), dt)``) by the caller.
    """
    return join(sims).planned()


def step_many(sims: Sequence[CrowdSim], actions: np.ndarray | None = None) -> list[StepResult]:
    """Step every sim of a batch once: :func:`planned_many`, then one batched step.

    Each world ends where ``sim.step(desired)`` with its own ``planned`` velocities (and
    ``actions`` for its controlled agents) would take it, bit for bit, and gets the
    :class:`StepResult` that call would return.

    Args:
        sims: a batch's worlds (:func:`worlds_of`), or sims of one scenario structure
            (same agents, groups, sensing and controlled agents), which become one batch's
            worlds (:func:`join`); a ``ValueError`` says when they differ.
        actions: ``(B, C, 2)`` desired velocities (m/s) of the ``C`` controlled agents of each
            sim, in ``sim.controlled`` order; ``None`` leaves them at zero.
    """
    batch = join(sims)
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
