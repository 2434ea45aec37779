"""Panels: how an episode figure and an animation lay out one panel per planner.

Both show the same episode for several planners side by side in one view (:func:`view_limits`,
holding every agent of every replay), on a grid (:func:`panel_grid`) of panels of one size
(:func:`panel_inches`), titled with each robot's outcome (:func:`outcome_text`) and, where a
replay differs from its record, saying so (:func:`mismatch_text`, :func:`warn_mismatches`);
they share the colour bar of ``|dk|`` (:func:`colorbar`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure

from crowdbench.drawing import DISCONTINUITY_COLOR, DK_SCALE, Scene, dk_cmap, dk_norm
from crowdbench.replay import Replay

PANEL_INCHES = 4.4
"""Width and height of one figure panel (in)."""
VIEW_ASPECT_MIN = 0.6
"""A panel's view is at least this wide for its height (and this high for its width)."""
SCENE_MARGIN = 0.6
"""Room left around everything a figure draws (m)."""


def view_limits(replays: Sequence[Replay]) -> tuple[float, float, float, float]:
    """One view (m) holding every agent of every replay, the walls, the starts and goals."""
    pts = []
    for rp in replays:
        r_max = float(rp.radii.max()) if rp.radii.size else 0.0
        upto = rp.positions[: rp.n_steps + 1]
        pts.append(upto.reshape(-1, 2) + r_max)
        pts.append(upto.reshape(-1, 2) - r_max)
        pts.append(rp.segments.reshape(-1, 2))
        pts.append(np.concatenate(rp.robot_ends))
    allp = np.concatenate([p.reshape(-1, 2) for p in pts])
    lo, hi = allp.min(axis=0) - SCENE_MARGIN, allp.max(axis=0) + SCENE_MARGIN
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    # no panel narrower or flatter than VIEW_ASPECT_MIN: room for its title
    half[0] = max(half[0], VIEW_ASPECT_MIN * half[1])
    half[1] = max(half[1], VIEW_ASPECT_MIN * half[0])
    return (centre[0] - half[0], centre[0] + half[0], centre[1] - half[1], centre[1] + half[1])


def panel_inches(limits: tuple[float, float, float, float]) -> tuple[float, float]:
    """Width and height of a panel (in) showing ``limits`` at equal aspect."""
    ratio = (limits[1] - limits[0]) / (limits[3] - limits[2])
    if ratio >= 1:
        return PANEL_INCHES, PANEL_INCHES / ratio
    return PANEL_INCHES * ratio, PANEL_INCHES


def panel_scene(rp: Replay, limits: tuple[float, float, float, float]) -> Scene:
    """What does not move in ``rp``'s drawing, seen within ``limits`` (m)."""
    starts, goals = rp.robot_ends
    return Scene(
        rp.segments,
        rp.scenario.world.wall_thickness,
        rp.radii,
        rp.n_robots,
        starts,
        goals,
        limits,
    )


def outcome_text(rp: Replay) -> str:
    """Each robot's outcome and time, for a panel's title."""
    parts = []
    for rec in rp.records:
        who = f"robot {rec.get('robot', 0)}: " if len(rp.records) > 1 else ""
        parts.append(f"{who}{rec['outcome']} at {float(rec['time']):.2f} s")
    return "; ".join(parts)


def mismatch_text(rp: Replay) -> str | None:
    """What to say of a replay that differs from its record; None when it does not."""
    if rp.matches:
        return None
    how = "in length" if math.isinf(rp.deviation) else f"by up to {rp.deviation:.2g} m"
    return f"replay differs from the record {how}: the crowd drawn may not be the one met"


def warn_mismatches(replays: Sequence[Replay], seed: int, k: int) -> None:
    """A warning for each replay that differs from its record (the caller's caller's line)."""
    for rp in replays:
        msg = mismatch_text(rp)
        if msg:
            warnings.warn(f"{rp.planner} seed {seed} episode {k}: {msg}", stacklevel=3)


def panel_grid(n: int) -> tuple[int, int]:
    """Rows and columns of ``n`` panels: one row up to four, else a near-square grid."""
    if n <= 4:
        return 1, n
    cols = math.ceil(math.sqrt(n))
    return math.ceil(n / cols), cols


def colorbar(fig: Figure, axes: Sequence[Axes], tau_k: float) -> None:
    """The colour bar of ``|dk|`` (1/m) beside ``axes``, with ``tau_k`` marked."""
    sm = ScalarMappable(norm=dk_norm(tau_k), cmap=dk_cmap())
    cbar = fig.colorbar(sm, ax=list(axes), extend="max", shrink=0.85, pad=0.02, aspect=30)
    cbar.set_label("curvature change |dk| (1/m)")
    cbar.ax.axhline(tau_k, color=DISCONTINUITY_COLOR, lw=1.4)
    ticks = [f * tau_k for f in np.linspace(0.0, DK_SCALE, 5)]
    cbar.set_ticks(ticks)
    cbar.set_ticklabels([f"\u03c4k = {t:.2f}" if t == tau_k else f"{t:.2f}" for t in ticks])
