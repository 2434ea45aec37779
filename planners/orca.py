"""The ``orca`` and ``orca_full`` planners: ORCA, a float32 port of the RVO2 library.

Installed as ``crowdbench_planners.orca`` (the package name of the ``planners/`` folder).

Optimal reciprocal collision avoidance (van den Berg, Guy, Lin & Manocha, "Reciprocal n-body
collision avoidance", ISRR 2011), as RVO2 2.0.3 computes it in ``Agent::computeNewVelocity``:
one ORCA half-plane per obstacle edge, then one per neighbour, then the velocity closest to
the preferred one inside the speed disc (``linearProgram2``), or, when the half-planes leave
no room, the velocity that least violates the agent lines while keeping the obstacle lines
(``linearProgram3``).

The port keeps RVO2's float32 arithmetic in RVO2's operation order (``v / s`` is ``v * (1/s)``,
``normalize(v)`` is ``v * (1/|v|)``, no fused multiply-add), so that it gives RVO2's velocities
bit for bit on agent-only scenes and among axis-aligned walls, and within float32 rounding
among oblique walls (``tests/test_orca.py`` checks both against ``pyrvo``).

Deviations from RVO2, all about obstacles, because a planner sees walls only as the segments of
its observation, relative to itself:

* Each observed segment is one 2-vertex RVO2 obstacle (both vertices convex, each the other's
  ``next_`` and ``previous_``), as ``RVOSimulator::addObstacle`` builds it from two vertices.
  Walls that share an end point are therefore not joined into a polygon: a concave corner is
  two convex segment ends, and RVO2's non-convex-vertex branches never run.
* RVO2 splits a segment that crosses the supporting line of another when it builds its
  obstacle k-d tree; the port does not. Scenes whose segments' lines do not cut other
  segments (a single wall, parallel walls) are unaffected.
* The segment's direction and vector ``b - a`` are computed from the relative end points,
  ``(b - p) - (a - p)``, which may differ from RVO2's world-frame ``b - a`` by a rounding
  (not at all for axis-aligned walls). Obstacle neighbours are filtered and sorted with
  RVO2's distances (``insertObstacleNeighbor``) on those relative values.

Neighbours come from the observation, nearest first, exactly as RVO2's k-d tree query orders
them (``insertAgentNeighbor``), except that exact distance ties are broken by agent index, not
by tree order.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numba as nb
import numpy as np

from crowdbench.config import param
from crowdbench.planner import Observation, Planner, Sensing, preferred_velocity

# RVO2's constants, as float32 so that numba keeps every operation in float32.
_ZERO = np.float32(0.0)
_ONE = np.float32(1.0)
_HALF = np.float32(0.5)
_EPS = np.float32(0.00001)  # RVO_EPSILON = 0.00001F
_INF = np.float32(np.inf)


# CrowdSim's ORCA inflates every radius by 0.01 m plus its ``safety_space`` of 0.15 m
# (crowd_nav/policy/orca.py: ``radius + 0.01 + self.safety_space``, for itself and for every
# agent it avoids): the ORCA agents of CrowdNav and CrowdNav++ plan 0.32 m of clearance per pair.
CROWDSIM_INFLATION = 0.16  # m
# RVO2's own agents, as its examples and pyrvo build them: no inflation, 10 neighbours
RVO2_PLAIN: dict[str, Any] = {"radius_inflation": 0.0, "max_neighbors": 10}
_ALL = np.iinfo(np.int32).max  # the kernel's max_neighbors when every observed one is avoided


@dataclasses.dataclass(frozen=True)
class ORCAParams:
    """Parameters of ORCA: RVO2's agent parameters, CrowdSim's inflation, the reciprocal share.

    The defaults are ORCA as CrowdSim (the CrowdNav / CrowdNav++ simulator) runs it, for its
    humans and for its ORCA robot (docs/definitions.md, sections 2 and 7): neighbours within
    10 m, every one of them avoided (CrowdSim sets ``max_neighbors`` to the number of humans),
    5 s horizons for agents and walls, each agent's radius and each neighbour's inflated by
    ``radius_inflation`` = 0.16 m, and half of each avoidance taken (``responsibility`` 0.5),
    as RVO2 does. ``ORCA(**RVO2_PLAIN)`` is RVO2's agent exactly (no inflation, at most 10
    neighbours), bit for bit (``tests/test_orca.py``). ``max_obstacles`` 16 holds the walls of
    the shipped scenes around any agent; RVO2 itself has no cap.
    """

    neighbor_dist: float = param(
        10.0, doc="centre distance within which neighbours are taken into account", unit="m", gt=0.0
    )
    max_neighbors: int | None = param(
        None,
        doc="how many of the nearest observed neighbours are avoided (null: every one, as "
        "CrowdSim does; RVO2's examples: 10)",
        ge=0,
    )
    time_horizon: float = param(
        5.0, doc="horizon over which collisions with other agents are avoided", unit="s", gt=0.0
    )
    time_horizon_obst: float = param(
        5.0, doc="horizon over which collisions with walls are avoided", unit="s", gt=0.0
    )
    responsibility: float = param(
        0.5,
        doc="share of each pairwise avoidance this agent takes: 0.5 reciprocal (RVO2), 1 alone",
        gt=0.0,
        le=1.0,
    )
    radius_inflation: float = param(
        CROWDSIM_INFLATION,
        doc="added to this agent's radius and to every neighbour's inside ORCA (CrowdSim: "
        "0.01 + safety_space 0.15; 0 for RVO2's agents)",
        unit="m",
        ge=0.0,
        le=5.0,
    )
    safety_margin: float = param(
        0.0,
        doc="added to this agent's radius only, in every avoidance constraint",
        unit="m",
        ge=0.0,
        le=5.0,
    )
    max_obstacles: int = param(
        16, doc="how many of the nearest wall segments are observed and avoided", ge=0
    )


@dataclasses.dataclass(frozen=True)
class ORCAFullParams(ORCAParams):
    """ORCA for an agent that nobody avoids: it takes the whole avoidance.

    ``responsibility`` 1.0 because the humans of the invisible-robot suites do not see the
    robot, so nobody takes the other half; a 5 cm ``safety_margin`` absorbs the one-step lag
    between the velocity ORCA plans and the one the humans' planner then chooses.
    """

    responsibility: float = param(
        1.0,
        doc="share of each pairwise avoidance this agent takes: 0.5 reciprocal (RVO2), 1 alone",
        gt=0.0,
        le=1.0,
    )
    safety_margin: float = param(
        0.05, doc="added to the agent's radius in every avoidance constraint", unit="m", ge=0.0
    )


class ORCA(Planner):
    """Optimal reciprocal collision avoidance, RVO2's algorithm for every row of the batch.

    The preferred velocity is :func:`crowdbench.planner.preferred_velocity` (toward the goal at
    ``v_max``), the speed limit is ``v_max``, and RVO2's time step is the ``dt`` given to
    :meth:`reset` (used only when two agents already overlap).
    """

    Params = ORCAParams
    stateless = True  # one compiled pass per row

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        p = self.params
        # the kernel's scalar arguments, float32 as RVO2 stores them
        self._constants = (
            np.float32(p.neighbor_dist),
            _ALL if p.max_neighbors is None else p.max_neighbors,
            np.float32(p.time_horizon),
            np.float32(p.time_horizon_obst),
            np.float32(p.responsibility),
            np.float32(p.radius_inflation),
            np.float32(p.safety_margin),
        )

    def sensing(self) -> Sensing:
        """RVO2's neighbourhood: ``max_neighbors`` agents (null: all) within ``neighbor_dist``."""
        p = self.params
        return Sensing(
            range=p.neighbor_dist, max_neighbors=p.max_neighbors, max_obstacles=p.max_obstacles
        )

    def act(self, obs: Observation) -> np.ndarray:
        """ORCA velocities ``(N, 2)`` in m/s, float32, for the ``N`` observed agents."""
        pref = preferred_velocity(obs)
        n = pref.shape[0]
        segments = obs.get("obstacle_segments")
        if segments is None:
            segments = np.zeros((n, 0, 4), dtype=np.float32)
            segment_mask = np.zeros((n, 0), dtype=np.float32)
        else:
            segment_mask = obs["obstacle_mask"]
        out = np.empty((n, 2), dtype=np.float32)
        orca_velocities(
            _f32(obs["velocity"]),
            pref,
            _f32(obs["v_max"]),
            _f32(obs["radius"]),
            _f32(obs["neighbor_position"]),
            _f32(obs["neighbor_velocity"]),
            _f32(obs["neighbor_radius"]),
            _f32(obs["neighbor_mask"]),
            _f32(segments),
            _f32(segment_mask),
            *self._constants,
            np.float32(self.dt),
            out,
        )
        return out


class ORCAFull(ORCA):
    """ORCA taking all of the avoidance (responsibility 1, 5 cm margin), for unseen robots."""

    Params = ORCAFullParams


def _f32(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float32)


@nb.njit(cache=True, error_model="numpy")
def orca_velocities(
    velocity: np.ndarray,
    pref_velocity: np.ndarray,
    v_max: np.ndarray,
    radius: np.ndarray,
    nbr_pos: np.ndarray,
    nbr_vel: np.ndarray,
    nbr_rad: np.ndarray,
    nbr_mask: np.ndarray,
    segments: np.ndarray,
    segment_mask: np.ndarray,
    neighbor_dist: np.float32,
    max_neighbors: int,
    time_horizon: np.float32,
    time_horizon_obst: np.float32,
    responsibility: np.float32,
    radius_inflation: np.float32,
    safety_margin: np.float32,
    time_step: np.float32,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Write into ``out`` (N, 2) the ORCA velocity (m/s) of each of the ``N`` rows.

    Arrays are float32, shaped as the observation's keys (``v_max`` and ``radius`` ``(N, 1)``,
    ``pref_velocity`` ``(N, 2)``); scalars are float32 in m, s and m/s. This is RVO2's
    ``Agent::computeNeighbors`` (obstacle part) and ``Agent::computeNewVelocity`` per row.
    """
    n = velocity.shape[0]
    k_max = min(nbr_pos.shape[1], max_neighbors)
    m_max = segments.shape[1]
    n_cap = 2 * m_max + k_max
    lines = np.empty((n_cap, 4), dtype=np.float32)  # (direction x, y, point x, y) per line
    proj = np.empty((n_cap, 4), dtype=np.float32)
    obst_dist = np.empty(2 * m_max, dtype=np.float32)
    obst_edge = np.empty(2 * m_max, dtype=np.int64)  # 2 * segment + (1 for edge b -> a)
    range_sq = neighbor_dist * neighbor_dist
    inv_th = _ONE / time_horizon
    inv_tho = _ONE / time_horizon_obst
    for r in range(n):
        vx = velocity[r, 0]
        vy = velocity[r, 1]
        max_speed = v_max[r, 0]
        # RVO2's radius of this agent: inflated as CrowdSim adds it (an RVO2 radius), then the
        # margin that only this agent keeps
        rad = (radius[r, 0] + radius_inflation) + safety_margin

        # Obstacle neighbours: KdTree::queryObstacleTreeRecursive keeps an edge only when the
        # agent is on its right (leftOf < 0) and its line is in range; insertObstacleNeighbor
        # then sorts the edges by their distance.
        obst_range = time_horizon_obst * max_speed + rad
        obst_range_sq = obst_range * obst_range
        n_obst = 0
        for m in range(m_max):
            if segment_mask[r, m] == _ZERO:
                continue
            for rev in range(2):
                if rev == 0:
                    p1x, p1y = segments[r, m, 0], segments[r, m, 1]
                    p2x, p2y = segments[r, m, 2], segments[r, m, 3]
                else:
                    p1x, p1y = segments[r, m, 2], segments[r, m, 3]
                    p2x, p2y = segments[r, m, 0], segments[r, m, 1]
                ex = p2x - p1x
                ey = p2y - p1y
                len_sq = ex * ex + ey * ey
                left_of = p1x * ey - p1y * ex  # leftOf(p1, p2, position) = det(p1 - pos, e)
                if not (left_of * left_of / len_sq < obst_range_sq and left_of < _ZERO):
                    continue
                t = (-p1x * ex + -p1y * ey) / len_sq
                if t < _ZERO:
                    d = p1x * p1x + p1y * p1y
                elif t > _ONE:
                    d = p2x * p2x + p2y * p2y
                else:
                    qx = -(p1x + t * ex)
                    qy = -(p1y + t * ey)
                    d = qx * qx + qy * qy
                if d < obst_range_sq:
                    i = n_obst
                    while i != 0 and d < obst_dist[i - 1]:
                        obst_dist[i] = obst_dist[i - 1]
                        obst_edge[i] = obst_edge[i - 1]
                        i -= 1
                    obst_dist[i] = d
                    obst_edge[i] = 2 * m + rev
                    n_obst += 1

        n_lines = 0
        for o in range(n_obst):
            m = obst_edge[o] // 2
            if obst_edge[o] % 2 == 0:
                p1x, p1y = segments[r, m, 0], segments[r, m, 1]
                p2x, p2y = segments[r, m, 2], segments[r, m, 3]
            else:
                p1x, p1y = segments[r, m, 2], segments[r, m, 3]
                p2x, p2y = segments[r, m, 0], segments[r, m, 1]
            n_lines = _obstacle_line(p1x, p1y, p2x, p2y, vx, vy, rad, inv_tho, lines, n_lines)
        num_obst_lines = n_lines

        for k in range(k_max):
            if nbr_mask[r, k] == _ZERO:
                continue
            rpx = nbr_pos[r, k, 0]
            rpy = nbr_pos[r, k, 1]
            dist_sq = rpx * rpx + rpy * rpy
            if not dist_sq < range_sq:
                continue  # RVO2 avoids only the neighbours within neighbor_dist
            rvx = vx - nbr_vel[r, k, 0]
            rvy = vy - nbr_vel[r, k, 1]
            combined = rad + (nbr_rad[r, k] + radius_inflation)
            combined_sq = combined * combined
            if dist_sq > combined_sq:
                # No collision: w is the vector from the cut-off centre to the relative velocity
                wx = rvx - inv_th * rpx
                wy = rvy - inv_th * rpy
                w_len_sq = wx * wx + wy * wy
                dot = wx * rpx + wy * rpy
                if dot < _ZERO and dot * dot > combined_sq * w_len_sq:
                    # project on the cut-off circle
                    w_len = np.sqrt(w_len_sq)
                    inv = _ONE / w_len
                    unit_x = wx * inv
                    unit_y = wy * inv
                    dir_x = unit_y
                    dir_y = -unit_x
                    scale = combined * inv_th - w_len
                    ux = scale * unit_x
                    uy = scale * unit_y
                else:
                    # project on the legs
                    leg = np.sqrt(dist_sq - combined_sq)
                    inv = _ONE / dist_sq
                    if rpx * wy - rpy * wx > _ZERO:
                        dir_x = (rpx * leg - rpy * combined) * inv
                        dir_y = (rpx * combined + rpy * leg) * inv
                    else:
                        dir_x = -(rpx * leg + rpy * combined) * inv
                        dir_y = -(-rpx * combined + rpy * leg) * inv
                    dot = rvx * dir_x + rvy * dir_y
                    ux = dot * dir_x - rvx
                    uy = dot * dir_y - rvy
            else:
                # Collision: project on the cut-off circle of time time_step
                inv_ts = _ONE / time_step
                wx = rvx - inv_ts * rpx
                wy = rvy - inv_ts * rpy
                w_len = np.sqrt(wx * wx + wy * wy)
                inv = _ONE / w_len
                unit_x = wx * inv
                unit_y = wy * inv
                dir_x = unit_y
                dir_y = -unit_x
                scale = combined * inv_ts - w_len
                ux = scale * unit_x
                uy = scale * unit_y
            # RVO2: point = velocity + 0.5 * u; the 0.5 is this agent's share
            lines[n_lines, 0] = dir_x
            lines[n_lines, 1] = dir_y
            lines[n_lines, 2] = vx + responsibility * ux
            lines[n_lines, 3] = vy + responsibility * uy
            n_lines += 1

        fail, res_x, res_y = _linear_program2(
            lines, n_lines, max_speed, pref_velocity[r, 0], pref_velocity[r, 1], False
        )
        if fail < n_lines:
            res_x, res_y = _linear_program3(
                lines, n_lines, num_obst_lines, fail, max_speed, res_x, res_y, proj
            )
        out[r, 0] = res_x
        out[r, 1] = res_y


@nb.njit(cache=True, error_model="numpy")
def _obstacle_line(
    p1x: np.float32,
    p1y: np.float32,
    p2x: np.float32,
    p2y: np.float32,
    vx: np.float32,
    vy: np.float32,
    rad: np.float32,
    inv_tho: np.float32,
    lines: np.ndarray,
    n_lines: int,
) -> int:  # pragma: no cover - compiled
    """Append the ORCA line of obstacle edge p1 -> p2 (relative, m); return the line count.

    RVO2's obstacle loop body for a 2-vertex obstacle: vertex 1 is ``obstacle1`` (direction
    ``d``), vertex 2 its ``next_`` and ``previous_`` (direction ``-d``), both convex.
    """
    # Already covered by the lines of nearer edges?
    cx = inv_tho * rad
    for j in range(n_lines):
        ldx = lines[j, 0]
        ldy = lines[j, 1]
        ax = inv_tho * p1x - lines[j, 2]
        ay = inv_tho * p1y - lines[j, 3]
        bx = inv_tho * p2x - lines[j, 2]
        by = inv_tho * p2y - lines[j, 3]
        if ax * ldy - ay * ldx - cx >= -_EPS and bx * ldy - by * ldx - cx >= -_EPS:
            return n_lines

    dist_sq1 = p1x * p1x + p1y * p1y
    dist_sq2 = p2x * p2x + p2y * p2y
    radius_sq = rad * rad
    ovx = p2x - p1x  # obstacleVector
    ovy = p2y - p1y
    inv_len = _ONE / np.sqrt(ovx * ovx + ovy * ovy)
    d1x = ovx * inv_len  # obstacle1->direction_ = normalize(p2 - p1)
    d1y = ovy * inv_len
    s = (-p1x * ovx + -p1y * ovy) / (ovx * ovx + ovy * ovy)
    qx = -p1x - s * ovx
    qy = -p1y - s * ovy
    dist_sq_line = qx * qx + qy * qy

    if s < _ZERO and dist_sq1 <= radius_sq:
        # collision with the left vertex
        inv = _ONE / np.sqrt(p1y * p1y + p1x * p1x)
        return _push(lines, n_lines, -p1y * inv, p1x * inv, _ZERO, _ZERO)
    if s > _ONE and dist_sq2 <= radius_sq:
        # collision with the right vertex, unless the neighbouring edge takes care of it
        if p2x * -d1y - p2y * -d1x >= _ZERO:
            inv = _ONE / np.sqrt(p2y * p2y + p2x * p2x)
            return _push(lines, n_lines, -p2y * inv, p2x * inv, _ZERO, _ZERO)
        return n_lines
    if s >= _ZERO and s <= _ONE and dist_sq_line <= radius_sq:
        # collision with the segment
        return _push(lines, n_lines, -d1x, -d1y, _ZERO, _ZERO)

    # No collision: legs. When viewed obliquely both legs come from one vertex (o1 == o2).
    if s < _ZERO and dist_sq_line <= radius_sq:
        o1_is_2 = False
        o2_is_2 = False
        leg = np.sqrt(dist_sq1 - radius_sq)
        inv = _ONE / dist_sq1
        llx = (p1x * leg - p1y * rad) * inv
        lly = (p1x * rad + p1y * leg) * inv
        rlx = (p1x * leg + p1y * rad) * inv
        rly = (-p1x * rad + p1y * leg) * inv
    elif s > _ONE and dist_sq_line <= radius_sq:
        o1_is_2 = True
        o2_is_2 = True
        leg = np.sqrt(dist_sq2 - radius_sq)
        inv = _ONE / dist_sq2
        llx = (p2x * leg - p2y * rad) * inv
        lly = (p2x * rad + p2y * leg) * inv
        rlx = (p2x * leg + p2y * rad) * inv
        rly = (-p2x * rad + p2y * leg) * inv
    else:
        o1_is_2 = False
        o2_is_2 = True
        leg1 = np.sqrt(dist_sq1 - radius_sq)
        inv1 = _ONE / dist_sq1
        llx = (p1x * leg1 - p1y * rad) * inv1
        lly = (p1x * rad + p1y * leg1) * inv1
        leg2 = np.sqrt(dist_sq2 - radius_sq)
        inv2 = _ONE / dist_sq2
        rlx = (p2x * leg2 + p2y * rad) * inv2
        rly = (-p2x * rad + p2y * leg2) * inv2

    # directions of obstacle1, of its previous_ (the other vertex) and of obstacle2
    if o1_is_2:
        o1dx, o1dy = -d1x, -d1y
        o1px, o1py = p2x, p2y
    else:
        o1dx, o1dy = d1x, d1y
        o1px, o1py = p1x, p1y
    if o2_is_2:
        o2dx, o2dy = -d1x, -d1y
        o2px, o2py = p2x, p2y
    else:
        o2dx, o2dy = d1x, d1y
        o2px, o2py = p1x, p1y
    same = o1_is_2 == o2_is_2
    left_nbr_dx = -o1dx
    left_nbr_dy = -o1dy

    # Legs never point into the neighbouring edge; a "foreign" leg adds no constraint.
    left_foreign = False
    right_foreign = False
    if llx * -left_nbr_dy - lly * -left_nbr_dx >= _ZERO:
        llx = -left_nbr_dx
        lly = -left_nbr_dy
        left_foreign = True
    if rlx * o2dy - rly * o2dx <= _ZERO:
        rlx = o2dx
        rly = o2dy
        right_foreign = True

    # cut-off centres
    lcx = inv_tho * o1px
    lcy = inv_tho * o1py
    rcx = inv_tho * o2px
    rcy = inv_tho * o2py
    cvx = rcx - lcx
    cvy = rcy - lcy

    if same:
        t = _HALF
    else:
        t = ((vx - lcx) * cvx + (vy - lcy) * cvy) / (cvx * cvx + cvy * cvy)
    t_left = (vx - lcx) * llx + (vy - lcy) * lly
    t_right = (vx - rcx) * rlx + (vy - rcy) * rly
    scale = rad * inv_tho

    if (t < _ZERO and t_left < _ZERO) or (same and t_left < _ZERO and t_right < _ZERO):
        # project on the left cut-off circle
        wx = vx - lcx
        wy = vy - lcy
        inv = _ONE / np.sqrt(wx * wx + wy * wy)
        unit_x = wx * inv
        unit_y = wy * inv
        return _push(lines, n_lines, unit_y, -unit_x, lcx + scale * unit_x, lcy + scale * unit_y)
    if t > _ONE and t_right < _ZERO:
        # project on the right cut-off circle
        wx = vx - rcx
        wy = vy - rcy
        inv = _ONE / np.sqrt(wx * wx + wy * wy)
        unit_x = wx * inv
        unit_y = wy * inv
        return _push(lines, n_lines, unit_y, -unit_x, rcx + scale * unit_x, rcy + scale * unit_y)

    # project on the left leg, the right leg or the cut-off line, whichever is closest
    if t < _ZERO or t > _ONE or same:
        dist_sq_cutoff = _INF
    else:
        qx = vx - (lcx + t * cvx)
        qy = vy - (lcy + t * cvy)
        dist_sq_cutoff = qx * qx + qy * qy
    if t_left < _ZERO:
        dist_sq_left = _INF
    else:
        qx = vx - (lcx + t_left * llx)
        qy = vy - (lcy + t_left * lly)
        dist_sq_left = qx * qx + qy * qy
    if t_right < _ZERO:
        dist_sq_right = _INF
    else:
        qx = vx - (rcx + t_right * rlx)
        qy = vy - (rcy + t_right * rly)
        dist_sq_right = qx * qx + qy * qy

    if dist_sq_cutoff <= dist_sq_left and dist_sq_cutoff <= dist_sq_right:
        dx = -o1dx
        dy = -o1dy
        return _push(lines, n_lines, dx, dy, lcx + scale * -dy, lcy + scale * dx)
    if dist_sq_left <= dist_sq_right:
        if left_foreign:
            return n_lines
        return _push(lines, n_lines, llx, lly, lcx + scale * -lly, lcy + scale * llx)
    if right_foreign:
        return n_lines
    dx = -rlx
    dy = -rly
    return _push(lines, n_lines, dx, dy, rcx + scale * -dy, rcy + scale * dx)


@nb.njit(cache=True, error_model="numpy")
def _push(
    lines: np.ndarray,
    n_lines: int,
    dir_x: np.float32,
    dir_y: np.float32,
    point_x: np.float32,
    point_y: np.float32,
) -> int:  # pragma: no cover - compiled
    """Write line ``n_lines`` (direction, point) of ``lines``; return the new line count."""
    lines[n_lines, 0] = dir_x
    lines[n_lines, 1] = dir_y
    lines[n_lines, 2] = point_x
    lines[n_lines, 3] = point_y
    return n_lines + 1


@nb.njit(cache=True, error_model="numpy")
def _linear_program1(
    lines: np.ndarray,
    line_no: int,
    radius: np.float32,
    opt_x: np.float32,
    opt_y: np.float32,
    direction_opt: bool,
    res_x: np.float32,
    res_y: np.float32,
) -> tuple[bool, np.float32, np.float32]:  # pragma: no cover - compiled
    """RVO2 linearProgram1: optimum on line ``line_no`` within earlier lines and the disc.

    Returns ``(ok, x, y)``; on failure the result is left unchanged.
    """
    dir_x = lines[line_no, 0]
    dir_y = lines[line_no, 1]
    pt_x = lines[line_no, 2]
    pt_y = lines[line_no, 3]
    dot = pt_x * dir_x + pt_y * dir_y
    discriminant = dot * dot + radius * radius - (pt_x * pt_x + pt_y * pt_y)
    if discriminant < _ZERO:
        # the speed disc fully invalidates line line_no
        return False, res_x, res_y
    sqrt_disc = np.sqrt(discriminant)
    t_left = -dot - sqrt_disc
    t_right = -dot + sqrt_disc
    for i in range(line_no):
        denominator = dir_x * lines[i, 1] - dir_y * lines[i, 0]
        numerator = lines[i, 0] * (pt_y - lines[i, 3]) - lines[i, 1] * (pt_x - lines[i, 2])
        if abs(denominator) <= _EPS:
            # lines line_no and i are (almost) parallel
            if numerator < _ZERO:
                return False, res_x, res_y
            continue
        t = numerator / denominator
        if denominator >= _ZERO:
            # line i bounds line line_no on the right: std::min(tRight, t)
            if t < t_right:
                t_right = t
        elif t_left < t:
            # line i bounds line line_no on the left: std::max(tLeft, t)
            t_left = t
        if t_left > t_right:
            return False, res_x, res_y
    if direction_opt:
        if opt_x * dir_x + opt_y * dir_y > _ZERO:
            return True, pt_x + t_right * dir_x, pt_y + t_right * dir_y
        return True, pt_x + t_left * dir_x, pt_y + t_left * dir_y
    t = dir_x * (opt_x - pt_x) + dir_y * (opt_y - pt_y)
    if t < t_left:
        return True, pt_x + t_left * dir_x, pt_y + t_left * dir_y
    if t > t_right:
        return True, pt_x + t_right * dir_x, pt_y + t_right * dir_y
    return True, pt_x + t * dir_x, pt_y + t * dir_y


@nb.njit(cache=True, error_model="numpy")
def _linear_program2(
    lines: np.ndarray,
    n_lines: int,
    radius: np.float32,
    opt_x: np.float32,
    opt_y: np.float32,
    direction_opt: bool,
) -> tuple[int, np.float32, np.float32]:  # pragma: no cover - compiled
    """RVO2 linearProgram2: returns ``(failed line or n_lines, x, y)``."""
    if direction_opt:
        # the optimisation velocity is a unit direction here
        res_x = opt_x * radius
        res_y = opt_y * radius
    elif opt_x * opt_x + opt_y * opt_y > radius * radius:
        # closest point, outside the disc: normalize(opt) * radius
        inv = _ONE / np.sqrt(opt_x * opt_x + opt_y * opt_y)
        res_x = opt_x * inv * radius
        res_y = opt_y * inv * radius
    else:
        res_x = opt_x
        res_y = opt_y
    for i in range(n_lines):
        # det(direction, point - result) > 0: result violates line i
        if lines[i, 0] * (lines[i, 3] - res_y) - lines[i, 1] * (lines[i, 2] - res_x) > _ZERO:
            ok, new_x, new_y = _linear_program1(
                lines, i, radius, opt_x, opt_y, direction_opt, res_x, res_y
            )
            if not ok:
                return i, res_x, res_y
            res_x = new_x
            res_y = new_y
    return n_lines, res_x, res_y


@nb.njit(cache=True, error_model="numpy")
def _linear_program3(
    lines: np.ndarray,
    n_lines: int,
    num_obst_lines: int,
    begin_line: int,
    radius: np.float32,
    res_x: np.float32,
    res_y: np.float32,
    proj: np.ndarray,
) -> tuple[np.float32, np.float32]:  # pragma: no cover - compiled
    """RVO2 linearProgram3: minimise the largest violation of the agent lines.

    The obstacle lines (the first ``num_obst_lines``) stay hard constraints. Returns ``(x, y)``.
    """
    distance = _ZERO
    for j in range(num_obst_lines):
        for c in range(4):
            proj[j, c] = lines[j, c]
    for i in range(begin_line, n_lines):
        dix = lines[i, 0]
        diy = lines[i, 1]
        pix = lines[i, 2]
        piy = lines[i, 3]
        if dix * (piy - res_y) - diy * (pix - res_x) > distance:
            # result does not satisfy the constraint of line i
            n_proj = num_obst_lines
            for j in range(num_obst_lines, i):
                djx = lines[j, 0]
                djy = lines[j, 1]
                pjx = lines[j, 2]
                pjy = lines[j, 3]
                determinant = dix * djy - diy * djx
                if abs(determinant) <= _EPS:
                    # lines i and j are parallel
                    if dix * djx + diy * djy > _ZERO:
                        continue  # same direction
                    px = _HALF * (pix + pjx)
                    py = _HALF * (piy + pjy)
                else:
                    f = (djx * (piy - pjy) - djy * (pix - pjx)) / determinant
                    px = pix + f * dix
                    py = piy + f * diy
                nx = djx - dix
                ny = djy - diy
                inv = _ONE / np.sqrt(nx * nx + ny * ny)
                proj[n_proj, 0] = nx * inv
                proj[n_proj, 1] = ny * inv
                proj[n_proj, 2] = px
                proj[n_proj, 3] = py
                n_proj += 1
            fail, new_x, new_y = _linear_program2(proj, n_proj, radius, -diy, dix, True)
            if fail >= n_proj:
                # on failure (floating-point error only) RVO2 keeps the current result
                res_x = new_x
                res_y = new_y
            distance = dix * (piy - res_y) - diy * (pix - res_x)
    return res_x, res_y
