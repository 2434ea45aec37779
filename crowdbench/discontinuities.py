"""Where a path's curvature discontinuities fall: what the robot was doing in each window.

``M_cdr`` (docs/definitions.md §3) says how many of a path's four-point windows are
discontinuous, not why. This module sorts every window of an episode into one context, the
first of these that applies, and counts the discontinuous ones in each:

======== =====================================================================================
start    the window begins within the episode's first ``ends`` steps (setting off)
arrival  it ends within the last ``ends`` steps (arriving, or the collision that ended it)
slow     one of its steps is shorter than ``slow`` x ``v_max`` x ``dt`` (braking, creeping)
near     a human came within ``near`` m (surface distance) during one of its steps
clear    none of these: at speed, mid-episode, no human within ``near``
======== =====================================================================================

Pure functions, records in and counts out, like :mod:`crowdbench.metrics`, whose merging and
curvature they use, so that the windows are exactly the ones ``M_cdr`` counts.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from crowdbench.config import param
from crowdbench.metrics import MERGE_DISTANCE, TAU_K, curvature_changes, kept_points

CONTEXTS: tuple[str, ...] = ("start", "arrival", "slow", "near", "clear")
"""The contexts a window is sorted into, in the order they are tried."""


@dataclasses.dataclass(frozen=True)
class ContextParams:
    """Where one context ends and the next begins (the module docstring's table)."""

    ends: int = param(4, doc="steps at either end of an episode that count as start or arrival",
                      unit="steps", ge=0)  # fmt: skip
    slow: float = param(0.5, doc="a step below this share of v_max x dt is slow", unit="",
                        ge=0.0, le=1.0)  # fmt: skip
    near: float = param(0.5, doc="surface distance within which a human is near", unit="m",
                        ge=0.0)  # fmt: skip
    tau_k: float = param(TAU_K, doc="curvature change at or above which a window is "
                         "discontinuous (docs/definitions.md §3)", unit="1/m", gt=0.0)  # fmt: skip


def window_contexts(
    positions: np.ndarray | Sequence[Sequence[float]],
    distances: np.ndarray | Sequence[float],
    dt: float,
    v_max: float,
    params: ContextParams = ContextParams(),
) -> tuple[np.ndarray, np.ndarray]:
    """Each four-point window's context, and whether it is discontinuous.

    Args:
        positions: ``(T + 1, 2)`` robot positions of one episode (m).
        distances: ``(T,)`` smallest robot-human surface distance during each step (m;
            ``+inf`` when no human was sensed), as :class:`crowdbench.metrics.EpisodeRecord`.
        dt: the control step (s).
        v_max: the robot's speed limit (m/s).
        params: the contexts' thresholds.

    Returns:
        ``(contexts, discontinuous)``: for each window ``M_cdr`` counts, the index of its
        context in :data:`CONTEXTS` and whether ``dk >= tau_k``; empty for a path with no
        window.
    """
    pts = np.asarray(positions, dtype=np.float64)
    dist = np.asarray(distances, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or dist.shape != (len(pts) - 1,):
        raise ValueError(
            f"positions {pts.shape} and distances {dist.shape}: expected (T+1, 2) and (T,)"
        )
    keep = kept_points(pts, MERGE_DISTANCE)
    dk = curvature_changes(pts[keep], MERGE_DISTANCE)  # already merged: merging again keeps all
    n = len(dk)
    if n == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=bool)
    steps = len(dist)
    first, last = keep[:n], keep[3 : 3 + n]  # a window spans the steps first .. last - 1
    length = np.hypot(*np.diff(pts, axis=0).T)
    slow_step = length < params.slow * v_max * dt
    near_step = dist < params.near

    def any_in_window(flags: np.ndarray) -> np.ndarray:
        counts = np.concatenate(([0], np.cumsum(flags)))
        return counts[last] - counts[first] > 0

    tests = (
        first < params.ends,
        last > steps - params.ends,
        any_in_window(slow_step),
        any_in_window(near_step),
        np.ones(n, dtype=bool),
    )
    contexts = np.select(tests, list(range(len(CONTEXTS))))
    return contexts, dk >= params.tau_k


@dataclasses.dataclass
class ContextCounts:
    """Windows and discontinuous windows per context, summed over episodes."""

    windows: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(len(CONTEXTS), int))
    discontinuous: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros(len(CONTEXTS), int)
    )
    episodes: int = 0
    ratios: list[float] = dataclasses.field(default_factory=list)

    def add(self, contexts: np.ndarray, discontinuous: np.ndarray) -> None:
        """Count one episode's windows (an episode with none adds to ``episodes`` only)."""
        self.episodes += 1
        if len(contexts):
            self.windows += np.bincount(contexts, minlength=len(CONTEXTS))
            self.discontinuous += np.bincount(
                contexts, weights=discontinuous, minlength=len(CONTEXTS)
            ).astype(int)
            self.ratios.append(float(np.mean(discontinuous)))

    @property
    def m_cdr(self) -> float:
        """``M_cdr``: the mean of the episodes' ratios, over those with a window (nan if none)."""
        return float(np.mean(self.ratios)) if self.ratios else float("nan")

    def table(self) -> list[tuple[str, float, float, float]]:
        """``(context, share of windows, share discontinuous, share of all discontinuities)``.

        Pooled over the windows of every episode (``M_cdr`` averages episodes instead); a
        context with no window has a ``nan`` middle column.
        """
        total, broken = self.windows.sum(), self.discontinuous.sum()
        rows = []
        for i, name in enumerate(CONTEXTS):
            w, k = self.windows[i], self.discontinuous[i]
            rows.append((
                name,
                w / total if total else float("nan"),
                k / w if w else float("nan"),
                k / broken if broken else float("nan"),
            ))  # fmt: skip
        return rows
