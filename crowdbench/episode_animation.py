"""Episode animations: one episode played back, one panel per planner, in sync.

:func:`animate_episode` replays the episode for each planner (:mod:`crowdbench.replay`) and
writes a frame per control step, each drawn by :func:`crowdbench.drawing.draw_state` (as the
env's frames are), to a GIF (Pillow) or an MP4 (ffmpeg).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib import animation

from crowdbench.charts import plain_text
from crowdbench.config import ConfigError
from crowdbench.drawing import draw_state, offscreen
from crowdbench.figure_formats import ANIMATION_SUFFIXES
from crowdbench.metrics import TAU_K
from crowdbench.panels import (
    colorbar,
    outcome_text,
    panel_grid,
    panel_inches,
    panel_scene,
    view_limits,
    warn_mismatches,
)
from crowdbench.replay import Replay, find_episode

ANIMATION_DPI = 80
ANIMATION_SPEED = 2.0
"""Playback speed of animations, times real time (``dt = 0.25 s`` at 2x is 8 frames/s)."""


@plain_text
def animate_episode(
    results_paths: str | Path | Sequence[str | Path],
    seed: int,
    k: int,
    planners: Sequence[str] | None = None,
    out: str | Path = "x.gif",
    *,
    suite: str | None = None,
    speed: float = ANIMATION_SPEED,
    fps: int | None = None,
    tau_k: float = TAU_K,
    dpi: float = ANIMATION_DPI,
) -> Path:
    """Write episode ``k`` of ``seed`` as an animation, one panel per planner, in sync.

    A frame per control step, drawn by :func:`draw_state` (the env's frames use it too): the
    humans' trails so far, every disc now, the robot's path so far coloured by ``|dk|``. A
    panel whose episode ended earlier holds its last frame.

    Args:
        results_paths, seed, k, planners, suite: as
            :func:`crowdbench.episode_figure.plot_episode`.
        out: ``.gif`` (matplotlib's Pillow writer) or ``.mp4`` (needs ffmpeg).
        speed: playback speed, times real time.
        fps: frames per second; default ``speed / dt``, rounded.
        tau_k: discontinuity threshold (1/m).
        dpi: resolution (dots per inch).

    Raises:
        ConfigError: an unknown suffix, or ``.mp4`` without ffmpeg.
    """
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in ANIMATION_SUFFIXES:
        raise ConfigError(f"{out}: an animation is written as {' or '.join(ANIMATION_SUFFIXES)}")
    if suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise ConfigError(
            f"{out}: writing MP4 needs ffmpeg, which is not installed here (Debian: apt-get "
            "install ffmpeg); write a .gif instead"
        )
    replays = find_episode(results_paths, seed, k, planners, suite)
    warn_mismatches(replays, seed, k)
    limits = view_limits(replays)
    scenes = [panel_scene(rp, limits) for rp in replays]
    rows, cols = panel_grid(len(replays))
    # even pixel sizes: H.264 in yuv420p needs them
    pw, ph = panel_inches(limits)
    w_px = 2 * round((pw * cols + 1.3) * dpi / 2)
    h_px = 2 * round((ph * rows + 0.9 * rows + 0.3) * dpi / 2)
    fig = offscreen(w_px / dpi, h_px / dpi, dpi, "constrained")
    axes = [fig.add_subplot(rows, cols, i + 1) for i in range(len(replays))]
    colorbar(fig, axes, tau_k)
    n_frames = max(rp.n_steps for rp in replays) + 1
    dt = replays[0].dt
    fps = fps if fps is not None else max(1, round(speed / dt))
    if suffix == ".gif":
        writer: animation.AbstractMovieWriter = animation.PillowWriter(fps=fps)
    else:
        writer = animation.FFMpegWriter(
            fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"]
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    with writer.saving(fig, str(out), dpi):
        for t in range(n_frames):
            for ax, rp, scene in zip(axes, replays, scenes, strict=True):
                ax.clear()
                s = min(t, rp.n_steps)
                paths = [rp.robot_path(r)[: s + 1] for r in range(len(rp.records))]
                active = rp.active[s].copy()
                active[: rp.n_robots] = True  # a robot that finished stays where it ended
                trails = rp.positions[: s + 1, rp.n_robots :]
                draw_state(ax, scene, _robots_at(rp, s), active, paths, trails, tau_k)
                status = outcome_text(rp) if s == rp.n_steps else "running"
                if not rp.matches:
                    status += "  (replay differs from the record)"
                ax.set_title(f"{rp.planner}  t = {s * rp.dt:5.2f} s\n{status}", fontsize=10)
            if t == 0:
                fig.suptitle(f"{replays[0].scenario.name}: seed {seed}, episode {k}", fontsize=11)
                fig.canvas.draw()
                fig.set_layout_engine("none")  # freeze the layout: no jitter between frames
            writer.grab_frame()
    return out


def _robots_at(rp: Replay, s: int) -> np.ndarray:
    """All agents at step ``s``, robots at their recorded positions (m)."""
    pos = rp.positions[s].copy()
    for r in range(len(rp.records)):
        path = rp.robot_path(r)
        pos[r] = path[min(s, len(path) - 1)]
    return pos
