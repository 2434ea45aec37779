"""The ``linear`` planner: straight to the goal at ``v_max``, blind to everyone."""

from __future__ import annotations

import numpy as np

from crowdbench.planner import Observation, Planner, Sensing, preferred_velocity


class Linear(Planner):
    """Heads straight for the goal at the agent's ``v_max`` and stops on it.

    It ignores every neighbour and wall: the lower bound that any crowd planner must beat on
    safety, and the upper bound on efficiency.
    """

    stateless = True

    def sensing(self) -> Sensing:
        """Linear needs no neighbours."""
        return Sensing(range=0.0, max_neighbors=0, max_obstacles=0)

    def act(self, obs: Observation) -> np.ndarray:
        """Velocity toward the goal at ``v_max`` (see :func:`preferred_velocity`)."""
        return preferred_velocity(obs)
