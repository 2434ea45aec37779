"""Drawing primitives: the scene from above, one instant or a whole episode, in world metres.

Walls, discs, the crowd's fading trails and the robot's path coloured by its curvature change
``|dk|`` (docs/definitions.md §3), with the windows ``dk >= tau_k`` marked. The env's frames
(:mod:`crowdbench.frames`), the episode figure (:mod:`crowdbench.episode_figure`) and the
animations (:mod:`crowdbench.episode_animation`) are all drawn with these. Colours are module
constants so that tests can find agents by pixel colour: a disc drawn at an instant of a
figure is opaque, in :func:`disc_color` of its base colour.

Every figure is an offscreen :class:`matplotlib.figure.Figure` on an Agg canvas
(:func:`offscreen`), so nothing here touches pyplot's global state.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.colors import Colormap, Normalize, PowerNorm, to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from crowdbench.metrics import TAU_K, curvature_changes, merge_close_points

ROBOT_COLOR = "#d62728"  # red
HUMAN_COLOR = "#1f77b4"  # blue
GOAL_COLOR = "#2ca02c"  # green
WALL_COLOR = "#222222"
START_COLOR = "#ffffff"  # white square, black edge
DISCONTINUITY_COLOR = "#000000"  # black cross, white edge: a window with dk >= tau_k
DK_CMAP = "viridis"
"""Colour map of the robot's path by curvature change ``|dk|``."""
DK_SCALE = 2.0
"""The colour scale of ``|dk|`` runs from 0 to ``DK_SCALE * tau_k`` (1/m); above, it saturates."""
DK_GAMMA = 0.5
"""Exponent of the colour scale of ``|dk|`` (:class:`matplotlib.colors.PowerNorm`)."""
NO_WINDOW_COLOR = "#9e9e9e"
"""Path segments without a four-point window (a path of under four distinct points)."""
TINT_MIN = 0.3
"""Colour strength of the first instant's discs (the last is the full colour, 1)."""
TRAIL_ALPHA = (0.08, 0.75)
"""Opacity of a human's trail at the episode's start and at its end (older is fainter)."""
WALL_THICKNESS = 0.1
"""Drawn wall thickness when the scenario gives none (m)."""

# drawing order: walls, trails, human discs, robot discs (each kind: earlier instants below
# later ones), the robot's path, markers, labels
Z_WALL, Z_TRAIL, Z_DISC, Z_PATH, Z_MARK, Z_LABEL = 1.0, 2.0, 3.0, 5.0, 6.0, 7.0


def disc_color(base: str, strength: float) -> tuple[float, float, float]:
    """``base`` mixed with white: ``strength`` 1 is ``base`` itself, 0 is white (RGB in [0, 1])."""
    rgb = np.asarray(to_rgb(base))
    return tuple(float(c) for c in 1.0 - strength * (1.0 - rgb))  # type: ignore[return-value]


def instant_strength(i: int, n: int) -> float:
    """Colour strength of the discs at instant ``i`` of ``n``: :data:`TINT_MIN` up to 1."""
    if n <= 1:
        return 1.0
    return TINT_MIN + (1.0 - TINT_MIN) * i / (n - 1)


@dataclasses.dataclass(frozen=True)
class Scene:
    """What does not move in an episode's drawing.

    Attributes:
        segments: ``(S, 4)`` wall segments ``x1, y1, x2, y2`` (m).
        wall_thickness: drawn wall thickness (m).
        radii: ``(A,)`` disc radii, robots first (m).
        n_robots: number of robots.
        starts: ``(R, 2)`` robot starts (m).
        goals: ``(R, 2)`` robot goals (m).
        limits: ``(xmin, xmax, ymin, ymax)`` of the view (m).
    """

    segments: np.ndarray
    wall_thickness: float
    radii: np.ndarray
    n_robots: int
    starts: np.ndarray
    goals: np.ndarray
    limits: tuple[float, float, float, float]


def draw_walls(ax: Axes, segments: np.ndarray, thickness: float = WALL_THICKNESS) -> None:
    """Draw wall segments ``(S, 4)`` (m) as rectangles ``thickness`` (m) wide, ends included."""
    polys = []
    half = thickness / 2
    for x1, y1, x2, y2 in np.asarray(segments, dtype=float).reshape(-1, 4):
        d = np.array([x2 - x1, y2 - y1])
        length = float(np.hypot(*d))
        d = d / length if length > 0 else np.array([1.0, 0.0])
        n = np.array([-d[1], d[0]])
        a, b = np.array([x1, y1]) - half * d, np.array([x2, y2]) + half * d
        polys.append(Polygon([a + half * n, b + half * n, b - half * n, a - half * n]))
    if polys:
        ax.add_collection(
            PatchCollection(polys, facecolors=WALL_COLOR, edgecolors="none", zorder=Z_WALL)
        )


def draw_discs(
    ax: Axes,
    positions: np.ndarray,
    radii: np.ndarray,
    colors: Sequence[Any],
    zorder: float = Z_DISC,
) -> None:
    """Draw opaque discs of ``radii`` (m) centred on ``positions`` ``(N, 2)`` (m)."""
    if len(positions) == 0:
        return
    circles = [
        Circle((float(x), float(y)), float(r)) for (x, y), r in zip(positions, radii, strict=True)
    ]
    ax.add_collection(
        PatchCollection(
            circles, facecolors=list(colors), edgecolors="white", linewidths=0.6, zorder=zorder
        )
    )


def draw_trails(ax: Axes, paths: np.ndarray, lw: float = 1.2) -> None:
    """Draw humans' paths ``(T + 1, H, 2)`` (m), fading from the last step back to the first."""
    n_steps = paths.shape[0] - 1
    if n_steps < 1 or paths.shape[1] == 0:
        return
    segs = np.stack([paths[:-1], paths[1:]], axis=2)  # (T, H, 2 ends, 2)
    alpha = np.linspace(TRAIL_ALPHA[0], TRAIL_ALPHA[1], n_steps)
    rgba = np.zeros((n_steps, paths.shape[1], 4))
    rgba[..., :3] = to_rgb(HUMAN_COLOR)
    rgba[..., 3] = alpha[:, None]
    ax.add_collection(
        LineCollection(
            list(segs.reshape(-1, 2, 2)),
            colors=rgba.reshape(-1, 4),
            linewidths=lw,
            capstyle="butt",  # round caps would overlap, and double the alpha, at each joint
            zorder=Z_TRAIL,
        )
    )


@dataclasses.dataclass(frozen=True)
class PathCurvature:
    """A robot path cut into segments, each with the curvature change of its window.

    Attributes:
        segments: ``(M - 1, 2, 2)`` segments between the merged points (m).
        dk: ``(M - 1,)`` curvature change ``|dk|`` (1/m) of the four-point window a segment is
            the middle of (the end segments take their neighbour's); ``nan`` without windows.
        discontinuities: ``(D, 2)`` midpoints of the middle segments of the windows with
            ``dk >= tau_k`` (m).
        n_windows: number of four-point windows (docs/definitions.md §3).
    """

    segments: np.ndarray
    dk: np.ndarray
    discontinuities: np.ndarray
    n_windows: int


def path_curvature(points: np.ndarray, tau_k: float = TAU_K) -> PathCurvature:
    """Curvature change along a path ``(N, 2)`` (m), merged as the metric merges it.

    Window ``i`` of the merged points ``P_i .. P_{i+3}`` has ``dk_i = |k_{i+1} - k_i|``
    (:func:`crowdbench.metrics.curvature_changes`); it is drawn on its middle segment
    ``P_{i+1} P_{i+2}``, and marked discontinuous where ``dk_i >= tau_k`` (1/m).
    """
    pts = merge_close_points(points)
    dk = curvature_changes(points)  # (M - 3,), over the same merged points
    n_seg = max(len(pts) - 1, 0)
    segs = np.stack([pts[:-1], pts[1:]], axis=1) if n_seg else np.zeros((0, 2, 2))
    seg_dk = np.full(n_seg, np.nan)
    if dk.size:
        seg_dk[1 : 1 + dk.size] = dk  # window i -> segment i + 1
        seg_dk[0] = dk[0]
        seg_dk[-1] = dk[-1]
    jumps = np.flatnonzero(dk >= tau_k)
    mids = (pts[jumps + 1] + pts[jumps + 2]) / 2 if jumps.size else np.zeros((0, 2))
    return PathCurvature(segs, seg_dk, mids, int(dk.size))


def dk_norm(tau_k: float = TAU_K) -> Normalize:
    """The colour scale of ``|dk|``: 0 to ``DK_SCALE * tau_k`` (1/m), square-root spaced.

    Most windows of a planner's path have a small ``|dk|``; a square-root scale keeps their
    differences visible while the discontinuities still stand out.
    """
    return PowerNorm(DK_GAMMA, 0.0, DK_SCALE * tau_k)


def dk_cmap() -> Colormap:
    """The colour map of ``|dk|`` (grey where a segment has no window)."""
    return colormaps[DK_CMAP].with_extremes(bad=NO_WINDOW_COLOR)


def draw_robot_path(
    ax: Axes, points: np.ndarray, tau_k: float = TAU_K, lw: float = 2.6
) -> PathCurvature:
    """Draw a robot path ``(N, 2)`` (m) coloured by ``|dk|`` with discontinuities marked."""
    pc = path_curvature(points, tau_k)
    if len(pc.segments):
        # a white halo under the whole path keeps it legible over discs and trails
        halo = np.concatenate([pc.segments[:, 0], pc.segments[-1:, 1]])
        ax.plot(halo[:, 0], halo[:, 1], color="white", lw=lw + 2.2, solid_capstyle="round",
                solid_joinstyle="round", zorder=Z_PATH - 0.1)  # fmt: skip
        ax.add_collection(
            LineCollection(
                list(pc.segments),
                array=pc.dk,
                cmap=dk_cmap(),
                norm=dk_norm(tau_k),
                linewidths=lw,
                capstyle="round",
                joinstyle="round",
                zorder=Z_PATH,
            )
        )
    if len(pc.discontinuities):
        ax.plot(
            pc.discontinuities[:, 0],
            pc.discontinuities[:, 1],
            ls="none",
            marker="X",
            ms=7,
            mfc=DISCONTINUITY_COLOR,
            mec="white",
            mew=0.8,
            zorder=Z_MARK,
        )
    return pc


def draw_start_goal(ax: Axes, starts: np.ndarray, goals: np.ndarray) -> None:
    """Mark robot starts (white squares) and goals (green stars), ``(R, 2)`` (m)."""
    for (sx, sy), (gx, gy) in zip(starts, goals, strict=True):
        ax.plot(sx, sy, marker="s", ms=6, mfc=START_COLOR, mec="black", mew=1.0, zorder=Z_MARK)
        ax.plot(gx, gy, marker="*", ms=15, mfc=GOAL_COLOR, mec="black", mew=0.7, zorder=Z_MARK)


def frame_axes(ax: Axes, limits: tuple[float, float, float, float], grid: bool = True) -> None:
    """Set the view to ``limits`` (m) at equal aspect, with axis labels and a light grid."""
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if grid:
        ax.grid(color="#e6e6e6", lw=0.6, zorder=0)
        ax.set_axisbelow(True)


def draw_state(
    ax: Axes,
    scene: Scene,
    positions: np.ndarray,
    active: np.ndarray,
    robot_paths: Sequence[np.ndarray],
    trails: np.ndarray | None = None,
    tau_k: float = TAU_K,
) -> list[PathCurvature]:
    """Draw one instant: walls, the crowd's trails so far, every active disc, robot paths.

    The env's frames and the animations' frames are both drawn by this function.

    Args:
        ax: the axes (cleared by the caller).
        scene: what does not move.
        positions: ``(A, 2)`` agent positions now (m), robots first.
        active: ``(A,)`` which agents are still in the scene (a finished robot is not).
        robot_paths: each robot's positions so far, ``(N_r, 2)`` (m).
        trails: ``(t + 1, H, 2)`` humans' positions so far (m), or ``None``.
        tau_k: discontinuity threshold (1/m).
    """
    draw_walls(ax, scene.segments, scene.wall_thickness)
    if trails is not None:
        draw_trails(ax, trails)
    n_r = scene.n_robots
    humans = np.flatnonzero(active[n_r:]) + n_r
    draw_discs(ax, positions[humans], scene.radii[humans], [HUMAN_COLOR] * len(humans))
    robots = np.flatnonzero(active[:n_r])
    robot_colors = [ROBOT_COLOR] * len(robots)
    draw_discs(ax, positions[robots], scene.radii[robots], robot_colors, Z_DISC + 1.0)
    stats = [draw_robot_path(ax, np.asarray(p), tau_k) for p in robot_paths]
    draw_start_goal(ax, scene.starts, scene.goals)
    frame_axes(ax, scene.limits)
    return stats


def draw_scene(
    ax: Axes,
    positions: np.ndarray,
    radii: np.ndarray,
    n_robots: int,
    goals: np.ndarray,
    segments: np.ndarray,
    extent: float,
    wall_width: float = WALL_THICKNESS,
) -> None:
    """Draw discs, robot goals and walls on ``ax`` in a square of half-side ``extent`` (m)."""
    scene = Scene(
        np.asarray(segments),
        wall_width,
        np.asarray(radii),
        n_robots,
        np.zeros((0, 2)),
        np.zeros((0, 2)),
        (-extent, extent, -extent, extent),
    )
    draw_state(ax, scene, np.asarray(positions), np.ones(len(positions), bool), [])
    for g in np.asarray(goals)[:n_robots]:
        ax.plot(g[0], g[1], marker="*", ms=14, mfc=GOAL_COLOR, mec="black", mew=0.7)


def offscreen(
    width_in: float, height_in: float, dpi: float, layout: Literal["constrained", "tight"]
) -> Figure:
    """A figure of ``width_in`` x ``height_in`` inches on an Agg canvas, outside pyplot."""
    fig = Figure(figsize=(width_in, height_in), dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig
