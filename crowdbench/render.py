"""Drawing: the scene from above, for ``render_mode`` and for trajectory figures.

Colours are module constants so that tests can find agents by pixel colour.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

ROBOT_COLOR = "#d62728"  # red
HUMAN_COLOR = "#1f77b4"  # blue
GOAL_COLOR = "#2ca02c"  # green
WALL_COLOR = "#222222"
FRAME_PIXELS = 480


def draw_scene(
    ax: Any,
    positions: np.ndarray,
    radii: np.ndarray,
    n_robots: int,
    goals: np.ndarray,
    segments: np.ndarray,
    extent: float,
    wall_width: float = 0.1,
) -> None:
    """Draw discs, robot goals and walls on ``ax`` (world coordinates, m)."""
    for x1, y1, x2, y2 in segments:
        ax.plot([x1, x2], [y1, y2], color=WALL_COLOR, lw=3, solid_capstyle="round")
    for i, (p, r) in enumerate(zip(positions, radii, strict=True)):
        color = ROBOT_COLOR if i < n_robots else HUMAN_COLOR
        ax.add_patch(Circle(p, r, color=color, alpha=0.9, lw=0))
    for g in goals[:n_robots]:
        ax.plot(g[0], g[1], marker="*", ms=14, color=GOAL_COLOR)
    ax.set_xlim(-extent, extent)
    ax.set_ylim(-extent, extent)
    ax.set_aspect("equal")


def scene_frame(sim: Any) -> np.ndarray:
    """The current state of a :class:`crowdbench.sim.CrowdSim` as an RGB ``uint8`` image."""
    dpi = 80
    fig, ax = plt.subplots(figsize=(FRAME_PIXELS / dpi, FRAME_PIXELS / dpi), dpi=dpi)
    active = sim.world.active
    extent = sim.scenario.layout.extent() - 4.0
    draw_scene(
        ax,
        sim.positions[active],
        sim.radii[active],
        int(active[: sim.n_robots].sum()),
        sim.goals[active],
        sim.world.segments,
        extent,
    )
    ax.set_title(f"{sim.scenario.name}  t = {sim.time:.2f} s")
    fig.tight_layout()
    fig.canvas.draw()
    frame = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()  # type: ignore[attr-defined]
    plt.close(fig)
    return frame


def show_frame(frame: np.ndarray, figure: Any) -> Any:
    """Show ``frame`` in a window (``render_mode="human"``), reusing ``figure`` if open."""
    if figure is None:
        figure = plt.figure()
        figure.add_subplot(1, 1, 1)
    ax = figure.axes[0]
    ax.clear()
    ax.imshow(frame)
    ax.axis("off")
    plt.pause(0.001)
    return figure
