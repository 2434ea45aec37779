"""One robot of a suite as a Gymnasium env, registered as ``crowdbench/<Suite>-v0``.

``gymnasium.make("crowdbench/HighDensity-v0")`` (after ``import crowdbench``) gives the
single-robot case of a shipped suite for single-agent libraries (Stable-Baselines3, CleanRL,
TorchRL): the observation and action of ``robot_0`` as :class:`crowdbench.env.CrowdEnv`
defines them, its reward, and an episode that ends when that robot succeeds, collides or runs
out of time. The crowd runs itself, as in the PettingZoo env. In a suite with several robots
(``multi_robot``), the other robots follow the planner ``other_robots`` names.

Seeding follows the PettingZoo env: ``reset(seed=s)`` plays episode 0 of seed ``s``, each later
``reset()`` the next episode of that seed, ``options={"episode": k}`` episode ``k``; with no
seed at all the first reset plays episode 0 of seed 0. So a training run sees the benchmark's
own episode sequence, and an evaluation that passes the suite's seeds meets its scenes.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np

from crowdbench.env import RENDER_MODES, CrowdEnv, ScenarioLike
from crowdbench.registry import make_planner
from crowdbench.resources import shipped_suites

NAMESPACE = "crowdbench"
VERSION = 0
ROBOT = "robot_0"  # the robot a Gymnasium env drives
OTHER_ROBOTS = "orca"  # default planner of the other robots of a multi-robot suite


def env_id(suite: str) -> str:
    """The Gymnasium id of a suite: ``"high_density"`` -> ``"crowdbench/HighDensity-v0"``."""
    camel = "".join(part.capitalize() for part in suite.split("_"))
    return f"{NAMESPACE}/{camel}-v{VERSION}"


class CrowdGymEnv(gymnasium.Env):
    """``robot_0`` of a crowd-navigation scenario as a single-agent Gymnasium env."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": CrowdEnv.metadata["render_fps"]}

    def __init__(
        self,
        scenario: ScenarioLike = "low_density",
        render_mode: str | None = None,
        other_robots: str = OTHER_ROBOTS,
        **overrides: Any,
    ) -> None:
        """Build the env.

        Args:
            scenario: a shipped suite name, a suite file, a mapping or a ``Scenario``.
            render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
            other_robots: the registered name of the planner that drives the robots other
                than ``robot_0`` of a multi-robot suite (unless the suite gives them one).
            **overrides: top-level scenario fields to replace, as for ``parallel_env``.
        """
        self._env = CrowdEnv(
            scenario,
            render_mode=render_mode,
            controlled=[ROBOT],
            robot_planner=make_planner(other_robots),
            **overrides,
        )
        self.render_mode = render_mode
        self.observation_space = self._env.observation_space(ROBOT)
        self.action_space = self._env.action_space(ROBOT)

    @property
    def scenario(self) -> Any:
        """The validated scenario the env plays (:class:`crowdbench.scenario.Scenario`)."""
        return self._env.scenario

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode (see the module docstring for which one)."""
        super().reset(seed=seed)
        obs, infos = self._env.reset(seed=seed, options=options)
        return obs[ROBOT], infos[ROBOT]

    def step(
        self, action: np.ndarray
    ) -> tuple[dict[str, np.ndarray], SupportsFloat, bool, bool, dict[str, Any]]:
        """Drive the robot for one control step (``action``: m/s, or ``(v, omega)``)."""
        obs, rewards, terms, truncs, infos = self._env.step({ROBOT: action})
        return obs[ROBOT], rewards[ROBOT], terms[ROBOT], truncs[ROBOT], infos[ROBOT]

    def render(self) -> np.ndarray | None:
        """The scene from above (``rgb_array``: an ``(H, W, 3)`` uint8 image)."""
        return self._env.render()

    def close(self) -> None:
        """Close the render window, if any."""
        self._env.close()


def register_envs() -> list[str]:
    """Register ``crowdbench/<Suite>-v0`` for every shipped suite; return the ids.

    Idempotent: an id already registered is left as it is.
    """
    ids = []
    for suite in shipped_suites():
        name = env_id(suite)
        if name not in gymnasium.registry:
            gymnasium.register(
                id=name,
                entry_point=f"{__name__}:CrowdGymEnv",
                kwargs={"scenario": suite},
                disable_env_checker=False,
            )
        ids.append(name)
    return ids
