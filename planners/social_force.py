"""The ``sfm`` planner: the social force model of Helbing & Molnar (1995).

Installed as ``crowdbench_planners.social_force`` (the package name of the ``planners/`` folder).

D. Helbing and P. Molnar, "Social force model for pedestrian dynamics", Phys. Rev. E 51,
4282 (1995). Each agent ``a`` feels

* an acceleration toward its goal, ``F0 = (v0 e_a - v_a) / tau``;
* a repulsion from each sensed neighbour ``b``, ``f_ab = -grad_{r_ab} V_ab(b)`` with the
  paper's elliptical potential ``V_ab = V0 exp(-b / sigma)``, whose semi-minor axis
  ``2b = sqrt((|r_ab| + |r_ab - v_b dt_s e_b|)^2 - (v_b dt_s)^2)`` stretches the potential
  along ``b``'s next step, weighted by the field of view ``w = 1`` if ``e_a . (-f_ab) >=
  |f_ab| cos(phi)`` else ``c`` (eq. 7: the source of the force is in front, or not);
* a repulsion from the nearest point ``r_B`` of each sensed wall segment,
  ``F_aB = -grad_{r_aB} U0 exp(-|r_aB| / R)``, ``r_aB = r_a - r_B``.

The fluctuation term and the attractive forces of the paper are left out, as in every
benchmark use of the model. The gradient of the elliptical potential is analytic (derived
at :func:`social_forces`), not a finite difference. The pairwise sums run in one compiled
(numba) loop over the ``(N, K)`` neighbour and ``(N, M)`` segment rows, in float64.

Choices (each a field of :class:`SocialForceParams`):

* **Surface distances.** The paper's pedestrians are points; ours are discs. The
  potentials are evaluated at surface distance: ``b - (r_a + r_b)`` for agents (for a
  standing neighbour ``b = |r_ab|``, so this is exactly the gap between the discs) and
  ``|r_aB| - r_a`` for walls. With centre distances two 0.3 m discs in contact still sit
  at ``b = 0.6 m``, where ``V0 / sigma exp(-2) = 0.95 m/s^2`` is less than the 2 m/s^2 a
  blocked agent's goal force pulls with, so the paper's constants would let the discs
  overlap; ``surface_distance=False`` gives the paper's centre-distance model.
* **The neighbour's step** ``v_b dt_s e_b`` is its observed velocity times ``dt_s``: we
  sense velocities, not the neighbour's desired direction ``e_b`` (the paper assumes a
  pedestrian walks along ``e_b``, which makes the two equal).
* **Keep right.** A head-on pair on one line is a symmetric equilibrium of the model: all
  forces lie on that line, both walkers brake and jostle face to face, never passing. The summed
  agent repulsion is therefore turned counter-clockwise by ``side_bias`` degrees, which
  sends each walker to its right of an oncoming one (a keep-right passing convention). At
  5 deg the push away from a neighbour keeps ``cos 5 deg = 99.6 %`` of its size and gains a
  sideways part of ``sin 5 deg = 8.7 %``; a small angle is enough to break the tie (0.5 deg
  is, in the head-on test of ``tests/test_social_force.py``). ``side_bias=0`` is the paper's model.
* **Integration.** The planner returns a desired velocity for the next control step,
  ``v_new = clip(v + dt F, v_max)`` (explicit Euler on the velocity, ``dt`` from
  :meth:`Planner.reset`), which the environment holds for ``dt``; the position update is
  the environment's. The paper caps at ``1.3 v0``; here ``v_max`` is both the preferred
  speed and the cap, as the planner contract defines it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import numba as nb
import numpy as np

from crowdbench.config import param
from crowdbench.planner import Observation, Planner, Sensing, preferred_velocity

EPS = 1e-9  # m: floor on lengths that divide, so coincident points give a finite force


@dataclasses.dataclass(frozen=True)
class SocialForceParams:
    """Parameters of the social force model; defaults are Helbing & Molnar 1995's."""

    tau: float = param(
        0.5, doc="relaxation time tau of the goal force (Helbing & Molnar 1995)", unit="s", gt=0
    )
    agent_v0: float = param(
        2.1,
        doc="strength V0 of the elliptical agent potential (Helbing & Molnar 1995)",
        unit="m^2/s^2",
        ge=0,
    )
    agent_sigma: float = param(
        0.3,
        doc="decay length sigma of the agent potential (Helbing & Molnar 1995)",
        unit="m",
        gt=0,
    )
    agent_step_time: float = param(
        2.0,
        doc="time dt_s of the neighbour's step v_b dt_s that stretches the ellipse "
        "(Helbing & Molnar 1995: 2 s)",
        unit="s",
        ge=0,
    )
    fov_phi: float = param(
        100.0,
        doc="half-angle phi of the field of view, 2 phi = 200 deg (Helbing & Molnar 1995)",
        unit="deg",
        ge=0,
        le=180,
    )
    fov_c: float = param(
        0.5,
        doc="weight c of a repulsion whose source is outside the field of view (H&M 1995)",
        ge=0,
        le=1,
    )
    obstacle_u0: float = param(
        10.0,
        doc="strength U0 of the wall potential (Helbing & Molnar 1995)",
        unit="m^2/s^2",
        ge=0,
    )
    obstacle_r: float = param(
        0.2, doc="decay length R of the wall potential (Helbing & Molnar 1995)", unit="m", gt=0
    )
    surface_distance: bool = param(
        True,
        doc="evaluate potentials at surface distance (discs) rather than centre distance "
        "(the paper's points); module docstring says why (choice)",
    )
    side_bias: float = param(
        5.0,
        doc="counter-clockwise turn of the summed agent repulsion: a keep-right rule that "
        "breaks the head-on deadlock; 0 is the paper's model (choice)",
        unit="deg",
        ge=-90,
        le=90,
    )
    sensing_range: float = param(
        5.0,
        doc="centre distance within which neighbours and walls are sensed; the robot's 5 m "
        "of docs/definitions.md §1, where the agent force is below 2e-4 m/s^2 (choice)",
        unit="m",
        gt=0,
    )
    max_neighbors: int = param(
        20,
        doc="nearest neighbours used: every other agent of the high-density scene (choice)",
        ge=0,
    )
    max_obstacles: int = param(8, doc="nearest wall segments used (choice)", ge=0)


class SocialForces(NamedTuple):
    """The forces on each of ``N`` agents, ``(N, 2)`` each, in m/s^2 (unit mass)."""

    goal: np.ndarray
    agents: np.ndarray
    obstacles: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """``F = F0 + sum_b w f_ab + sum_B F_aB`` (m/s^2)."""
        return self.goal + self.agents + self.obstacles


def social_forces(obs: Observation, params: SocialForceParams) -> SocialForces:
    """Return the goal, agent and wall forces on each observed agent (m/s^2).

    Goal: ``F0 = (v0 e - v) / tau``, with ``v0 e`` from :func:`preferred_velocity` (which
    slows down to stop on the goal).

    Agents: with ``r = r_ab = r_a - r_b``, the neighbour's step ``y = v_b dt_s``, ``d1 = |r|``,
    ``d2 = |r - y|`` and ``s = |y|``, the semi-minor axis is ``b = sqrt((d1 + d2)^2 - s^2) / 2``
    and, differentiating, ``grad_r b = (d1 + d2) (r / d1 + (r - y) / d2) / (4 b)``. With
    ``V = V0 exp(-(b - rho) / sigma)`` (``rho = r_a + r_b`` at surface distance, else 0),
    ``f_ab = -dV/db grad_r b = V0 / sigma exp(-(b - rho) / sigma) grad_r b``, pointing away
    from ``b``. Each is weighted by ``w(e_a, -f_ab)``, summed, then turned by ``side_bias``.

    Walls: ``U = U0 exp(-d / R)`` with ``d = |r_aB|`` (less ``r_a`` at surface distance) and
    ``r_B`` the segment's nearest point, so ``F_aB = U0 / R exp(-d / R) r_aB / |r_aB|``.

    Padding rows (mask 0) contribute nothing. Where a length that divides vanishes (``a``
    on ``b``'s step segment, where ``b = 0``; coincident points) it is floored at ``EPS``, so
    the force stays finite; near the step's far end the paper's potential has an unbounded
    gradient, which the speed cap of :meth:`SocialForce.act` bounds.
    """
    vel = obs["velocity"].astype(np.float64)
    goal = (preferred_velocity(obs).astype(np.float64) - vel) / params.tau
    n = vel.shape[0]
    agents = np.zeros((n, 2))
    obstacles = np.zeros((n, 2))
    bias = math.radians(params.side_bias)
    _repulsion(
        obs["position"],
        obs["goal"],
        obs["radius"],
        obs["neighbor_position"],
        obs["neighbor_velocity"],
        obs["neighbor_radius"],
        obs["neighbor_mask"],
        obs["obstacle_segments"],
        obs["obstacle_mask"],
        params.agent_v0,
        params.agent_sigma,
        params.agent_step_time,
        math.cos(math.radians(params.fov_phi)),
        params.fov_c,
        params.obstacle_u0,
        params.obstacle_r,
        params.surface_distance,
        math.cos(bias),
        math.sin(bias),
        agents,
        obstacles,
    )
    return SocialForces(goal, agents, obstacles)


@nb.njit(cache=True)
def _repulsion(
    position: np.ndarray,
    goal: np.ndarray,
    radius: np.ndarray,
    nbr_pos: np.ndarray,
    nbr_vel: np.ndarray,
    nbr_rad: np.ndarray,
    nbr_mask: np.ndarray,
    segments: np.ndarray,
    seg_mask: np.ndarray,
    v0: float,
    sigma: float,
    step_time: float,
    cos_phi: float,
    c: float,
    u0: float,
    r_wall: float,
    surface: bool,
    bias_cos: float,
    bias_sin: float,
    out_agents: np.ndarray,
    out_obstacles: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for i in range(position.shape[0]):
        # e_a, the unit vector to the goal (zero on it), for the field of view
        ex = float(goal[i, 0]) - float(position[i, 0])
        ey = float(goal[i, 1]) - float(position[i, 1])
        e_len = max(math.sqrt(ex * ex + ey * ey), EPS)
        ex /= e_len
        ey /= e_len
        r_a = float(radius[i, 0]) if surface else 0.0
        sum_x = 0.0
        sum_y = 0.0
        for k in range(nbr_pos.shape[1]):
            if nbr_mask[i, k] == 0:
                continue
            rx = -float(nbr_pos[i, k, 0])  # r_ab = r_a - r_b; observed r_b - r_a
            ry = -float(nbr_pos[i, k, 1])
            yx = float(nbr_vel[i, k, 0]) * step_time  # y = v_b dt_s e_b
            yy = float(nbr_vel[i, k, 1]) * step_time
            d1 = math.sqrt(rx * rx + ry * ry)
            d2 = math.sqrt((rx - yx) ** 2 + (ry - yy) ** 2)
            s_sq = yx * yx + yy * yy
            # 2b = sqrt((d1 + d2)^2 - s^2); d1 + d2 >= s (triangle inequality), the max only
            # absorbs rounding where r_a lies on b's step segment (b = 0 there)
            b = 0.5 * math.sqrt(max((d1 + d2) ** 2 - s_sq, 0.0))
            # grad_r b = (d1 + d2) (r / d1 + (r - y) / d2) / (4 b)
            g = (d1 + d2) / (4.0 * max(b, EPS))
            gx = g * (rx / max(d1, EPS) + (rx - yx) / max(d2, EPS))
            gy = g * (ry / max(d1, EPS) + (ry - yy) / max(d2, EPS))
            rho = r_a + float(nbr_rad[i, k]) if surface else 0.0
            # f_ab = V0 / sigma exp(-(b - rho) / sigma) grad_r b
            m = v0 / sigma * math.exp(-(b - rho) / sigma) * float(nbr_mask[i, k])
            fx = m * gx
            fy = m * gy
            # w(e_a, -f_ab) = 1 if e . (-f) >= |f| cos(phi) else c: is the source in view?
            w = 1.0 if -(ex * fx + ey * fy) >= math.sqrt(fx * fx + fy * fy) * cos_phi else c
            sum_x += w * fx
            sum_y += w * fy
        # keep right: turn the summed repulsion counter-clockwise by side_bias
        out_agents[i, 0] = bias_cos * sum_x - bias_sin * sum_y
        out_agents[i, 1] = bias_sin * sum_x + bias_cos * sum_y
        for k in range(segments.shape[1]):
            if seg_mask[i, k] == 0:
                continue
            # relative segment: the agent is the origin; nearest point a + t (b - a),
            # t = clip(-a . (b - a) / |b - a|^2, 0, 1)
            ax = float(segments[i, k, 0])
            ay = float(segments[i, k, 1])
            edge_x = float(segments[i, k, 2]) - ax
            edge_y = float(segments[i, k, 3]) - ay
            t = -(ax * edge_x + ay * edge_y) / max(edge_x * edge_x + edge_y * edge_y, EPS * EPS)
            t = min(max(t, 0.0), 1.0)
            rx = -(ax + t * edge_x)  # r_aB = r_a - r_B
            ry = -(ay + t * edge_y)
            dist = math.sqrt(rx * rx + ry * ry)
            # F_aB = U0 / R exp(-(|r_aB| - r_a) / R) r_aB / |r_aB|
            m = u0 / r_wall * math.exp(-(dist - r_a) / r_wall) * float(seg_mask[i, k])
            out_obstacles[i, 0] += m * rx / max(dist, EPS)
            out_obstacles[i, 1] += m * ry / max(dist, EPS)


class SocialForce(Planner):
    """Helbing & Molnar's social force model, for every agent of the batch at once.

    Stateless: the velocity it integrates is the observed one. One compiled loop over the
    batch's ``(N, K)`` neighbour and ``(N, M)`` segment rows (see :func:`social_forces`).
    """

    Params = SocialForceParams
    stateless = True  # one compiled pass per row
    params: SocialForceParams

    def sensing(self) -> Sensing:
        """Neighbours and walls within ``sensing_range`` (5 m by default).

        Past 5 m the forces are negligible: a neighbour 5 m ahead walking straight at the
        agent at 1 m/s has ``b = sqrt(5 (5 - 2)) = 3.87 m`` and pushes with
        ``7 exp(-(3.87 - 0.6) / 0.3) = 1.3e-4 m/s^2``; a wall 5 m away with
        ``50 exp(-4.7 / 0.2) = 3e-9 m/s^2``, against a goal force of up to 4 m/s^2.
        """
        p = self.params
        return Sensing(p.sensing_range, p.max_neighbors, p.max_obstacles)

    def forces(self, obs: Observation) -> SocialForces:
        """Return the forces on each observed agent (m/s^2); see :func:`social_forces`."""
        return social_forces(obs, self.params)

    def act(self, obs: Observation) -> np.ndarray:
        """Velocities ``(N, 2)`` (m/s) for the next step: ``clip(v + dt F, v_max)``.

        The environment holds each for ``dt`` seconds (the ``dt`` given to :meth:`reset`).
        """
        v = obs["velocity"].astype(np.float64) + self.dt * self.forces(obs).total
        speed = np.sqrt((v * v).sum(axis=1))
        v_max = obs["v_max"][:, 0].astype(np.float64)
        scale = np.where(speed > v_max, v_max / np.maximum(speed, EPS), 1.0)
        return (v * scale[:, None]).astype(np.float32)
