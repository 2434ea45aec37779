"""What a step did to each robot: collisions, arrivals, rewards, as ``(B, R)`` arrays.

After the worlds of a batch move, :func:`step_events` turns each robot's swept distances into
its events (docs/definitions.md §1-2) and does, in one compiled pass per world, every piece of
bookkeeping a step needs whatever happened: a finished robot is marked done, each robot's new
position joins its history, headings follow velocities, and the humans that reached their goal
are counted for the crowd's flow. :func:`batch_reward_terms` gives the reward of §5.
:class:`BatchStep` holds the outcome of a batch step; :meth:`BatchStep.world` is one world's
:class:`StepResult`.
"""

from __future__ import annotations

import dataclasses

import numba as nb
import numpy as np

from crowdbench.batch_state import BatchState
from crowdbench.reward import reward_terms
from crowdbench.scenario import RewardSpec

CURVATURE_POSITIONS = 4  # the curvature term reads a robot's last four positions


@dataclasses.dataclass
class StepResult:
    """What happened to the robots during one step (``(R,)`` arrays, robots in order).

    ``d_human`` is the smallest robot-human surface distance during the step (m, +inf when no
    human is in the world); ``collision`` includes humans, walls and other robots, and the
    three causes are given apart.
    """

    rewards: np.ndarray
    reward_terms: dict[str, np.ndarray]
    d_human: np.ndarray
    d_wall: np.ndarray
    d_robot: np.ndarray
    collision: np.ndarray
    collision_human: np.ndarray
    collision_wall: np.ndarray
    collision_robot: np.ndarray
    success: np.ndarray
    terminated: np.ndarray
    truncated: bool
    was_active: np.ndarray


@dataclasses.dataclass
class BatchStep:
    """:class:`StepResult` of every world of a batch: ``(B, R)`` arrays, ``truncated`` ``(B,)``.

    ``flags`` rows: collision with a human, a wall, a robot, any collision, success,
    terminated, was active (see :func:`step_events`); ``distances`` rows: the human, wall and
    robot surface distances (m).
    """

    rewards: np.ndarray
    reward_terms: dict[str, np.ndarray]
    distances: np.ndarray
    flags: np.ndarray
    truncated: np.ndarray

    def world(self, b: int) -> StepResult:
        """World ``b``'s result (its arrays are views of the batch's)."""
        f, d = self.flags, self.distances
        return StepResult(
            self.rewards[b],
            {k: v[b] for k, v in self.reward_terms.items()},
            d[0, b],
            d[1, b],
            d[2, b],
            f[3, b],
            f[0, b],
            f[1, b],
            f[2, b],
            f[4, b],
            f[5, b],
            bool(self.truncated[b]),
            f[6, b],
        )

    def worlds(self) -> list[StepResult]:
        """Every world's result, in order."""
        terms = list(self.reward_terms)
        d, f = self.distances, self.flags
        rows = zip(
            self.rewards,
            zip(*self.reward_terms.values(), strict=True),
            d[0],
            d[1],
            d[2],
            f[3],
            f[0],
            f[1],
            f[2],
            f[4],
            f[5],
            self.truncated.tolist(),
            f[6],
            strict=True,
        )
        return [StepResult(rew, dict(zip(terms, t, strict=True)), *rest) for rew, t, *rest in rows]


def batch_reward_terms(
    spec: RewardSpec,
    state: BatchState,
    d_human: np.ndarray,
    collision: np.ndarray,
    success: np.ndarray,
    dist_now: np.ndarray,
) -> dict[str, np.ndarray]:
    """:func:`reward_terms` of every robot of the batch ``(B, R)``, in one call where it can.

    ``state`` is the batch after the step (its ``dist_goal`` still the distance before it).
    The curvature term needs each robot's last four positions: worlds that have them and
    worlds that do not yet (an episode's first steps) go in two calls.
    """
    if spec.w_smooth <= 0:  # only the curvature term reads the last positions
        return reward_terms(spec, d_human, collision, success, state.dist_goal, dist_now, None)
    n_b, n_r = d_human.shape
    ready = state.t_step + 1 >= CURVATURE_POSITIONS
    parts = [np.flatnonzero(ready), np.flatnonzero(~ready)]
    terms: dict[str, np.ndarray] = {}
    for part, has_four in zip(parts, (True, False), strict=True):
        if not part.size:
            continue
        last4 = state.last_positions(part, CURVATURE_POSITIONS) if has_four else None
        if part.size == n_b:
            return reward_terms(spec, d_human, collision, success, state.dist_goal, dist_now, last4)
        got = reward_terms(
            spec,
            d_human[part],
            collision[part],
            success[part],
            state.dist_goal[part],
            dist_now[part],
            last4,
        )
        for k, v in got.items():
            terms.setdefault(k, np.empty((n_b, n_r)))[part] = v
    return terms


@nb.njit(cache=True)
def step_events(
    d, radii, goals, positions, velocities, angle, headings, t_step, dt,
    robot_done, robot_time, history, max_steps, flow, switch_period,
    flags, dist_now, arrived, world,
):  # fmt: skip  # pragma: no cover - compiled
    """Events and bookkeeping of the step each world of a batch just took.

    Args:
        d: ``(4, B, R)`` each robot's swept human, wall, robot and goal distances (m).
        radii, goals, positions, velocities: the agents after the step ``(B, A, ...)``.
        angle: ``(B, A)`` the direction of each velocity (rad).
        headings: ``(B, A)`` (rad); set to ``angle`` where the speed exceeds 1e-6 m/s.
        t_step: ``(B,)`` each world's step count before the step; counts this step.
        dt: the control step (s).
        robot_done, robot_time: ``(B, R)``; set for the robots that terminated.
        history: ``(B, T, R, 2)``; row ``t_step`` receives the robots' positions.
        max_steps: the time limit (steps).
        flow, switch_period: whether the crowd flows, and its goal-switch period (steps).
        flags, dist_now, arrived, world: the outputs (below), made by the caller (a kernel's
            returned arrays cost more to hand back than to make).

    Writes ``flags`` ``(7, B, R)``: collision with a human, a wall, a robot, any collision,
    success, terminated, and whether the robot was in its world before the step
    (``robot_done`` as it was); ``dist_now``, each robot's distance to its goal now
    ``(B, R)`` (m); ``arrived``, which humans are within their radius of their goal
    ``(B, A - R)``; ``world`` ``(3, B)``, flags of each world: a human arrived, the time
    limit is reached, Python has to look at it (a robot finished, the time is up, or the
    crowd's flow has work). Returns how many worlds Python has to look at.
    """
    n_b, n_r = robot_done.shape
    n_a = radii.shape[1]
    n_attention = 0
    for b in range(n_b):
        t_step[b] += 1
        t = t_step[b]
        n_done = 0
        for r in range(n_r):
            live = not robot_done[b, r]
            col_h = live and d[0, b, r] < 0
            col_w = live and d[1, b, r] < 0
            col_r = live and d[2, b, r] < 0
            collision = col_h or col_w or col_r
            # reached: centre within the robot radius of the goal at some time of the step
            success = live and not collision and d[3, b, r] <= radii[b, r]
            flags[0, b, r] = col_h
            flags[1, b, r] = col_w
            flags[2, b, r] = col_r
            flags[3, b, r] = collision
            flags[4, b, r] = success
            flags[5, b, r] = collision or success
            flags[6, b, r] = live
            if collision or success:
                n_done += 1
                robot_done[b, r] = True
                robot_time[b, r] = t * dt
            dx = goals[b, r, 0] - positions[b, r, 0]
            dy = goals[b, r, 1] - positions[b, r, 1]
            dist_now[b, r] = np.sqrt(dx * dx + dy * dy)
            history[b, t, r, 0] = positions[b, r, 0]
            history[b, t, r, 1] = positions[b, r, 1]
        for i in range(n_a):
            vx = velocities[b, i, 0]
            vy = velocities[b, i, 1]
            if np.sqrt(vx * vx + vy * vy) > 1e-6:  # the heading follows the velocity
                headings[b, i] = angle[b, i]
        n_arrived = 0
        for i in range(n_r, n_a):
            dx = goals[b, i, 0] - positions[b, i, 0]
            dy = goals[b, i, 1] - positions[b, i, 1]
            arrived[b, i - n_r] = np.sqrt(dx * dx + dy * dy) <= radii[b, i]
            n_arrived += arrived[b, i - n_r]
        truncated = t >= max_steps
        switch = flow and (t % switch_period == 0 or n_arrived > 0)
        world[0, b] = n_arrived > 0
        world[1, b] = truncated
        world[2, b] = n_done > 0 or truncated or switch
        n_attention += world[2, b]
    return n_attention
