"""Per-agent observations, built for all agents of a world in one compiled call.

An observation is a ``dict[str, np.ndarray]`` of float32 arrays (with a leading batch
dimension ``N`` when stacked for a planner):

====================== ========= =====================================================
key                    shape     meaning (unit)
====================== ========= =====================================================
``position``           (2,)      the agent's centre, world frame (m)
``velocity``           (2,)      its current velocity, world frame (m/s)
``goal``               (2,)      its goal, world frame (m)
``v_max``              (1,)      its speed limit, also its preferred speed (m/s)
``heading``            (1,)      direction of its last non-zero velocity (rad)
``radius``             (1,)      its disc radius (m)
``neighbor_position``  (K, 2)    sensed neighbours' centres relative to the agent (m)
``neighbor_velocity``  (K, 2)    their velocities, world frame (m/s)
``neighbor_radius``    (K,)      their radii (m)
``neighbor_mask``      (K,)      1 for a sensed neighbour, 0 for padding
``obstacle_segments``  (M, 4)    nearby wall segments ``(x1, y1, x2, y2)`` relative (m)
``obstacle_mask``      (M,)      1 for a segment, 0 for padding
====================== ========= =====================================================

Neighbours are the agents whose centres lie strictly within the observer's sensing range,
nearest first (ties by index), at most ``K``; padding rows are zero. Segments are those whose
nearest point lies within the range, nearest first, at most ``M``. Relative values are
computed in float32 from float32 positions, as RVO2 does. Values are clipped to the space's
finite bounds so that ``observation_space.contains(obs)`` always holds.
"""

from __future__ import annotations

import dataclasses

import numba as nb
import numpy as np
from gymnasium import spaces

SELF_KEYS = ("position", "velocity", "goal", "v_max", "heading", "radius")
MAX_SPEED_BOUND = 10.0  # m/s: the observation space's velocity bound, far above any v_max


@dataclasses.dataclass(frozen=True)
class ObservationShape:
    """Sizes and bounds of one agent's observation space.

    Attributes:
        max_neighbors: ``K``, rows of neighbour data.
        max_obstacles: ``M``, rows of obstacle segments.
        extent: half-width of the square that bounds every position (m).
    """

    max_neighbors: int
    max_obstacles: int
    extent: float

    def space(self) -> spaces.Dict:
        """The gymnasium ``Dict`` space of this observation."""
        k, m, e = self.max_neighbors, self.max_obstacles, np.float32(self.extent)
        v = np.float32(MAX_SPEED_BOUND)

        def box(lo: float, hi: float, shape: tuple[int, ...]) -> spaces.Box:
            return spaces.Box(np.float32(lo), np.float32(hi), shape=shape, dtype=np.float32)

        return spaces.Dict(
            {
                "position": box(-e, e, (2,)),
                "velocity": box(-v, v, (2,)),
                "goal": box(-e, e, (2,)),
                "v_max": box(0.0, v, (1,)),
                "heading": box(-np.pi, np.pi, (1,)),
                "radius": box(0.0, e, (1,)),
                "neighbor_position": box(-2 * e, 2 * e, (k, 2)),
                "neighbor_velocity": box(-v, v, (k, 2)),
                "neighbor_radius": box(0.0, e, (k,)),
                "neighbor_mask": box(0.0, 1.0, (k,)),
                "obstacle_segments": box(-2 * e, 2 * e, (m, 4)),
                "obstacle_mask": box(0.0, 1.0, (m,)),
            }
        )


def observe(
    positions: np.ndarray,
    velocities: np.ndarray,
    goals: np.ndarray,
    v_max: np.ndarray,
    headings: np.ndarray,
    radii: np.ndarray,
    observers: np.ndarray,
    sensing_range: np.ndarray,
    max_neighbors: int,
    *,
    sees_robots: np.ndarray | None = None,
    is_robot: np.ndarray | None = None,
    active: np.ndarray | None = None,
    segments: np.ndarray | None = None,
    max_obstacles: int = 0,
    extent: float = 1e4,
) -> dict[str, np.ndarray]:
    """Build the stacked observations of ``observers`` from raw state arrays.

    This is the function the environment uses; it is public so that a planner can be fed
    from plain arrays (the ORCA oracle test does).

    Args:
        positions, velocities, goals: ``(A, 2)`` for all ``A`` agents of the world (m, m/s).
        v_max, headings, radii: ``(A,)`` (m/s, rad, m).
        observers: ``(N,)`` indices of the agents to observe for.
        sensing_range: ``(N,)`` sensing range of each observer (m).
        max_neighbors: ``K``.
        sees_robots: ``(N,)`` whether each observer perceives robots (default: all do).
        is_robot: ``(A,)`` which agents are robots (default: none).
        active: ``(A,)`` which agents are in the world (default: all).
        segments: ``(S, 4)`` static wall segments, world frame (m).
        max_obstacles: ``M``.
        extent: half-width of the position bounds used for clipping (m).
    """
    n_agents = positions.shape[0]
    observers = np.asarray(observers, dtype=np.int64)
    n = observers.shape[0]
    if sees_robots is None:
        sees_robots = np.ones(n, dtype=np.bool_)
    if is_robot is None:
        is_robot = np.zeros(n_agents, dtype=np.bool_)
    if active is None:
        active = np.ones(n_agents, dtype=np.bool_)
    if segments is None:
        segments = np.zeros((0, 4), dtype=np.float32)
    pos32 = np.ascontiguousarray(positions, dtype=np.float32)
    vel32 = np.ascontiguousarray(velocities, dtype=np.float32)
    rad32 = np.ascontiguousarray(radii, dtype=np.float32)
    nbr_pos = np.zeros((n, max_neighbors, 2), dtype=np.float32)
    nbr_vel = np.zeros((n, max_neighbors, 2), dtype=np.float32)
    nbr_rad = np.zeros((n, max_neighbors), dtype=np.float32)
    nbr_mask = np.zeros((n, max_neighbors), dtype=np.float32)
    seg_rel = np.zeros((n, max_obstacles, 4), dtype=np.float32)
    seg_mask = np.zeros((n, max_obstacles), dtype=np.float32)
    _fill_neighbors(
        pos32,
        vel32,
        rad32,
        observers,
        np.ascontiguousarray(sensing_range, dtype=np.float32),
        np.ascontiguousarray(sees_robots, dtype=np.bool_),
        np.ascontiguousarray(is_robot, dtype=np.bool_),
        np.ascontiguousarray(active, dtype=np.bool_),
        nbr_pos,
        nbr_vel,
        nbr_rad,
        nbr_mask,
    )
    if max_obstacles and segments.shape[0]:
        _fill_segments(
            pos32,
            observers,
            np.ascontiguousarray(sensing_range, dtype=np.float32),
            np.ascontiguousarray(segments, dtype=np.float32),
            seg_rel,
            seg_mask,
        )
    e = np.float32(extent)
    vb = np.float32(MAX_SPEED_BOUND)
    return {
        "position": np.clip(pos32[observers], -e, e),
        "velocity": np.clip(vel32[observers], -vb, vb),
        "goal": np.clip(np.asarray(goals, dtype=np.float32)[observers], -e, e),
        "v_max": np.asarray(v_max, dtype=np.float32)[observers][:, None],
        "heading": np.asarray(headings, dtype=np.float32)[observers][:, None],
        "radius": rad32[observers][:, None],
        "neighbor_position": np.clip(nbr_pos, -2 * e, 2 * e),
        "neighbor_velocity": np.clip(nbr_vel, -vb, vb),
        "neighbor_radius": nbr_rad,
        "neighbor_mask": nbr_mask,
        "obstacle_segments": np.clip(seg_rel, -2 * e, 2 * e),
        "obstacle_mask": seg_mask,
    }


@nb.njit(cache=True)
def _fill_neighbors(
    pos, vel, rad, observers, rng, sees_robots, is_robot, active, out_pos, out_vel, out_rad, out_mask
):  # pragma: no cover - compiled
    n_agents = pos.shape[0]
    k_max = out_pos.shape[1]
    dist_sq = np.empty(n_agents, dtype=np.float32)
    order = np.empty(n_agents, dtype=np.int64)
    for r in range(observers.shape[0]):
        i = observers[r]
        range_sq = rng[r] * rng[r]
        count = 0
        for j in range(n_agents):
            if j == i or not active[j] or (is_robot[j] and not sees_robots[r]):
                continue
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            d = dx * dx + dy * dy
            if d < range_sq:
                # insertion sort keeps the list ordered by distance, then index
                m = count
                while m > 0 and dist_sq[m - 1] > d:
                    dist_sq[m] = dist_sq[m - 1]
                    order[m] = order[m - 1]
                    m -= 1
                dist_sq[m] = d
                order[m] = j
                count += 1
        for m in range(min(count, k_max)):
            j = order[m]
            out_pos[r, m, 0] = pos[j, 0] - pos[i, 0]
            out_pos[r, m, 1] = pos[j, 1] - pos[i, 1]
            out_vel[r, m, 0] = vel[j, 0]
            out_vel[r, m, 1] = vel[j, 1]
            out_rad[r, m] = rad[j]
            out_mask[r, m] = 1.0


@nb.njit(cache=True)
def _fill_segments(pos, observers, rng, segs, out, out_mask):  # pragma: no cover - compiled
    n_seg = segs.shape[0]
    m_max = out.shape[1]
    dist_sq = np.empty(n_seg, dtype=np.float32)
    order = np.empty(n_seg, dtype=np.int64)
    for r in range(observers.shape[0]):
        i = observers[r]
        px = pos[i, 0]
        py = pos[i, 1]
        range_sq = rng[r] * rng[r]
        count = 0
        for s in range(n_seg):
            ax = segs[s, 0] - px
            ay = segs[s, 1] - py
            bx = segs[s, 2] - px
            by = segs[s, 3] - py
            ex = bx - ax
            ey = by - ay
            len_sq = ex * ex + ey * ey
            t = np.float32(0.0)
            if len_sq > 0:
                t = -(ax * ex + ay * ey) / len_sq
                t = min(max(t, np.float32(0.0)), np.float32(1.0))
            cx = ax + t * ex
            cy = ay + t * ey
            d = cx * cx + cy * cy
            if d < range_sq:
                m = count
                while m > 0 and dist_sq[m - 1] > d:
                    dist_sq[m] = dist_sq[m - 1]
                    order[m] = order[m - 1]
                    m -= 1
                dist_sq[m] = d
                order[m] = s
                count += 1
        for m in range(min(count, m_max)):
            s = order[m]
            out[r, m, 0] = segs[s, 0] - px
            out[r, m, 1] = segs[s, 1] - py
            out[r, m, 2] = segs[s, 2] - px
            out[r, m, 3] = segs[s, 3] - py
            out_mask[r, m] = 1.0
