"""The state of a batch of crowd worlds, as ``(B, ...)`` arrays the batch owns.

One world is a batch of one. :class:`BatchState` holds what a step reads and writes: the
bodies (:class:`crowdbench.world.BodyArrays`), the agents' goals, speed limits, headings and
radii, and each robot's episode so far (done, time, distance to its goal, every position).
Compiled kernels take these arrays whole; :meth:`BatchState.select` gives some worlds' rows as
views, so that stepping them writes into the batch.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from crowdbench.world import BodyArrays

HISTORY_STEPS = 256  # positions kept per robot before the history array grows (steps)


@dataclasses.dataclass
class BatchState:
    """``B`` worlds of ``A`` agents, ``R`` of them robots (units: m, m/s, rad, s).

    Attributes:
        bodies: positions, velocities, walls and the pymunk bookkeeping of every world.
        goals: ``(B, A, 2)``.
        v_max, headings, radii: ``(B, A)``.
        robot_done: ``(B, R)`` which robots finished (they left their world).
        robot_time: ``(B, R)`` when each finished (NaN while it runs).
        dist_goal: ``(B, R)`` each robot's distance to its goal now.
        t_step: ``(B,)`` steps since each world's episode started.
        history: ``(B, T, R, 2)`` each robot's position after step ``t`` (0: the start), for
            ``t <= t_step``; ``T`` grows as needed.
    """

    bodies: BodyArrays
    goals: np.ndarray
    v_max: np.ndarray
    headings: np.ndarray
    radii: np.ndarray
    robot_done: np.ndarray
    robot_time: np.ndarray
    dist_goal: np.ndarray
    t_step: np.ndarray
    history: np.ndarray

    @classmethod
    def zeros(cls, n_worlds: int, n_agents: int, n_robots: int) -> BatchState:
        """Room for ``n_worlds`` worlds, each to be reset before it is stepped."""
        b, a, r = n_worlds, n_agents, n_robots
        return cls(
            bodies=BodyArrays.zeros(b, a),
            goals=np.zeros((b, a, 2)),
            v_max=np.zeros((b, a)),
            headings=np.zeros((b, a)),
            radii=np.zeros((b, a)),
            robot_done=np.zeros((b, r), dtype=bool),
            robot_time=np.full((b, r), np.nan),
            dist_goal=np.zeros((b, r)),
            t_step=np.zeros(b, dtype=np.int64),
            history=np.zeros((b, HISTORY_STEPS, r, 2)),
        )

    def select(self, worlds: slice) -> BatchState:
        """The rows of ``worlds``, as views: what is written there is written here."""
        return BatchState(
            self.bodies.select(worlds),
            *(getattr(self, f.name)[worlds] for f in dataclasses.fields(self)[1:]),
        )

    def copy_world(self, b: int, other: BatchState, c: int) -> None:
        """Make world ``b`` a copy of ``other``'s world ``c``, bodies apart (they move alone)."""
        for f in dataclasses.fields(self)[1:]:
            if f.name != "history":
                getattr(self, f.name)[b] = getattr(other, f.name)[c]
        n = int(other.t_step[c]) + 1
        self.make_room(n)
        self.history[b, :n] = other.history[c, :n]

    def make_room(self, steps: int) -> None:
        """Make :attr:`history` hold at least ``steps`` positions per robot."""
        have = self.history.shape[1]
        if steps > have:
            grown = np.zeros((self.history.shape[0], max(steps, 2 * have), *self.history.shape[2:]))
            grown[:, :have] = self.history
            self.history = grown

    def last_positions(self, worlds: np.ndarray, n: int) -> np.ndarray:
        """The last ``n`` positions ``(len(worlds), R, n, 2)`` of the robots of ``worlds``.

        Every one of ``worlds`` must have ``n`` positions (``t_step + 1 >= n``).
        """
        steps = self.t_step[worlds, None] + np.arange(1 - n, 1)  # (W, n)
        last = self.history[worlds[:, None], steps]  # (W, n, R, 2)
        return np.ascontiguousarray(last.transpose(0, 2, 1, 3))
