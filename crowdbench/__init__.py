"""crowdbench: a fast, reproducible benchmark for robot navigation in crowds.

``crowdbench.parallel_env(scenario)`` and ``crowdbench.env(scenario)`` give the PettingZoo
environments; ``crowdbench.make_planner(name, **params)`` builds a registered planner.
"""

import importlib.metadata

from crowdbench.env import CrowdEnv, env, parallel_env
from crowdbench.planner import Observation, Planner, Sensing
from crowdbench.registry import make_planner

# pyproject.toml holds the version; the installed metadata (wheel or editable) carries it here
__version__ = importlib.metadata.version("crowdbench")

__all__ = [
    "CrowdEnv",
    "Observation",
    "Planner",
    "Sensing",
    "__version__",
    "env",
    "make_planner",
    "parallel_env",
]
