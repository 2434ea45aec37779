"""``CrowdVecEnv``: B crowd worlds of one scenario as one rsl-rl ``VecEnv``.

Each world is a :class:`crowdbench.sim.CrowdSim` whose robot 0 is driven by the learner, so
dynamics, observations, collisions and rewards are the PettingZoo env's, from the same code:
:func:`crowdbench.sim.step_many` steps the B worlds (each exactly as ``CrowdSim.step`` would)
and drives the crowd of all of them with one batched call per planner group (the group's
observations stacked world-major, world 0's rows first, the planner of world 0's group called
once, the answer split back); :func:`crowdbench.sim.observe_many` builds the robots'
observations of every world in one call. The crowd's planners are reset for ``B * n`` rows
once, and ``reset_agents`` forgets the rows of a world whose episode restarts.

Episodes: world ``b`` of an env with seed ``s`` plays episodes ``k = b, b + B, b + 2B, ...`` of
seed ``s`` (docs/definitions.md §2: each a pure function of ``(s, k)``), so a run is
reproducible and no two worlds play the same scene. An env can hold a slice of a run's worlds
(``first_world``, ``total_worlds``: one process of a data-parallel run,
:mod:`crowdbench.training.parallel`): its world ``b`` is then the run's world
``g = first_world + b`` and plays ``k = g, g + T, g + 2T, ...`` for ``T`` worlds in all, so the
processes together play the episodes one process of ``T`` worlds would start with. Finished
worlds restart inside :meth:`CrowdVecEnv.step`; the observation returned for them is the first
one of their next episode.

Observations (a ``TensorDict`` of batch size ``[B]``): the groups the learner's ``inputs``
adapter makes from the robots' observations (:class:`crowdbench.training.learner.Learner`;
IntentionGRU's are ``robot`` ``(B, 9)``, ``neighbor_position`` and ``neighbor_velocity``
``(B, K, 2)`` (m, m/s), ``neighbor_mask`` ``(B, K)``), or without an adapter every observation
array as a float32 group (:func:`crowdbench.training.learner.observation_groups`). ``K`` is the
robot's ``max_neighbors``, capped at the number of other agents of the scene (more slots would
always be empty). Actions: desired velocities ``(B, 2)`` in m/s; they arrive unclipped from rsl-rl,
non-finite values become 0, and CrowdSim clips the speed to the robot's ``v_max``, exactly as
for the PettingZoo env.

``extras``: ``time_outs`` (truncated at the time limit, not terminated: PPO bootstraps these),
and ``log``: the mean per step of every reward term (``Reward/<term>``) and, over the episodes
finished during the step, the success, collision and timeout rates (``Episode/<rate>``).
Finished episodes are also kept (:meth:`CrowdVecEnv.pop_episodes`) for the training log.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from crowdbench.scenario import Scenario, resolve_scenario
from crowdbench.sim import CrowdSim, observe_many, step_many
from crowdbench.training.learner import Inputs, observation_groups

ROBOT = 0  # the learner drives robot 0 of every world
_ROBOT_ROWS = np.array([ROBOT])
OUTCOMES = ("success", "collision", "timeout")
ACTION_BOUND = 1e6  # m/s: per-component bound on raw actions before CrowdSim's speed clip


@dataclasses.dataclass
class EpisodeStats:
    """One finished training episode: undiscounted return, outcome, length (steps), ``(s, k)``."""

    ret: float
    outcome: str
    length: int
    seed: int
    episode: int


class CrowdVecEnv(VecEnv):
    """``num_envs`` worlds of ``scenario`` stepped together (see the module docstring)."""

    def __init__(
        self,
        scenario: str | Scenario,
        num_envs: int,
        seed: int = 0,
        device: str = "cpu",
        max_neighbors: int | None = None,
        inputs: Inputs | None = None,
        first_world: int = 0,
        total_worlds: int | None = None,
    ) -> None:
        """Build the worlds and start world ``b`` on episode ``first_world + b`` of ``seed``.

        Args:
            scenario: the suite (a :class:`Scenario`, a path or a shipped suite name).
            num_envs: number of worlds ``B``.
            seed: the seed ``s`` whose episodes the worlds play.
            device: torch device of the observations.
            max_neighbors: neighbour slots ``K`` (default: the robot's, capped as above).
            inputs: the learner's observation adapter (default: every observation array).
            first_world: the run's index of this env's world 0 (a slice of a larger run).
            total_worlds: the run's worlds ``T`` in all (default ``num_envs``: the whole run).
        """
        spec = resolve_scenario(scenario)
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        total = num_envs if total_worlds is None else int(total_worlds)
        if not 0 <= first_world <= total - num_envs:
            raise ValueError(
                f"worlds {first_world}..{first_world + num_envs - 1} are not within a run of "
                f"{total} worlds"
            )
        self.scenario = spec
        self.num_envs = num_envs
        self.first_world = int(first_world)
        self.total_worlds = total
        self.num_actions = 2
        self.device = device
        self.seed = int(seed)
        self.inputs: Inputs = observation_groups if inputs is None else inputs
        self.sims = [CrowdSim(spec, controlled=[ROBOT]) for _ in range(num_envs)]
        first = self.sims[0]
        self.max_episode_length = first.max_steps
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long)
        robot_group = next(g for g in first.groups if ROBOT in g.rows and g.planner is None)
        k = robot_group.max_neighbors if max_neighbors is None else max_neighbors
        self.max_neighbors = int(min(k, first.n_agents - 1))
        # the groups whose planners drive agents: one batched call each per step
        self.groups: list[int] = [i for i, g in enumerate(first.groups) if g.planner is not None]
        self.cfg: dict[str, Any] = {
            "scenario": spec.name,
            "scenario_hash": spec.digest(),
            "num_envs": num_envs,
            "seed": self.seed,
            "max_neighbors": self.max_neighbors,
        }
        # wall time (s) of each part of step(): step_many (the crowd's planners and the
        # worlds' steps), episode restarts (generation and reset), the robots' observations,
        # the tensors for rsl-rl
        self.timing = dict.fromkeys(("step_many", "reset", "observe", "tensors"), 0.0)
        self._rounds = np.zeros(num_envs, dtype=np.int64)
        self._returns = np.zeros(num_envs)
        self._lengths = np.zeros(num_envs, dtype=np.int64)
        self._finished: list[EpisodeStats] = []
        self._term_sums: dict[str, float] = {}
        self._term_steps = 0
        for i in self.groups:
            g = first.groups[i]
            g.planner.reset(num_envs * len(g.rows), first.dt)  # type: ignore[union-attr]
        for b, sim in enumerate(self.sims):
            sim.reset(self.seed, self.episode_index(b), reset_planners=False)
        self._tensors = self._make_tensors()

    def episode_index(self, b: int) -> int:
        """Episode ``k`` that world ``b`` plays now: ``first_world + b + round * T``."""
        return int(self.first_world + b + self._rounds[b] * self.total_worlds)

    def get_observations(self) -> TensorDict:
        """The current observations (see the module docstring)."""
        return self._tensors

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        """Step every world with the robots' desired velocities ``(B, 2)`` (m/s)."""
        t0 = time.perf_counter()
        n = self.num_envs
        act = actions.detach().to("cpu", torch.float64).numpy().reshape(n, 1, 2)
        # non-finite -> stand still; CrowdSim clips the speed to v_max, as in the PettingZoo
        # env (the bound only keeps the norm finite: it never binds at sane values)
        act = np.clip(np.where(np.isfinite(act), act, 0.0), -ACTION_BOUND, ACTION_BOUND)
        results = step_many(self.sims, act)
        t1 = time.perf_counter()
        rewards = np.array([res.rewards[ROBOT] for res in results], dtype=np.float32)
        terms = {
            key: np.array([res.reward_terms[key][ROBOT] for res in results])
            for key in results[0].reward_terms
        }
        self._returns += rewards
        self._lengths += 1
        dones = np.zeros(n, dtype=bool)
        time_outs = np.zeros(n, dtype=bool)
        outcomes: list[str] = []
        for b, sim in enumerate(self.sims):
            if not sim.robot_done[ROBOT]:
                continue
            outcome = sim.robot_outcome[ROBOT] or "timeout"
            dones[b] = True
            time_outs[b] = outcome == "timeout"
            outcomes.append(outcome)
            self._finished.append(
                EpisodeStats(
                    float(self._returns[b]),
                    outcome,
                    int(self._lengths[b]),
                    self.seed,
                    self.episode_index(b),
                )
            )
            self._restart(b)
        t2 = time.perf_counter()
        self.episode_length_buf = torch.from_numpy(self._lengths.copy())
        self._tensors = self._make_tensors()
        self.timing["step_many"] += t1 - t0
        self.timing["reset"] += t2 - t1
        log: dict[str, torch.Tensor] = {
            f"Reward/{k}": torch.as_tensor(v, dtype=torch.float32) for k, v in terms.items()
        }
        for k, v in terms.items():
            self._term_sums[k] = self._term_sums.get(k, 0.0) + float(v.sum())
        self._term_steps += n
        if outcomes:
            for name in OUTCOMES:
                rate = [float(o == name) for o in outcomes]
                log[f"Episode/{name}_rate"] = torch.tensor(rate)
        extras = {
            "time_outs": torch.as_tensor(time_outs, device=self.device),
            "log": log,
        }
        return (
            self._tensors,
            torch.as_tensor(rewards, device=self.device),
            torch.as_tensor(dones, device=self.device).long(),
            extras,
        )

    def _restart(self, b: int) -> None:
        """Start world ``b``'s next episode and forget its rows in the crowd's planners."""
        self._rounds[b] += 1
        self._returns[b] = 0.0
        self._lengths[b] = 0
        self.sims[b].reset(self.seed, self.episode_index(b), reset_planners=False)
        first = self.sims[0]
        for i in self.groups:
            g = first.groups[i]
            rows = np.arange(b * len(g.rows), (b + 1) * len(g.rows))
            g.planner.reset_agents(rows)  # type: ignore[union-attr]

    def _make_tensors(self) -> TensorDict:
        t0 = time.perf_counter()
        robot = observe_many(self.sims, _ROBOT_ROWS, self.max_neighbors, 0)
        t1 = time.perf_counter()
        groups = self.inputs(robot, self.max_neighbors)
        out = TensorDict(
            {k: torch.from_numpy(v) for k, v in groups.items()},
            batch_size=[self.num_envs],
            device=self.device,
        )
        self.timing["observe"] += t1 - t0
        self.timing["tensors"] += time.perf_counter() - t1
        return out

    def pop_episodes(self) -> list[EpisodeStats]:
        """The episodes finished since the last call (oldest first)."""
        out, self._finished = self._finished, []
        return out

    def pop_reward_terms(self) -> dict[str, float]:
        """Mean per robot-step of each reward term since the last call."""
        steps = max(self._term_steps, 1)
        out = {k: v / steps for k, v in self._term_sums.items()}
        self._term_sums, self._term_steps = {}, 0
        return out

    def state_dict(self) -> dict[str, Any]:
        """Which episode each world plays next, to resume a run on fresh episodes.

        For a slice of a run (``first_world``, ``total_worlds``) the state holds this env's
        worlds alone; the run's state is the slices' ``rounds`` joined in world order
        (:func:`crowdbench.training.parallel.env_state`).
        """
        return {"num_envs": self.num_envs, "seed": self.seed, "rounds": self._rounds.tolist()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restart every world on the episode after the one it played when ``state`` was saved.

        ``state`` is the whole run's (``total_worlds`` worlds); a slice takes its own worlds'.
        """
        if state.get("num_envs") != self.total_worlds or state.get("seed") != self.seed:
            raise ValueError(
                f"saved env state is for {state.get('num_envs')} worlds of seed "
                f"{state.get('seed')}, this env has {self.total_worlds} of seed {self.seed}"
            )
        # the episodes in progress when the state was saved are dropped: each world moves on
        rounds = np.asarray(state["rounds"], dtype=np.int64)
        self._rounds = rounds[self.first_world : self.first_world + self.num_envs].copy()
        for b in range(self.num_envs):
            self._restart(b)
        self._tensors = self._make_tensors()
