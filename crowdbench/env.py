"""The PettingZoo face of a scenario: agent names over :class:`crowdbench.sim.CrowdSim`.

``crowdbench.parallel_env(scenario)`` exposes the robots and lets the crowd run itself (every
human is driven by the planner its scenario assigns). ``controlled="all"`` exposes every agent;
a list of names exposes just those. Agents are ``robot_0..`` then ``human_0..``.

* Observation: a ``Dict`` of float32 Boxes (see :mod:`crowdbench.observation`).
* Action: a desired velocity ``(vx, vy)`` in m/s, world frame, clipped to the agent's ``v_max``;
  for a robot with ``kinematics: unicycle``, ``(v, omega)``: forward speed (m/s, >= 0) and turn
  rate (rad/s, at most ``max_turn_rate``). A planner driving a unicycle robot still answers
  with a velocity: the robot turns toward it as fast as it may and moves along its heading.
* Reward: robots get docs/definitions.md §5's reward (``scenario.reward``); humans get 0.
* A robot terminates on reaching its goal or on collision and leaves the world; everyone is
  truncated at the time limit; when every robot is done, the humans are truncated too.
* ``infos[robot]`` carries what the metrics need: ``d_human`` (smallest surface distance to a
  human during the step, m), ``d_wall``, ``event`` (``"success"``, ``"collision"``,
  ``"timeout"`` or ``None``), ``collision_with``, ``reward_terms`` and ``time`` (s).

Seeding: ``reset(seed=s)`` starts episode 0 of seed ``s``; a later ``reset()`` without a seed
plays the next episode ``k + 1`` of the same seed; ``options={"episode": k}`` picks ``k``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils import parallel_to_aec

from crowdbench.kinematics import unicycle_command
from crowdbench.observation import rows_index
from crowdbench.planner import Planner
from crowdbench.scenario import Scenario, resolve_scenario
from crowdbench.sim import CrowdSim

ScenarioLike = str | Path | Scenario | Mapping[str, Any]
RENDER_MODES = ("human", "rgb_array")


class CrowdEnv(ParallelEnv):
    """A crowd-navigation scenario as a PettingZoo ``ParallelEnv``."""

    metadata = {"name": "crowdbench_v0", "render_modes": list(RENDER_MODES), "render_fps": 4}

    def __init__(
        self,
        scenario: ScenarioLike,
        seed: int | None = None,
        render_mode: str | None = None,
        controlled: str | Sequence[str] = "robots",
        robot_planner: Planner | None = None,
        **overrides: Any,
    ) -> None:
        """Build the env.

        Args:
            scenario: a suite file, a shipped suite name (``"low_density"``), a mapping or a
                :class:`Scenario`.
            seed: default seed of the first ``reset``.
            render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
            controlled: ``"robots"`` (default: every robot the scenario gives no planner),
                ``"all"``, or the agent names the user drives.
            robot_planner: drives the robots that are neither controlled nor given a planner by
                the scenario.
            **overrides: top-level scenario fields to replace (validated), e.g.
                ``world={"time_limit": 20.0}``.
        """
        spec = resolve_scenario(scenario)
        if overrides:
            spec = spec.replace(**overrides)
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {RENDER_MODES} or None")
        self.scenario = spec
        self.render_mode = render_mode
        self.possible_agents_all = spec.agent_names
        if controlled == "robots":  # the robots the scenario gives no planner of their own
            names = [f"robot_{i}" for i, r in enumerate(spec.robots) if r.planner is None]
        elif controlled == "all":
            names = list(self.possible_agents_all)
        elif isinstance(controlled, str) or not isinstance(controlled, Iterable):
            raise ValueError(
                f"controlled must be 'robots', 'all' or a list of agent names, not {controlled!r}"
            )
        else:
            names = list(controlled)
        unknown = [n for n in names if n not in self.possible_agents_all]
        if unknown:
            raise ValueError(f"unknown agents {unknown} (agents: {self.possible_agents_all})")
        self._index = {n: i for i, n in enumerate(self.possible_agents_all)}
        self.possible_agents = [n for n in self.possible_agents_all if n in set(names)]
        self.sim = CrowdSim(
            spec, robot_planner=robot_planner, controlled=[self._index[n] for n in names]
        )
        self._obs_spaces = {
            n: self.sim.shapes[self._index[n]].space() for n in self.possible_agents
        }
        self._act_spaces = {n: self._action_box(n) for n in self.possible_agents}
        self._unicycles = {n for n in self.possible_agents if self._unicycle(n)}
        # each agent's rows of the stacked observation (crowdbench.observation.take)
        self._rows = {
            n: rows_index(self._index[n], shape.max_neighbors, shape.max_obstacles)
            for n in self.possible_agents
            for shape in [self.sim.shapes[self._index[n]]]
        }
        self._seed = 0 if seed is None else int(seed)
        self._episode = -1
        self.agents: list[str] = []
        self._figure: Any = None

    def _unicycle(self, name: str) -> bool:
        i = self._index[name]
        return i < self.scenario.n_robots and self.scenario.robots[i].kinematics == "unicycle"

    def _action_box(self, name: str) -> gymnasium.spaces.Box:
        """``(vx, vy)`` in m/s; for a unicycle robot ``(v, omega)`` in m/s and rad/s."""
        v = np.float32(self._v_bound(name))
        if self._unicycle(name):
            w = np.float32(self.scenario.robots[self._index[name]].max_turn_rate)
            return gymnasium.spaces.Box(
                np.array([0, -w], np.float32), np.array([v, w], np.float32), (2,), np.float32
            )
        return gymnasium.spaces.Box(-v, v, (2,), np.float32)

    def _v_bound(self, name: str) -> float:
        i = self._index[name]
        if i < self.scenario.n_robots:
            return self.scenario.robots[i].v_max
        return max(g.v_pref_range[1] if g.v_pref_range else g.v_pref for g in self.scenario.humans)

    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        """The ``Dict`` observation space of ``agent``."""
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        """Desired velocity ``(vx, vy)`` in m/s, bounded by the agent's speed limit."""
        return self._act_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, dict]]:
        """Start an episode (see the module docstring for the seeding rule)."""
        if seed is not None:
            self._seed = int(seed)
            self._episode = -1
        episode = (options or {}).get("episode")
        self._episode = int(episode) if episode is not None else self._episode + 1
        self.sim.reset(self._seed, self._episode)
        self.agents = list(self.possible_agents)
        self._obs = self.sim.observations()
        infos = {n: {"seed": self._seed, "episode": self._episode} for n in self.agents}
        return self._observe(self.agents), infos

    def _observe(self, names: list[str]) -> dict[str, dict[str, np.ndarray]]:
        """Each agent's rows of the stacked observation, its own to keep or write into.

        They are views: the stacked arrays are made afresh every step, and the sim reads
        only the rows of the agents it drives, never an agent's (an agent is controlled).
        """
        obs = self._obs
        return {n: {key: obs[key][where] for key, where in self._rows[n].items()} for n in names}

    def step(self, actions: dict[str, np.ndarray]) -> tuple[dict, dict, dict, dict, dict]:
        """Apply the controlled agents' desired velocities and step every agent once."""
        if not self.agents:
            raise RuntimeError("step() called on a finished episode: call reset() first")
        sim = self.sim
        desired = sim.planned(self._obs)
        for name in self.agents:
            if name not in actions:
                raise KeyError(f"no action for live agent {name!r}")
            a = np.asarray(actions[name], dtype=float).reshape(-1)
            if a.shape != (2,) or not all(map(math.isfinite, a.tolist())):
                raise ValueError(
                    f"action of {name!r} must be 2 finite numbers, got {actions[name]!r}"
                )
            i = self._index[name]
            if name in self._unicycles:  # (v, omega): forward along the heading after the turn
                robot = self.scenario.robots[i]
                a = unicycle_command(a, sim.headings[i], robot.max_turn_rate, robot.v_max, sim.dt)
            desired[i] = a
        res = sim.step(desired)
        self._obs = sim.observations()
        live = self.agents
        rewards, terms, truncs, infos = {}, {}, {}, {}
        episode_over = None  # sim.done, asked only for a live human
        now = sim.time
        n_robots = sim.n_robots
        for name in live:
            i = self._index[name]
            if i < n_robots:
                rewards[name] = float(res.rewards[i])
                terms[name] = bool(res.terminated[i])
                truncs[name] = bool(res.truncated and not res.terminated[i])
                event = sim.robot_outcome[i] if (terms[name] or truncs[name]) else None
                with_ = [
                    w
                    for w, hit in (
                        ("human", res.collision_human[i]),
                        ("wall", res.collision_wall[i]),
                        ("robot", res.collision_robot[i]),
                    )
                    if hit
                ]
                infos[name] = {
                    "d_human": float(res.d_human[i]),
                    "d_wall": float(res.d_wall[i]),
                    "event": event,
                    "collision_with": with_,
                    "reward_terms": {k: float(v[i]) for k, v in res.reward_terms.items()},
                    "time": now,
                }
            else:
                if episode_over is None:
                    episode_over = sim.done
                rewards[name] = 0.0
                terms[name] = False
                truncs[name] = episode_over
                infos[name] = {"time": now}
        self.agents = [n for n in live if not (terms[n] or truncs[n])]
        observations = self._observe(live)
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terms, truncs, infos

    def render(self) -> np.ndarray | None:
        """Draw the scene from above (``rgb_array``: an ``(H, W, 3)`` uint8 image)."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode")
            return None
        from crowdbench import render

        frame = render.scene_frame(self.sim)
        if self.render_mode == "rgb_array":
            return frame
        self._figure = render.show_frame(frame, self._figure)
        return None

    def close(self) -> None:
        """Close the render window, if any."""
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None


def parallel_env(
    scenario: ScenarioLike,
    seed: int | None = None,
    render_mode: str | None = None,
    **overrides: Any,
) -> CrowdEnv:
    """A scenario as a PettingZoo ``ParallelEnv`` (see :class:`CrowdEnv`)."""
    return CrowdEnv(scenario, seed=seed, render_mode=render_mode, **overrides)


def env(
    scenario: ScenarioLike,
    seed: int | None = None,
    render_mode: str | None = None,
    **overrides: Any,
) -> AECEnv:
    """A scenario as a PettingZoo ``AECEnv`` (the parallel env through ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(scenario, seed=seed, render_mode=render_mode, **overrides))
