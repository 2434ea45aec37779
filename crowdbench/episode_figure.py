"""The episode figure: one episode from above, one panel per planner, as the papers draw it.

:func:`plot_episode` replays the episode for each planner (:mod:`crowdbench.replay`) and
draws, in each panel, the walls, the humans' paths fading with time, every agent's disc every
few seconds (lighter = earlier), the robot's recorded path coloured by ``|dk|`` with its
discontinuities marked, the start and the goal. It returns, per panel, the map from world to
pixel coordinates, with which the tests find every disc in the PNG.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patheffects import withStroke

from crowdbench.charts import plain_text
from crowdbench.config import ConfigError
from crowdbench.drawing import (
    DISCONTINUITY_COLOR,
    GOAL_COLOR,
    HUMAN_COLOR,
    ROBOT_COLOR,
    START_COLOR,
    Z_DISC,
    Z_LABEL,
    PathCurvature,
    Scene,
    disc_color,
    dk_cmap,
    draw_discs,
    draw_robot_path,
    draw_start_goal,
    draw_trails,
    draw_walls,
    frame_axes,
    instant_strength,
    offscreen,
)
from crowdbench.figure_formats import ANIMATION_SUFFIXES, DISC_INTERVAL, STATIC_SUFFIXES
from crowdbench.metrics import TAU_K
from crowdbench.panels import (
    colorbar,
    mismatch_text,
    outcome_text,
    panel_grid,
    panel_inches,
    panel_scene,
    view_limits,
    warn_mismatches,
)
from crowdbench.replay import Replay, find_episode

DISC_END_GAP = 0.25
"""An instant closer than this fraction of :data:`DISC_INTERVAL` to the episode's end is
dropped: the end is always drawn and the two discs would sit on each other."""
FIGURE_DPI = 150
LEGEND_WIDE_INCHES = 9.0
"""Figures at least this wide (in) lay their legend out in four columns, others in two."""


def disc_instants(n_steps: int, dt: float, interval: float = DISC_INTERVAL) -> list[int]:
    """Steps at which a figure draws the discs: every ``interval`` (s) and the last step."""
    end = n_steps * dt
    times = np.arange(0.0, end, interval)
    times = times[end - times >= DISC_END_GAP * interval]
    steps = sorted({int(round(t / dt)) for t in times} | {n_steps})
    return steps


@dataclasses.dataclass(frozen=True)
class Panel:
    """One planner's panel of an episode figure.

    Attributes:
        replay: the episode drawn.
        instants: steps at which the discs are drawn, in drawing order.
        data_to_pixel: ``(3, 3)`` affine map from world coordinates (m) to the saved PNG's
            pixel coordinates (column, row from the top), homogeneous.
        curvature: each robot's path curvature, as drawn.
        limits: ``(xmin, xmax, ymin, ymax)`` of the panel's view (m).
    """

    replay: Replay
    instants: tuple[int, ...]
    data_to_pixel: np.ndarray
    curvature: tuple[PathCurvature, ...]
    limits: tuple[float, float, float, float]

    def to_pixel(self, xy: np.ndarray | Sequence[float]) -> np.ndarray:
        """World points ``(..., 2)`` (m) to PNG pixel coordinates ``(..., 2)`` (column, row)."""
        p = np.asarray(xy, dtype=float)
        flat = p.reshape(-1, 2)
        out = flat @ self.data_to_pixel[:2, :2].T + self.data_to_pixel[:2, 2]
        return out.reshape(p.shape)


@dataclasses.dataclass(frozen=True)
class EpisodeFigure:
    """A written episode figure: its file, its size and its panels (for checks by pixel)."""

    path: Path
    size: tuple[int, int]
    """``(width, height)`` of the image (px)."""
    panels: tuple[Panel, ...]


def _legend(fig: Figure, interval: float, has_jumps: bool, tau_k: float, ncols: int) -> None:
    mid = dk_cmap()(0.6)
    jumps = f"|dk| \u2265 \u03c4k = {tau_k:.3g} 1/m" + ("" if has_jumps else " (none here)")
    handles = [
        Line2D([], [], color=mid, lw=2.6, label="robot path, coloured by |dk|"),
        Line2D([], [], color=HUMAN_COLOR, lw=1.2, alpha=0.6, label="human paths (older fainter)"),
        Line2D([], [], ls="none", marker="o", ms=9, mfc=ROBOT_COLOR, mec="white",
               label=f"robot every {interval:g} s and at the end"),
        Line2D([], [], ls="none", marker="o", ms=9, mfc=HUMAN_COLOR, mec="white",
               label="humans, same instants (lighter = earlier)"),
        Line2D([], [], ls="none", marker="s", ms=6, mfc=START_COLOR, mec="black", label="start"),
        Line2D([], [], ls="none", marker="*", ms=12, mfc=GOAL_COLOR, mec="black", label="goal"),
        Line2D([], [], ls="none", marker="X", ms=7, mfc=DISCONTINUITY_COLOR, mec="white",
               label=jumps),
    ]  # fmt: skip
    fig.legend(
        handles=handles, loc="outside lower center", ncols=ncols, frameon=False, fontsize=8.5
    )


@plain_text
def plot_episode(
    results_paths: str | Path | Sequence[str | Path],
    seed: int,
    k: int,
    planners: Sequence[str] | None = None,
    out: str | Path = "x.png",
    *,
    suite: str | None = None,
    interval: float = DISC_INTERVAL,
    tau_k: float = TAU_K,
    dpi: float = FIGURE_DPI,
) -> EpisodeFigure:
    """Draw episode ``k`` of ``seed`` from above, one panel per planner, to ``out``.

    Each panel shows the walls, the humans' paths fading with time, every agent's disc every
    ``interval`` seconds and at the end (lighter = earlier), the robot's recorded path coloured
    by its curvature change ``|dk|`` with the windows ``dk >= tau_k`` marked, the start, the
    goal, and the outcome and time in its title. Panels share the view and the colour bar.

    Args:
        results_paths: ``results.jsonl`` files or folders holding them; the scenario
            definitions are read from the ``scenarios.json`` beside them.
        seed, k: the episode.
        planners: planner labels, one panel each in this order (default: all, as found).
        out: the image (``.png``, ``.pdf`` or ``.svg``).
        suite: the suite, when the results hold several.
        interval: time between disc instants (s).
        tau_k: discontinuity threshold (1/m).
        dpi: resolution (dots per inch).

    Returns:
        The figure's file, its pixel size and, per panel, the map from world to pixel
        coordinates (for a PNG).
    """
    out = Path(out)
    if out.suffix.lower() not in STATIC_SUFFIXES:
        raise ConfigError(
            f"{out}: a figure is written as {', '.join(STATIC_SUFFIXES)} (an animation: "
            f"{', '.join(ANIMATION_SUFFIXES)} with animate_episode / --animate)"
        )
    replays = find_episode(results_paths, seed, k, planners, suite)
    warn_mismatches(replays, seed, k)
    limits = view_limits(replays)
    rows, cols = panel_grid(len(replays))
    pw, ph = panel_inches(limits)
    # room for the colour bar on the right, the titles above and the legend below (in)
    width = pw * cols + 1.3
    legend_cols = 4 if width >= LEGEND_WIDE_INCHES else 2
    legend_height = 0.5 if legend_cols == 4 else 0.9
    fig = offscreen(width, ph * rows + 0.8 * rows + legend_height, dpi, "constrained")
    axes = [fig.add_subplot(rows, cols, i + 1) for i in range(len(replays))]
    panels_steps: list[list[int]] = []
    curv: list[tuple[PathCurvature, ...]] = []
    n_jumps = 0
    for ax, rp in zip(axes, replays, strict=True):
        steps = disc_instants(rp.n_steps, rp.dt, interval)
        panels_steps.append(steps)
        stats = _draw_panel(ax, rp, panel_scene(rp, limits), steps, tau_k)
        curv.append(stats)
        n_jumps += sum(len(s.discontinuities) for s in stats)
        lines = [rp.planner, outcome_text(rp)]
        windows = sum(s.n_windows for s in stats)
        jumps = sum(len(s.discontinuities) for s in stats)
        lines.append(f"{jumps} of {windows} windows with |dk| \u2265 \u03c4k")
        ax.set_title("\n".join(lines), fontsize=10)
        msg = mismatch_text(rp)
        if msg:
            ax.text(
                0.5,
                0.01,
                msg,
                transform=ax.transAxes,
                ha="center",
                va="bottom",
                fontsize=7,
                color="#b00020",
                wrap=True,
            )
    for ax in axes[1:]:
        if ax.get_subplotspec().colspan.start > 0:  # type: ignore[union-attr]
            ax.set_ylabel("")
    fig.suptitle(
        f"{replays[0].scenario.name}: seed {seed}, episode {k}",
        fontsize=12,
        fontweight="bold",
    )
    colorbar(fig, axes, tau_k)
    _legend(fig, interval, n_jumps > 0, tau_k, legend_cols)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    width, height = (int(round(v)) for v in fig.canvas.get_width_height())
    panels = []
    for ax, rp, steps, stats in zip(axes, replays, panels_steps, curv, strict=True):
        # display coordinates have their origin at the bottom left; PNG rows count from the top
        flip = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, height], [0.0, 0.0, 1.0]])
        m = flip @ ax.transData.get_affine().get_matrix()
        panels.append(Panel(rp, tuple(steps), m, stats, limits))
    return EpisodeFigure(out, (width, height), tuple(panels))


def _draw_panel(
    ax: Axes, rp: Replay, scene: Scene, steps: Sequence[int], tau_k: float
) -> tuple[PathCurvature, ...]:
    """Walls, trails, discs at ``steps``, robot paths, start and goal of one replay."""
    n_r = rp.n_robots
    draw_walls(ax, scene.segments, scene.wall_thickness)
    draw_trails(ax, rp.positions[: rp.n_steps + 1, n_r:])
    for i, step in enumerate(steps):
        s = instant_strength(i, len(steps))
        z = Z_DISC + i / (len(steps) + 1)
        humans = np.flatnonzero(rp.active[step, n_r:]) + n_r
        human_colors = [disc_color(HUMAN_COLOR, s)] * len(humans)
        draw_discs(ax, rp.positions[step, humans], rp.radii[humans], human_colors, z)
        robot_pos = []
        for r in range(len(rp.records)):
            path = rp.robot_path(r)
            if step < len(path):
                robot_pos.append(path[step])
            elif step == rp.n_steps:  # a robot that finished earlier, where it ended
                robot_pos.append(path[-1])
        robot_xy = np.array(robot_pos).reshape(-1, 2)
        robot_colors = [disc_color(ROBOT_COLOR, s)] * len(robot_xy)
        z_robot = z + 1.0  # above every human disc: the robot is what the figure is about
        draw_discs(ax, robot_xy, rp.radii[: len(robot_xy)], robot_colors, z_robot)
        for x, y in robot_xy:
            ax.annotate(
                f"{step * rp.dt:g} s",
                (x, y),
                xytext=(9, 9),
                textcoords="offset points",
                fontsize=7,
                color="#7a1010",
                zorder=Z_LABEL,
                path_effects=[withStroke(linewidth=2.2, foreground="white")],
            )
    stats = tuple(draw_robot_path(ax, rp.robot_path(r), tau_k) for r in range(len(rp.records)))
    draw_start_goal(ax, scene.starts, scene.goals)
    frame_axes(ax, scene.limits)
    return stats
