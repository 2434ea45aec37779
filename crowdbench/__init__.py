"""crowdbench: a fast, reproducible benchmark for robot navigation in crowds."""

from crowdbench.planner import Observation, Planner, Sensing
from crowdbench.registry import make_planner

__version__ = "0.1.0"

__all__ = ["Observation", "Planner", "Sensing", "make_planner", "__version__"]
