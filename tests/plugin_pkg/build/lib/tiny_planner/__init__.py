"""A third-party planner in a few lines: walk toward the goal at a fixed fraction of v_max."""

from __future__ import annotations

import dataclasses

import numpy as np

from crowdbench import Planner
from crowdbench.config import param
from crowdbench.planner import preferred_velocity


@dataclasses.dataclass(frozen=True)
class TinyParams:
    """Parameters of :class:`Tiny`."""

    fraction: float = param(0.5, ge=0.0, le=1.0, doc="fraction of v_max to walk at")


class Tiny(Planner):
    """Toward the goal at ``fraction * v_max``."""

    Params = TinyParams

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Scaled preferred velocity."""
        return self.params.fraction * preferred_velocity(obs)
