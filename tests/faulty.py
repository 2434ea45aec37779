"""Planners that fail on purpose, for the reliability tests (imported as ``faulty:Name``)."""

from __future__ import annotations

import os
import signal
import time

import numpy as np

from crowdbench import Planner
from crowdbench.planner import preferred_velocity


class Raises(Planner):
    """Raises on its third call of an episode."""

    def reset(self, n_agents: int, dt: float) -> None:
        super().reset(n_agents, dt)
        self.calls = 0

    def act(self, obs):
        self.calls += 1
        if self.calls == 3:
            raise RuntimeError("boom")
        return preferred_velocity(obs)


class ReturnsNaN(Planner):
    """Returns NaN velocities."""

    def act(self, obs):
        return np.full((len(obs["position"]), 2), np.nan)


class WrongShape(Planner):
    """Returns one velocity too many."""

    def act(self, obs):
        return np.zeros((len(obs["position"]) + 1, 2))


class Hangs(Planner):
    """Never answers."""

    def act(self, obs):
        time.sleep(3600)
        return preferred_velocity(obs)


class Segfaults(Planner):
    """Kills its own process (SIGSEGV) in every episode whose first observation has its
    nearest neighbour to the robot's right (x > 0): about half the episodes, always the same."""

    def reset(self, n_agents: int, dt: float) -> None:
        super().reset(n_agents, dt)
        self.first = True

    def act(self, obs):
        if self.first and segfaults_on(obs):
            os.kill(os.getpid(), signal.SIGSEGV)
        self.first = False
        return preferred_velocity(obs)


class Slow(Planner):
    """Straight to the goal, 20 ms a call: a run that lasts long enough to kill a worker."""

    def act(self, obs):
        time.sleep(0.02)
        return preferred_velocity(obs)


def segfaults_on(obs) -> bool:
    """Whether :class:`Segfaults` dies on an episode with this first observation."""
    return bool(obs["neighbor_mask"][0, 0] > 0 and obs["neighbor_position"][0, 0, 0] > 0)
