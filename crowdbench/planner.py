"""The planner contract: batch-first ``act(observations) -> velocities``.

A planner drives a group of agents. Once per control step the environment stacks the
observations of every agent the planner drives (across every world of a batch, in the
training env) and makes a single call to :meth:`Planner.act`; the rows keep the same order
between two :meth:`Planner.reset` calls, so a stateful planner (a GRU policy) may key its
state by row.

Observations are the ``dict[str, np.ndarray]`` described in :mod:`crowdbench.observation`,
each array with a leading batch dimension ``N``. ``act`` returns an ``(N, 2)`` array of
desired velocities in m/s, world frame; the environment clips each to the agent's ``v_max``.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from crowdbench.config import build, describe, to_dict
from crowdbench.kinematics import goal_velocity_kernel

Observation = dict[str, np.ndarray]


@dataclasses.dataclass(frozen=True)
class Sensing:
    """What a planner asks the environment to observe for each agent it drives.

    A ``None`` field leaves the choice to the scenario (the robot's sensing range of
    docs/definitions.md §1, 5 m, always wins for robots).

    Attributes:
        range: centre-to-centre distance within which neighbours are sensed (m).
        max_neighbors: how many of the nearest sensed neighbours are given.
        max_obstacles: how many of the nearest obstacle segments are given.
    """

    range: float | None = None
    max_neighbors: int | None = None
    max_obstacles: int | None = None


@dataclasses.dataclass(frozen=True)
class NoParams:
    """A planner without parameters."""


class Planner(ABC):
    """Base class of every planner: batch-first; stateless only where it says so.

    Subclasses set ``Params`` to a frozen dataclass declared with
    :func:`crowdbench.config.param`; the constructor takes its fields as keyword arguments
    (validated, with units and defaults), so ``make_planner("orca", time_horizon=2.0)`` and a
    YAML ``{name: orca, time_horizon: 2.0}`` build the same planner.
    """

    Params: ClassVar[type] = NoParams
    stateless: ClassVar[bool] = False
    """``True``: a row's velocity depends on that row's observation, ``dt`` and the params
    alone, bit for bit (no state, no other rows, any ``N`` whatever :meth:`reset` was told), so
    two planners of one class with equal params may drive their groups in one call."""
    learner: ClassVar[str | None] = None
    """A trainable planner's :class:`crowdbench.training.learner.Learner`, as
    ``"module:attribute"`` (imported only by ``crowdbench train``); ``None``: not trainable."""

    def __init__(self, **params: Any) -> None:
        source = f"planner {type(self).__name__}"
        self.params: Any = build(self.Params, dict(params), source)
        self.dt = 0.25
        self.n_agents = 0

    def sensing(self) -> Sensing:
        """Which neighbours and obstacles the agents of this planner observe."""
        return Sensing()

    def reset(self, n_agents: int, dt: float) -> None:
        """Start a new episode for ``n_agents`` rows, stepped every ``dt`` seconds."""
        self.n_agents = n_agents
        self.dt = dt

    def reset_agents(self, rows: np.ndarray) -> None:  # noqa: B027 - optional hook
        """Forget the state of ``rows`` (their episode restarted); stateless planners ignore it."""

    @abstractmethod
    def act(self, obs: Observation) -> np.ndarray:
        """Return desired velocities ``(N, 2)`` in m/s for the ``N`` observed agents."""

    @classmethod
    def describe_params(cls) -> list[dict[str, Any]]:
        """The planner's parameters: name, type, default, unit and doc of each."""
        return describe(cls.Params)

    def provenance(self) -> tuple[str | None, dict[str, Any] | None]:
        """What a learned planner was trained on: ``(suite name, run details)``, or ``None``s.

        The suite names the leaderboard group a row joins ("Trained on"); the run details
        (model, steps, warm start, ...) are plain JSON values that tell two checkpoints
        apart. A planner that learned nothing returns ``(None, None)``, the default.
        """
        return None, None

    def params_dict(self) -> dict[str, Any]:
        """The parameters this planner was built with, as plain values."""
        return to_dict(self.params)


def preferred_velocity(obs: Observation, speed: np.ndarray | None = None) -> np.ndarray:
    """Velocity toward the goal at ``speed`` (default ``v_max``), slowing to arrive exactly.

    ``v = (g - p) * min(1, speed / |g - p|)``, float32 throughout (as RVO2 computes it), so
    an agent closer to its goal than one second of travel heads there at the speed that
    reaches it in one second, and one on its goal stands still.
    """
    goal, position = np.asarray(obs["goal"]), np.asarray(obs["position"])
    speed = np.asarray(obs["v_max"])[:, 0] if speed is None else np.asarray(speed)
    out = np.empty((goal.shape[0], 2), dtype=np.float32)
    goal_velocity_kernel(goal, position, speed, out)  # one compiled pass, numpy's arithmetic
    return out
