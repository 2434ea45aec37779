"""The learning robot's reward (docs/definitions.md §5), vectorised over robots.

The PettingZoo env and the training VecEnv both call :func:`reward_terms`, so the two can
never disagree about what a step is worth.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from crowdbench.scenario import RewardSpec


def curvature_change(last4: np.ndarray) -> np.ndarray:
    """``|k_{i+1} - k_i|`` of the last four positions ``(R, 4, 2)`` of each robot (1/m).

    ``k`` is the inverse radius of the circle through three consecutive points
    (docs/definitions.md §3); three points with a repeated one have no defined curvature and
    count as 0.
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

    Every array may also carry leading batch dimensions (``(B, R)`` for ``B`` worlds, with
    ``last4`` ``(B, R, 4, 2)``): the terms are computed robot by robot either way. Values
    are computed in float64.

    Args:
        spec: reward parameters.
        d_min: smallest surface distance to a human during the step ``(R,)`` (m).
        collided: collision during the step (human or wall) ``(R,)``.
        reached: reached the goal during the step ``(R,)``.
        dist_prev, dist_now: distance to the goal before and after the step ``(R,)`` (m).
        last4: the robot's last four positions ``(R, 4, 2)``, or ``None`` before it has four.
    """
    d_min = np.ascontiguousarray(d_min, dtype=float)
    curvature = np.zeros(d_min.shape)
    if spec.w_smooth > 0 and last4 is not None:
        # p = 1 - exp(-|dk|); r_curv = lam_c p if p > tau_c; R = R_base - w_smooth r_curv
        p = 1.0 - np.exp(-curvature_change(np.reshape(last4, (-1, 4, 2))).reshape(d_min.shape))
        curvature = -spec.w_smooth * np.where(
            p > spec.curvature_threshold, spec.curvature_scale * p, 0.0
        )
    shape = d_min.shape
    event, discomfort, progress, total = (
        np.empty(shape),
        np.empty(shape),
        np.empty(shape),
        np.empty(shape),
    )  # made here: a kernel's returned arrays cost more to hand back than to make
    _base_terms(
        np.ascontiguousarray(collided, dtype=np.bool_),
        np.ascontiguousarray(reached, dtype=np.bool_),
        d_min,
        np.ascontiguousarray(dist_prev, dtype=float),
        np.ascontiguousarray(dist_now, dtype=float),
        np.ascontiguousarray(curvature),
        *spec.scalars,
        event,
        discomfort,
        progress,
        total,
    )
    terms = {
        "event": event,
        "discomfort": discomfort,
        "progress": progress,
        "curvature": curvature,
    }
    if spec.time_cost:  # a probe's term: left out at 0, so the other rewards stay as they were
        terms["time"] = np.full(shape, -spec.time_cost)
        total -= spec.time_cost
    terms["total"] = total
    return terms


@nb.njit(cache=True)
def _base_terms(
    collided,
    reached,
    d_min,
    dist_prev,
    dist_now,
    curvature,
    r_collision,
    r_goal,
    d_discomfort,
    offset,
    slope,
    c_progress,
    event,
    discomfort,
    progress,
    total,
):  # pragma: no cover - compiled
    """Write the event, discomfort and progress terms of each robot, and the total.

    docs/definitions.md §5.

    Arrays of any one shape, C-contiguous; the four outputs too.
    """
    n = d_min.size
    _flat_terms(
        collided.reshape(n),
        reached.reshape(n),
        d_min.reshape(n),
        dist_prev.reshape(n),
        dist_now.reshape(n),
        curvature.reshape(n),
        r_collision,
        r_goal,
        d_discomfort,
        offset,
        slope,
        c_progress,
        event.reshape(n),
        discomfort.reshape(n),
        progress.reshape(n),
        total.reshape(n),
    )


@nb.njit(cache=True)
def _flat_terms(
    collided,
    reached,
    d_min,
    dist_prev,
    dist_now,
    curvature,
    r_collision,
    r_goal,
    d_discomfort,
    offset,
    slope,
    c_progress,
    event,
    discomfort,
    progress,
    total,
):  # pragma: no cover - compiled
    for r in range(d_min.shape[0]):
        # collision -0.25; else goal +1; else discomfort -0.1 + d/2 for 0 <= d < 0.2
        event[r] = r_collision if collided[r] else (r_goal if reached[r] else 0.0)
        d = d_min[r]
        calm = collided[r] or reached[r] or not (d >= 0 and d < d_discomfort)
        discomfort[r] = 0.0 if calm else offset + slope * d
        # potential-based progress c (dist_{t-1} - dist_t)
        progress[r] = c_progress * (dist_prev[r] - dist_now[r])
        total[r] = event[r] + discomfort[r] + progress[r] + curvature[r]
