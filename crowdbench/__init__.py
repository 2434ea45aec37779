"""crowdbench: a fast, reproducible benchmark for robot navigation in crowds.

``crowdbench.parallel_env(scenario)`` and ``crowdbench.env(scenario)`` give the PettingZoo
environments; ``crowdbench.make_planner(name, **params)`` builds a registered planner.
Importing crowdbench registers one Gymnasium id per shipped suite,
``gymnasium.make("crowdbench/HighDensity-v0")`` (see :mod:`crowdbench.gym_env`).
"""

from crowdbench.env import CrowdEnv, env, parallel_env
from crowdbench.gym_env import CrowdGymEnv, register_envs
from crowdbench.planner import Observation, Planner, Sensing
from crowdbench.registry import make_planner
from crowdbench.version import __version__

register_envs()

__all__ = [
    "CrowdEnv",
    "CrowdGymEnv",
    "Observation",
    "Planner",
    "Sensing",
    "__version__",
    "env",
    "make_planner",
    "parallel_env",
]
