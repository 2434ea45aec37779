"""Distances over a whole control step, from the positions after every physics substep.

Within a substep motion is linear, so the closest approach of two discs, and of a disc and a
wall segment, is exact there: a fast head-on pass that a check at the step's end alone would
miss is still a collision (docs/definitions.md §1). :func:`swept_distances` measures one world,
:func:`swept_distances_batch` a batch of worlds of one layout in one compiled call.
"""

from __future__ import annotations

import numba as nb
import numpy as np


def swept_distances(
    traj: np.ndarray,
    radii: np.ndarray,
    robots: np.ndarray,
    is_robot: np.ndarray,
    active: np.ndarray,
    segments: np.ndarray,
    wall_half_thickness: float,
    goals: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Distances of each robot over a whole step, from the substep positions ``traj``.

    Within a substep motion is linear, so the closest approach of two discs is exact there.

    Returns, for each robot in ``robots`` (``(R,)`` arrays, m):
        * the smallest surface distance to any active human during the step (+inf if none),
        * the smallest surface distance to a wall (+inf if none),
        * the smallest surface distance to another active robot (+inf if none),
        * the smallest distance from its centre to its goal during the step.
    """
    return _swept(
        np.ascontiguousarray(traj, dtype=np.float64),
        np.ascontiguousarray(radii, dtype=np.float64),
        np.ascontiguousarray(robots, dtype=np.int64),
        np.ascontiguousarray(is_robot, dtype=np.bool_),
        np.ascontiguousarray(active, dtype=np.bool_),
        np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4),
        float(wall_half_thickness),
        np.ascontiguousarray(goals, dtype=np.float64),
    )


def swept_distances_batch(
    traj: np.ndarray,
    radii: np.ndarray,
    robots: np.ndarray,
    is_robot: np.ndarray,
    active: np.ndarray,
    segments: np.ndarray,
    n_segments: np.ndarray,
    wall_half_thickness: float,
    goals: np.ndarray,
) -> np.ndarray:
    """:func:`swept_distances` of ``B`` worlds of one layout at once, in one compiled call.

    Args:
        traj: ``(B, substeps + 1, A, 2)`` substep positions of each world (m).
        radii: ``(B, A)`` (m).
        robots: ``(R,)`` the robots' indices, the same in every world.
        is_robot: ``(A,)`` which agents are robots.
        active: ``(B, A)`` which agents are in each world.
        segments: ``(B, S, 4)`` walls (m); world ``b`` has ``n_segments[b]`` of them.
        n_segments: ``(B,)``.
        wall_half_thickness: half the walls' thickness (m).
        goals: ``(B, A, 2)`` (m).

    Returns:
        ``(4, B, R)``: the human, wall, robot and goal distances of :func:`swept_distances`
        (m), world by world, bit for bit.
    """
    return swept_batch_kernel(
        np.ascontiguousarray(traj, dtype=np.float64),
        np.ascontiguousarray(radii, dtype=np.float64),
        np.ascontiguousarray(robots, dtype=np.int64),
        np.ascontiguousarray(is_robot, dtype=np.bool_),
        np.ascontiguousarray(active, dtype=np.bool_),
        np.ascontiguousarray(segments, dtype=np.float64),
        np.ascontiguousarray(n_segments, dtype=np.int64),
        float(wall_half_thickness),
        np.ascontiguousarray(goals, dtype=np.float64),
    )


@nb.njit(cache=True)
def _point_segment(px, py, ax, ay, bx, by):  # pragma: no cover - compiled
    ex = bx - ax
    ey = by - ay
    len_sq = ex * ex + ey * ey
    t = 0.0
    if len_sq > 0.0:
        t = ((px - ax) * ex + (py - ay) * ey) / len_sq
        t = min(max(t, 0.0), 1.0)
    dx = px - (ax + t * ex)
    dy = py - (ay + t * ey)
    return np.sqrt(dx * dx + dy * dy)


@nb.njit(cache=True)
def _segment_segment(p0x, p0y, p1x, p1y, ax, ay, bx, by):  # pragma: no cover - compiled
    # proper crossing: the two segments intersect, distance 0
    d1 = (bx - ax) * (p0y - ay) - (by - ay) * (p0x - ax)
    d2 = (bx - ax) * (p1y - ay) - (by - ay) * (p1x - ax)
    d3 = (p1x - p0x) * (ay - p0y) - (p1y - p0y) * (ax - p0x)
    d4 = (p1x - p0x) * (by - p0y) - (p1y - p0y) * (bx - p0x)
    if d1 * d2 < 0.0 and d3 * d4 < 0.0:
        return 0.0
    return min(
        min(_point_segment(p0x, p0y, ax, ay, bx, by), _point_segment(p1x, p1y, ax, ay, bx, by)),
        min(_point_segment(ax, ay, p0x, p0y, p1x, p1y), _point_segment(bx, by, p0x, p0y, p1x, p1y)),
    )


@nb.njit(cache=True)
def _swept(traj, radii, robots, is_robot, active, segs, half, goals):  # pragma: no cover
    n_r = robots.shape[0]
    out = np.full((4, n_r), np.inf)
    _swept_world(traj, radii, robots, is_robot, active, segs, segs.shape[0], half, goals, out)
    return out[0], out[1], out[2], out[3]


@nb.njit(cache=True)
def swept_batch_kernel(
    traj, radii, robots, is_robot, active, segs, n_seg, half, goals
):  # pragma: no cover - compiled
    """:func:`swept_distances_batch` for arrays already of its dtypes (C-contiguous or views)."""
    out = np.full((4, traj.shape[0], robots.shape[0]), np.inf)
    for b in range(traj.shape[0]):
        if n_seg[b] < 0 or n_seg[b] > segs.shape[1]:
            raise ValueError("n_segments must lie between 0 and the number of segment rows")
        _swept_world(
            traj[b],
            radii[b],
            robots,
            is_robot,
            active[b],
            segs[b],
            n_seg[b],
            half,
            goals[b],
            out[:, b],
        )
    return out


@nb.njit(cache=True)
def _swept_world(
    traj, radii, robots, is_robot, active, segs, n_seg, half, goals, out
):  # pragma: no cover - compiled
    """One world's swept distances, written into ``out`` ``(4, R)`` (filled with +inf).

    The rows are the human, wall, robot and goal distances of :func:`swept_distances` (m).
    """
    n_sub = traj.shape[0] - 1
    n_agents = traj.shape[1]
    d_human = out[0]
    d_wall = out[1]
    d_robot = out[2]
    d_goal = out[3]
    for r in range(robots.shape[0]):
        i = robots[r]
        for j in range(n_agents):
            if j == i or not active[j]:
                continue
            best = np.inf
            for s in range(n_sub):
                # relative motion is linear within a substep: closest approach in closed form
                ax = traj[s, j, 0] - traj[s, i, 0]
                ay = traj[s, j, 1] - traj[s, i, 1]
                wx = traj[s + 1, j, 0] - traj[s + 1, i, 0] - ax
                wy = traj[s + 1, j, 1] - traj[s + 1, i, 1] - ay
                ww = wx * wx + wy * wy
                t = 0.0
                if ww > 0.0:
                    t = min(max(-(ax * wx + ay * wy) / ww, 0.0), 1.0)
                cx = ax + t * wx
                cy = ay + t * wy
                best = min(best, np.sqrt(cx * cx + cy * cy))
            surface = best - radii[i] - radii[j]
            if is_robot[j]:
                d_robot[r] = min(d_robot[r], surface)
            else:
                d_human[r] = min(d_human[r], surface)
        for k in range(n_seg):
            for s in range(n_sub):
                d = _segment_segment(
                    traj[s, i, 0],
                    traj[s, i, 1],
                    traj[s + 1, i, 0],
                    traj[s + 1, i, 1],
                    segs[k, 0],
                    segs[k, 1],
                    segs[k, 2],
                    segs[k, 3],
                )
                d_wall[r] = min(d_wall[r], d - radii[i] - half)
        gx = goals[i, 0]
        gy = goals[i, 1]
        for s in range(n_sub):
            d = _point_segment(
                gx, gy, traj[s, i, 0], traj[s, i, 1], traj[s + 1, i, 0], traj[s + 1, i, 1]
            )
            d_goal[r] = min(d_goal[r], d)
