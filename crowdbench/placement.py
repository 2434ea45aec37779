"""Placement by rejection: crowds drawn clear of each other, of the robots and of the walls.

A layout (:mod:`crowdbench.layouts`) draws each human's start and goal and redraws them while
they come too close to an agent placed before, to a robot's start or goal, or to a wall. The
tests of "too close" and CrowdSim's circle-crossing draws run in compiled kernels (numba): the
training env places a crowd at every reset. numba's ``Generator`` draws NumPy's numbers from
the same state, so a kernel's draws are the ones NumPy would make (``tests/test_scenario.py``
checks it against CrowdSim's rule written in NumPy).
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from crowdbench.config import ConfigError

PLACEMENT_TRIES = 2000  # draws per human before a layout is declared too crowded


@nb.njit(cache=True)
def _placement_clear(
    s, g, r, starts, goals, n_placed, radii, fixed, fixed_r, gap, walls
):  # pragma: no cover - compiled
    """Whether a human of radius ``r`` may start at ``s`` and head for ``g``.

    Each of ``s`` and ``g`` keeps ``gap`` (m) of free space from the first ``n_placed`` starts
    (goals) placed before, from every robot start and goal in ``fixed``, and from every wall
    segment. One compiled pass: a reset places a whole crowd this way, a few tries a human.
    """
    for p, placed in ((s, starts), (g, goals)):
        for j in range(n_placed):
            if not math.hypot(placed[j, 0] - p[0], placed[j, 1] - p[1]) >= radii[j] + r + gap:
                return False
        for j in range(fixed.shape[0]):
            if not math.hypot(fixed[j, 0] - p[0], fixed[j, 1] - p[1]) >= fixed_r[j] + r + gap:
                return False
        for j in range(walls.shape[0]):
            ax, ay = walls[j, 0], walls[j, 1]
            ex, ey = walls[j, 2] - ax, walls[j, 3] - ay
            t = ((p[0] - ax) * ex + (p[1] - ay) * ey) / max(ex * ex + ey * ey, 1e-12)
            t = min(max(t, 0.0), 1.0)
            if not math.hypot(p[0] - (ax + t * ex), p[1] - (ay + t * ey)) >= r + gap:
                return False
    return True


def place_by_rejection(
    draw: Any,
    rng: np.random.Generator,
    radii: np.ndarray,
    fixed: np.ndarray,
    fixed_r: np.ndarray,
    gap: float,
    what: str,
    walls: np.ndarray,
    tries: int = PLACEMENT_TRIES,
) -> tuple[np.ndarray, np.ndarray]:
    """Place humans one by one, redrawing any start or goal that comes too close.

    Too close: to a start or goal placed before, to a robot's start or goal, or to a wall.
    """
    n = len(radii)
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii = np.asarray(radii, dtype=float)
    fixed = np.ascontiguousarray(fixed, dtype=float).reshape(-1, 2)
    fixed_r = np.asarray(fixed_r, dtype=float)
    walls = np.ascontiguousarray(walls, dtype=float).reshape(-1, 4)
    for i in range(n):
        r = float(radii[i])
        for _ in range(tries):
            s, g = draw(rng, i)
            if _placement_clear(s, g, r, starts, goals, i, radii, fixed, fixed_r, gap, walls):
                starts[i], goals[i] = s, g
                break
        else:
            raise ConfigError(crowded_message(what, i, n, tries))
    return starts, goals


def crowded_message(what: str, i: int, n: int, tries: int = PLACEMENT_TRIES) -> str:
    """The error for a crowd that does not fit: human ``i`` of ``n`` found no place."""
    return (
        f"layout {what}: could not place human {i} of {n} without overlap "
        f"after {tries} tries: too many humans for the space"
    )


@nb.njit(cache=True)
def _clear_of(p, r, pos, goals, radii, n, skip, fixed, fixed_r, gap):  # pragma: no cover
    """Whether point ``p`` keeps ``r + r_j + gap`` (m) from every agent's position and goal.

    The agents are the first ``n`` rows of ``pos``/``goals`` (all but row ``skip``; -1:
    none) and the robot ends ``fixed``, which are positions and goals both: CrowdSim's
    rejection test (``generate_circle_crossing_human``, ``update_human_goals_randomly``).
    """
    for j in range(n):
        if j == skip:
            continue
        d = r + radii[j] + gap
        if not math.hypot(pos[j, 0] - p[0], pos[j, 1] - p[1]) >= d:
            return False
        if not math.hypot(goals[j, 0] - p[0], goals[j, 1] - p[1]) >= d:
            return False
    for j in range(fixed.shape[0]):
        if not math.hypot(fixed[j, 0] - p[0], fixed[j, 1] - p[1]) >= fixed_r[j] + r + gap:
            return False
    return True


@nb.njit(cache=True)
def _clear_of_walls(p, r, gap, walls):  # pragma: no cover - compiled
    """Whether point ``p`` keeps ``r + gap`` (m) from every wall segment."""
    for j in range(walls.shape[0]):
        ax, ay = walls[j, 0], walls[j, 1]
        ex, ey = walls[j, 2] - ax, walls[j, 3] - ay
        t = ((p[0] - ax) * ex + (p[1] - ay) * ey) / max(ex * ex + ey * ey, 1e-12)
        t = min(max(t, 0.0), 1.0)
        if not math.hypot(p[0] - (ax + t * ex), p[1] - (ay + t * ey)) >= r + gap:
            return False
    return True


@nb.njit(cache=True)
def draw_on_circle(
    rng, radius, lo, hi, r, pos, goals, radii, n, fixed, fixed_r, gap, walls, tries
):  # pragma: no cover - compiled
    """One circle-crossing human of radius ``r``: its start, and whether it found a place.

    A start is ``radius (cos a, sin a) + (u1, u2)``, ``a ~ U[0, 2 pi)``, ``u ~ U[lo, hi)``
    per axis, its goal the antipode; a start is drawn again while it lies too close to one
    of the first ``n`` humans' positions or goals or to a robot end (:func:`_clear_of`), or
    it or its goal to a wall. numba's ``Generator`` draws NumPy's numbers from the same state.
    """
    s = np.empty(2)
    g = np.empty(2)
    for _ in range(tries):
        a = rng.uniform(0.0, 2 * math.pi)
        s[0] = radius * math.cos(a)
        s[1] = radius * math.sin(a)
        s[0] += rng.uniform(lo, hi)
        s[1] += rng.uniform(lo, hi)
        g[0] = -s[0]
        g[1] = -s[1]
        if (
            _clear_of(s, r, pos, goals, radii, n, -1, fixed, fixed_r, gap)
            and _clear_of_walls(s, r, gap, walls)
            and _clear_of_walls(g, r, gap, walls)
        ):
            return s, True
    return s, False


@nb.njit(cache=True)
def place_on_circle(
    rng, radius, lo, hi, radii, fixed, fixed_r, gap, walls, tries
):  # pragma: no cover - compiled
    """A whole crowd, human after human, by :func:`draw_on_circle`.

    Returns the starts, the goals and the first human that found no clear place in
    ``tries`` draws (-1: none).
    """
    n = radii.shape[0]
    starts = np.zeros((n, 2))
    goals = np.zeros((n, 2))
    for i in range(n):
        s, ok = draw_on_circle(
            rng, radius, lo, hi, radii[i], starts, goals, radii, i, fixed, fixed_r, gap, walls,
            tries,
        )  # fmt: skip
        if not ok:
            return starts, goals, i
        starts[i] = s
        goals[i, 0] = -s[0]
        goals[i, 1] = -s[1]
    return starts, goals, -1


@nb.njit(cache=True)
def goal_on_circle(
    rng, radius, width, i, pos, goals, radii, fixed, fixed_r, gap, tries
):  # pragma: no cover - compiled
    """A new goal for human ``i`` (CrowdSim ``update_human_goals_randomly``).

    ``radius (cos a, sin a) + (u1 - 1/2, u2 - 1/2) width``, ``u ~ U[0, 1)``, drawn again while
    it lies too close to another human's position or goal or to a robot end. Returns the
    goal and whether it found a clear one in ``tries`` draws.
    """
    g = np.empty(2)
    for _ in range(tries):
        a = rng.random() * 2 * math.pi
        g[0] = radius * math.cos(a) + (rng.random() - 0.5) * width
        g[1] = radius * math.sin(a) + (rng.random() - 0.5) * width
        if _clear_of(g, radii[i], pos, goals, radii, pos.shape[0], i, fixed, fixed_r, gap):
            return g, True
    return g, False


@nb.njit(cache=True)
def goals_on_circle(
    rng, radius, widths, humans, pos, goals, radii, fixed, fixed_r, gap, tries
):  # pragma: no cover - compiled
    """:func:`goal_on_circle` for each of ``humans`` in turn (noise width ``widths[n]``, m).

    Each draw sees the goals drawn before it; a human with no clear goal in ``tries`` draws
    keeps its own. Returns the goals ``(len(humans), 2)``; ``goals`` is not written.
    """
    goals = goals.copy()
    out = np.empty((humans.shape[0], 2))
    for n in range(humans.shape[0]):
        i = humans[n]
        g, ok = goal_on_circle(
            rng, radius, widths[n], i, pos, goals, radii, fixed, fixed_r, gap, tries
        )
        if ok:
            goals[i, 0] = g[0]
            goals[i, 1] = g[1]
        out[n, 0] = goals[i, 0]
        out[n, 1] = goals[i, 1]
    return out
