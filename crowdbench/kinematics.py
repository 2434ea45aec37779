"""How a desired velocity becomes motion: the speed clip and the unicycle robot.

docs/definitions.md §1: an agent is holonomic by default, its desired velocity clipped to its
``v_max`` (:func:`clip_speed`); a robot with ``kinematics: unicycle`` moves along its heading,
turning toward the velocity it is given by at most ``max_turn_rate * dt``
(:func:`unicycle_motion`), and a user drives it with ``(v, omega)``
(:func:`unicycle_command`, which the env turns into that velocity).
"""

from __future__ import annotations

import numba as nb
import numpy as np

TINY32 = np.float32(1e-12)  # np.maximum(speed, 1e-12) of a float32 speed, in float32


def clip_speed(desired: np.ndarray, v_max: np.ndarray, out: np.ndarray) -> bool:
    """Write ``desired`` ``(B, A, 2)`` (m/s) clipped to ``v_max`` ``(B, A)`` into ``out``.

    ``v = v_des min(1, v_max / max(|v_des|, 1e-12))``, ``|v_des|`` in the dtype it was given
    (float32 or float64). Returns ``False``, writing nothing, if a value is not finite.
    """
    tiny = TINY32 if desired.dtype == np.float32 else 1e-12
    return bool(clip_speed_kernel(desired, v_max, tiny, out))


@nb.njit(cache=True)
def clip_speed_kernel(desired, v_max, tiny, out):  # pragma: no cover - compiled
    """:func:`clip_speed` for ``desired`` of a float dtype and its ``tiny`` (1e-12 in it).

    The arithmetic is ``np.linalg.norm`` / ``np.maximum`` / ``np.minimum``'s, in their order
    and dtypes, so the result is the one the vectorised expression gives.
    """
    n_b, n_a = desired.shape[:2]
    for b in range(n_b):
        for i in range(n_a):
            if not (np.isfinite(desired[b, i, 0]) and np.isfinite(desired[b, i, 1])):
                return False
    for b in range(n_b):
        for i in range(n_a):
            dx = desired[b, i, 0]
            dy = desired[b, i, 1]
            speed = np.sqrt(dx * dx + dy * dy)
            if speed == np.inf:  # dx * dx overflowed: the direction, scaled first, at v_max
                m = max(abs(dx), abs(dy))
                norm = np.sqrt((dx / m) * (dx / m) + (dy / m) * (dy / m))
                out[b, i, 0] = dx / m / norm * v_max[b, i]
                out[b, i, 1] = dy / m / norm * v_max[b, i]
                continue
            floor = speed if speed > tiny else tiny
            q = v_max[b, i] / floor
            scale = q if q < 1.0 else 1.0
            out[b, i, 0] = dx * scale
            out[b, i, 1] = dy * scale
    return True


@nb.njit(cache=True)
def goal_velocity_kernel(goal, position, speed, out):  # pragma: no cover - compiled
    """Write into ``out`` ``(N, 2)`` float32 each row's velocity toward its goal at ``speed``.

    :func:`crowdbench.planner.preferred_velocity`'s arithmetic, in numpy's order and dtypes:
    ``g - p`` in the inputs' dtype, then float32; ``|g - p|`` in float32; the scale
    ``speed / |g - p|`` in the dtype numpy promotes it to, then float32. ``goal`` and
    ``position`` are ``(N, 2)``, ``speed`` ``(N,)`` (m/s).
    """
    for r in range(out.shape[0]):
        tx = np.float32(goal[r, 0] - position[r, 0])
        ty = np.float32(goal[r, 1] - position[r, 1])
        dist = np.sqrt(tx * tx + ty * ty)
        scale = np.float32(1.0)
        if dist > speed[r]:
            scale = np.float32(speed[r] / dist)
        out[r, 0] = tx * scale
        out[r, 1] = ty * scale


def unicycle_motion(
    vel: np.ndarray, headings: np.ndarray, rows: np.ndarray, turn_step: np.ndarray
) -> np.ndarray:
    """Turn unicycle robots' desired velocities into motion along their heading (in place).

    A unicycle turns toward the desired direction by at most ``turn_step`` (rad, its
    ``max_turn_rate * dt``) and moves along its new heading at the desired speed times ``cos``
    of the turn still missing (never backwards).

    Args:
        vel: ``(B, A, 2)`` clipped desired velocities (m/s); the rows ``rows`` are rewritten.
        headings: ``(B, A)`` (rad).
        rows: ``(U,)`` the unicycle robots' indices.
        turn_step: ``(U,)`` (rad).

    Returns:
        The new headings ``(B, U)`` (rad, in ``[-pi, pi]``).
    """
    v = vel[:, rows]
    speed = np.hypot(v[..., 0], v[..., 1])
    theta = headings[:, rows]
    error = np.angle(np.exp(1j * (np.arctan2(v[..., 1], v[..., 0]) - theta)))  # wrapped
    turn = np.clip(error, -turn_step, turn_step)
    turn = np.where(speed > 1e-9, turn, 0.0)
    new = theta + turn
    forward = speed * np.maximum(np.cos(error - turn), 0.0)
    vel[:, rows, 0] = forward * np.cos(new)
    vel[:, rows, 1] = forward * np.sin(new)
    return np.angle(np.exp(1j * new))


def unicycle_command(
    action: np.ndarray, heading: float, max_turn_rate: float, v_max: float, dt: float
) -> np.ndarray:
    """The desired velocity ``(2,)`` (m/s) of a unicycle's ``(v, omega)`` action.

    The robot turns by ``omega dt`` (``omega`` clipped to ``max_turn_rate``, rad/s) from its
    ``heading`` (rad) and moves forward along the new heading at ``v`` (clipped to
    ``[0, v_max]``, m/s); :func:`unicycle_motion` then finds exactly that turn to make.
    """
    turn = float(np.clip(action[1], -max_turn_rate, max_turn_rate))
    theta = heading + turn * dt
    return float(np.clip(action[0], 0.0, v_max)) * np.array([np.cos(theta), np.sin(theta)])
