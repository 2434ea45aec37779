"""The learning robot's reward (SPEC section 5), vectorised over robots.

The PettingZoo env and the training VecEnv both call :func:`reward_terms`, so the two can
never disagree about what a step is worth.
"""

from __future__ import annotations

import numpy as np

from crowdbench.scenario import RewardSpec


def curvature_change(last4: np.ndarray) -> np.ndarray:
    """``|k_{i+1} - k_i|`` of the last four positions ``(R, 4, 2)`` of each robot (1/m).

    ``k`` is the inverse radius of the circle through three consecutive points (SPEC section
    3); three points with a repeated one have no defined curvature and count as 0.
    """
    return np.abs(_curvature(last4[:, 1:]) - _curvature(last4[:, :3]))


def _curvature(p: np.ndarray) -> np.ndarray:
    # k = 2 |(x1-x0)(y2-y0) - (y1-y0)(x2-x0)| / (d01 d12 d02)
    a, b, c = p[:, 0], p[:, 1], p[:, 2]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    denom = (
        np.linalg.norm(b - a, axis=1)
        * np.linalg.norm(c - b, axis=1)
        * np.linalg.norm(c - a, axis=1)
    )
    out = np.zeros(len(p))
    ok = denom > 1e-12
    out[ok] = 2.0 * np.abs(cross[ok]) / denom[ok]
    return out


def reward_terms(
    spec: RewardSpec,
    d_min: np.ndarray,
    collided: np.ndarray,
    reached: np.ndarray,
    dist_prev: np.ndarray,
    dist_now: np.ndarray,
    last4: np.ndarray | None,
) -> dict[str, np.ndarray]:
    """Each term of the reward of ``R`` robots for one step, and their sum ``total``.

    Args:
        spec: reward parameters.
        d_min: smallest surface distance to a human during the step ``(R,)`` (m).
        collided: collision during the step (human or wall) ``(R,)``.
        reached: reached the goal during the step ``(R,)``.
        dist_prev, dist_now: distance to the goal before and after the step ``(R,)`` (m).
        last4: the robot's last four positions ``(R, 4, 2)``, or ``None`` before it has four.
    """
    # collision -0.25; else goal +1; else discomfort -0.1 + d/2 for 0 <= d < 0.2 (SPEC 5)
    event = np.where(collided, spec.collision, np.where(reached, spec.goal, 0.0))
    uncomfortable = (~collided) & (~reached) & (d_min >= 0) & (d_min < spec.discomfort_distance)
    discomfort = np.where(
        uncomfortable, spec.discomfort_offset + spec.discomfort_slope * d_min, 0.0
    )
    # potential-based progress c (dist_{t-1} - dist_t)
    progress = spec.progress * (dist_prev - dist_now)
    curvature = np.zeros_like(progress)
    if spec.w_smooth > 0 and last4 is not None:
        # p = 1 - exp(-|dk|); r_curv = lam_c p if p > tau_c; R = R_base - w_smooth r_curv
        p = 1.0 - np.exp(-curvature_change(last4))
        curvature = -spec.w_smooth * np.where(
            p > spec.curvature_threshold, spec.curvature_scale * p, 0.0
        )
    total = event + discomfort + progress + curvature
    return {
        "event": event,
        "discomfort": discomfort,
        "progress": progress,
        "curvature": curvature,
        "total": total,
    }
