"""The ``crowdsim_sf`` planner: CrowdSim's circular social force robot ("SF" in CrowdNav papers).

This is the social force policy of CrowdNav and CrowdNav++ (``crowd_nav/policy/social_force.py``
of both), a circular model unlike Helbing & Molnar's elliptical one (``sfm``):

    dv = (KI (v_des - v) + sum_j A exp((r_i + r_j - d_ij) / B) n_ij) dt

with ``v_des`` toward the goal at ``v_pref`` (here ``v_max``), ``n_ij`` the unit vector from
neighbour ``j`` to the agent, ``d_ij`` the centre distance, and the new velocity ``v + dv``
scaled down to ``v_pref`` when it is faster. CrowdNav++'s configuration: ``A = 2``, ``B = 1 m``,
``KI = 1``. The agent avoids the neighbours it observes (the robot: the humans within its
sensing range); it ignores walls, as CrowdSim's scenes have none.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from crowdbench.config import param
from crowdbench.planner import Observation, Planner, Sensing


@dataclasses.dataclass(frozen=True)
class CrowdSimSFParams:
    """CrowdSim's social force parameters (CrowdNav++ ``config.sf``)."""

    A: float = param(2.0, unit="m/s^2", ge=0.0, le=100.0, doc="interaction strength (sf.A)")
    B: float = param(1.0, unit="m", gt=0.0, le=100.0, doc="interaction range (sf.B)")
    KI: float = param(1.0, unit="1/s", ge=0.0, le=100.0, doc="inverse relaxation time (sf.KI)")


class CrowdSimSF(Planner):
    """CrowdSim's social force robot, vectorised over the batch (see the module docstring)."""

    Params = CrowdSimSFParams

    def sensing(self) -> Sensing:
        """The scenario's neighbourhood (a robot: its sensing range); no walls."""
        return Sensing(max_obstacles=0)

    def act(self, obs: Observation) -> np.ndarray:
        """New velocities ``(N, 2)`` in m/s, at most ``v_max``; ``self.dt`` is the step (s)."""
        p = self.params
        v = obs["velocity"].astype(float)
        v_pref = obs["v_max"][:, 0].astype(float)
        to_goal = (obs["goal"] - obs["position"]).astype(float)
        dist = np.hypot(to_goal[:, 0], to_goal[:, 1])
        # v_des = v_pref (g - p) / |g - p|; an agent on its goal wants to stand still
        direction = np.divide(
            to_goal, dist[:, None], out=np.zeros_like(to_goal), where=dist[:, None] > 0
        )
        pull = p.KI * (direction * v_pref[:, None] - v)
        # push from each neighbour j: A exp((r_i + r_j - d_ij) / B) along n_ij (j -> agent)
        away = -obs["neighbor_position"].astype(float)  # (N, K, 2): agent minus neighbour
        d = np.hypot(away[..., 0], away[..., 1])
        mask = (obs["neighbor_mask"] > 0) & (d > 0)
        reach = obs["radius"].astype(float) + obs["neighbor_radius"].astype(float)  # (N, K)
        strength = np.where(mask, p.A * np.exp((reach - d) / p.B), 0.0)
        unit = np.divide(away, d[..., None], out=np.zeros_like(away), where=mask[..., None])
        push = (strength[..., None] * unit).sum(axis=1)
        new = v + (pull + push) * self.dt
        speed = np.hypot(new[:, 0], new[:, 1])
        # clip the speed so that |v| <= v_pref, as CrowdSim scales it
        scale = np.where(speed > v_pref, v_pref / np.maximum(speed, 1e-12), 1.0)
        return new * scale[:, None]
