"""The env's frames: a :class:`~crowdbench.sim.CrowdSim`'s state now, as an image or a window.

``CrowdEnv.render()`` draws through :func:`scene_frame` (``render_mode="rgb_array"``) and
shows the image with :func:`show_frame` (``render_mode="human"``, the only function of
crowdbench that opens a window, with whatever GUI backend matplotlib finds).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from crowdbench.charts import plain_text
from crowdbench.drawing import Scene, draw_state, offscreen

FRAME_PIXELS = 480
"""Side of an env ``rgb_array`` frame (px)."""
FRAME_DPI = 80


@plain_text
def scene_frame(sim: Any) -> np.ndarray:
    """The current state of a :class:`crowdbench.sim.CrowdSim` as an RGB ``uint8`` image.

    The robots' paths so far are drawn coloured by ``|dk|``, as in :func:`plot_episode`.
    """
    fig = offscreen(FRAME_PIXELS / FRAME_DPI, FRAME_PIXELS / FRAME_DPI, FRAME_DPI, "tight")
    ax = fig.add_subplot(1, 1, 1)
    extent = sim.scenario.layout.extent() - 4.0
    history = np.stack(sim.robot_history, axis=1)  # (R, T + 1, 2)
    n_r = sim.n_robots
    scene = Scene(
        sim.world.segments,
        sim.scenario.world.wall_thickness,
        sim.radii,
        n_r,
        history[:, 0],
        sim.goals[:n_r],
        (-extent, extent, -extent, extent),
    )
    draw_state(ax, scene, sim.positions, sim.world.active, list(history))
    ax.set_title(f"{sim.scenario.name}  t = {sim.time:.2f} s")
    fig.canvas.draw()
    frame = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()  # type: ignore[attr-defined]
    return frame


@plain_text
def show_frame(frame: np.ndarray, figure: Any) -> Any:
    """Show ``frame`` in a window (``render_mode="human"``), reusing ``figure`` if open."""
    import matplotlib.pyplot as plt

    if figure is None:
        figure = plt.figure()
        figure.add_subplot(1, 1, 1)
    ax = figure.axes[0]
    ax.clear()
    ax.imshow(frame)
    ax.axis("off")
    plt.pause(0.001)
    return figure
