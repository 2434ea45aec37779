"""Planners that fail on purpose, for the reliability tests (imported as ``faulty:Name``)."""

from __future__ import annotations

import os
import signal
import sys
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


class Exits(Planner):
    """Calls ``sys.exit(3)`` from ``act``."""

    def act(self, obs):
        sys.exit(3)


class HardExits(Planner):
    """Ends its process with ``os._exit(0)``: no exception, no cleanup, exit code 0."""

    def act(self, obs):
        os._exit(0)


class RaisesBase(Planner):
    """Raises a bare ``BaseException``."""

    def act(self, obs):
        raise BaseException("not an Exception")


class Interrupts(Planner):
    """Raises ``KeyboardInterrupt`` as if Ctrl-C had been pressed."""

    def act(self, obs):
        raise KeyboardInterrupt


class ReturnsStrings(Planner):
    """Returns strings."""

    def act(self, obs):
        return [["a", "b"]] * len(obs["position"])


class ReturnsRagged(Planner):
    """Returns a ragged list."""

    def act(self, obs):
        return [[0.0, 0.0], [0.0]]


class _BadArray:
    def __array__(self, dtype=None, copy=None):
        raise RuntimeError("no array here")


class ReturnsBadArray(Planner):
    """Returns an object whose ``__array__`` raises."""

    def act(self, obs):
        return _BadArray()


class RaisesInReset(Planner):
    """Raises in ``reset``."""

    def reset(self, n_agents: int, dt: float) -> None:
        raise ValueError("reset failed")

    def act(self, obs):
        return preferred_velocity(obs)


class RaisesInInit(Planner):
    """Raises in its constructor."""

    def __init__(self, **params):
        super().__init__(**params)
        raise RuntimeError("cannot start")

    def act(self, obs):
        return preferred_velocity(obs)


class NoSuperInit(Planner):
    """Forgets ``super().__init__()``."""

    def __init__(self, **params):
        self.ready = True

    def act(self, obs):
        return preferred_velocity(obs)


class _Unprintable(Exception):
    def __str__(self):
        raise RuntimeError("cannot print myself")


class RaisesUnprintable(Planner):
    """Raises an exception whose ``__str__`` raises."""

    def act(self, obs):
        raise _Unprintable()


class RaisesHuge(Planner):
    """Raises with a 10 MB message."""

    def act(self, obs):
        raise RuntimeError("x" * 10_000_000)


class CatchesTimeout(Planner):
    """Sleeps forever, catching whatever is raised into it (a timeout included)."""

    def act(self, obs):
        while True:
            try:
                time.sleep(3600)
            except BaseException:  # noqa: BLE001, S110 - hostile on purpose
                pass


class BlocksSignals(Planner):
    """Blocks every signal it can, then never answers: as a compiled loop does."""

    def act(self, obs):
        signal.pthread_sigmask(signal.SIG_BLOCK, set(signal.Signals) - {signal.SIGKILL})
        time.sleep(3600)


class HangsInInit(Planner):
    """Never finishes its constructor."""

    def __init__(self, **params):
        super().__init__(**params)
        time.sleep(3600)

    def act(self, obs):
        return preferred_velocity(obs)


class HugeVelocity(Planner):
    """Asks for 1e154 m/s along +x."""

    def act(self, obs):
        out = np.zeros((len(obs["position"]), 2))
        out[:, 0] = 1e154
        return out


class Learned(Planner):
    """Says it was trained (as a learned planner does); dies where :class:`Segfaults` does."""

    def provenance(self):
        return "low_density", {"model": "tiny", "steps": 1000}

    def reset(self, n_agents: int, dt: float) -> None:
        super().reset(n_agents, dt)
        self.first = True

    def act(self, obs):
        if self.first and segfaults_on(obs):
            os._exit(7)
        self.first = False
        return preferred_velocity(obs)


class CompilesSlowly(Planner):
    """Its first call spends 1.5 s compiling (a numba compile, as numba reports one), then
    answers at once: the first call of a fresh checkout's kernels."""

    def act(self, obs):
        import numba.core.event

        if not getattr(type(self), "compiled", False):
            with numba.core.event.trigger_event("numba:compile", data={"dispatcher": None}):
                time.sleep(1.5)
            type(self).compiled = True
        return preferred_velocity(obs)
