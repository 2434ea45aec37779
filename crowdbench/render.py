"""Drawing: the scene from above, for ``render_mode``, episode figures and animations.

One set of primitives (walls, discs, the crowd's fading trails, the robot's path coloured by
its curvature change ``|dk|``, docs/definitions.md §3) draws the env's frames (:func:`scene_frame`),
the published-style episode figure (:func:`plot_episode`: one panel per planner on the same
scene) and episode animations (:func:`animate_episode`). World coordinates are metres.
Colours are module constants so that tests can find agents by pixel colour: a disc drawn at
an instant of a figure is opaque, in :func:`disc_color` of its base colour.

Results records hold only the robots' paths. To draw the crowd, an episode is played again
(:func:`replay`) from the scenario definition kept beside the results (``scenarios.json``) and
the planner's recorded name and parameters. The simulation is deterministic, so the replayed
robot path must equal the recorded one; where it does not, the figure's title says so and a
warning is issued (the robot's path drawn is always the recorded one).

Every figure here is an offscreen :class:`matplotlib.figure.Figure` on an Agg canvas, so
nothing touches pyplot's global state; only :func:`show_frame` (``render_mode="human"``)
opens a window, with whatever GUI backend matplotlib finds.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from matplotlib import animation, colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.colors import Colormap, Normalize, PowerNorm, to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon
from matplotlib.patheffects import withStroke

from crowdbench.charts import plain_text
from crowdbench.config import ConfigError
from crowdbench.episodes import PlannerChoice, build_sim, episode_record
from crowdbench.figure_formats import ANIMATION_SUFFIXES, DISC_INTERVAL, STATIC_SUFFIXES
from crowdbench.metrics import TAU_K, curvature_changes, merge_close_points
from crowdbench.results import ROUND_DIGITS, ResultRecord, ResultsError, collect
from crowdbench.scenario import Scenario, from_dict
from crowdbench.sim import CrowdSim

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
FRAME_PIXELS = 480
"""Side of an env ``rgb_array`` frame (px)."""
FRAME_DPI = 80
DISC_END_GAP = 0.25
"""An instant closer than this fraction of :data:`DISC_INTERVAL` to the episode's end is
dropped: the end is always drawn and the two discs would sit on each other."""
TINT_MIN = 0.3
"""Colour strength of the first instant's discs (the last is the full colour, 1)."""
TRAIL_ALPHA = (0.08, 0.75)
"""Opacity of a human's trail at the episode's start and at its end (older is fainter)."""
PANEL_INCHES = 4.4
"""Width and height of one figure panel (in)."""
FIGURE_DPI = 150
ANIMATION_DPI = 80
ANIMATION_SPEED = 2.0
"""Playback speed of animations, times real time (``dt = 0.25 s`` at 2x is 8 frames/s)."""
LEGEND_WIDE_INCHES = 9.0
"""Figures at least this wide (in) lay their legend out in four columns, others in two."""
VIEW_ASPECT_MIN = 0.6
"""A panel's view is at least this wide for its height (and this high for its width)."""
SCENE_MARGIN = 0.6
"""Room left around everything a figure draws (m)."""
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


def _frame_axes(ax: Axes, limits: tuple[float, float, float, float], grid: bool = True) -> None:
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
    _frame_axes(ax, scene.limits)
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


def _offscreen(
    width_in: float, height_in: float, dpi: float, layout: Literal["constrained", "tight"]
) -> Figure:
    fig = Figure(figsize=(width_in, height_in), dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


@plain_text
def scene_frame(sim: Any) -> np.ndarray:
    """The current state of a :class:`crowdbench.sim.CrowdSim` as an RGB ``uint8`` image.

    The robots' paths so far are drawn coloured by ``|dk|``, as in :func:`plot_episode`.
    """
    fig = _offscreen(FRAME_PIXELS / FRAME_DPI, FRAME_PIXELS / FRAME_DPI, FRAME_DPI, "tight")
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


REPLAY_TOLERANCE = 0.0
"""Largest difference (m) between the replayed robot path, rounded as results are, and the
recorded one for the replay to count as the same episode: the simulation is deterministic."""


@dataclasses.dataclass(frozen=True)
class Replay:
    """One episode played again from its records, with every agent's positions.

    Attributes:
        planner: the records' planner label.
        scenario: the suite rebuilt from its definition.
        records: the episode's records, one per robot, in robot order.
        positions: ``(T + 1, A, 2)`` every agent's position at every step (m), robots first.
        active: ``(T + 1, A)`` which agents were in the scene at each step.
        radii: ``(A,)`` disc radii (m).
        segments: ``(S, 4)`` the episode's walls (m).
        deviation: largest distance between the replayed and the recorded robot positions (m);
            ``inf`` when the paths differ in length.
        error: the planner error that stopped the replay, if any.
    """

    planner: str
    scenario: Scenario
    records: tuple[dict[str, Any], ...]
    positions: np.ndarray
    active: np.ndarray
    radii: np.ndarray
    segments: np.ndarray
    deviation: float
    error: str | None

    @property
    def n_robots(self) -> int:
        """Number of robots."""
        return self.scenario.n_robots

    @property
    def robot_ends(self) -> tuple[np.ndarray, np.ndarray]:
        """The robots' starts and goals ``(R, 2)`` in this episode (m), drawn or fixed."""
        first = self.records[0]
        episode = self.scenario.episode(int(first["seed"]), int(first["episode"]))
        return episode.positions[: self.n_robots], episode.goals[: self.n_robots]

    @property
    def dt(self) -> float:
        """Control step (s)."""
        return self.scenario.world.dt

    @property
    def matches(self) -> bool:
        """The replayed robot paths equal the recorded ones."""
        return self.deviation <= REPLAY_TOLERANCE

    def robot_path(self, r: int = 0) -> np.ndarray:
        """Robot ``r``'s recorded positions ``(N, 2)`` (m)."""
        return np.asarray(self.records[r]["positions"], dtype=float).reshape(-1, 2)

    @property
    def n_steps(self) -> int:
        """Steps drawn: the longest recorded robot path's, or fewer if the replay ended first."""
        recorded = max(len(self.robot_path(r)) for r in range(len(self.records))) - 1
        return min(recorded, len(self.positions) - 1)


def replay(records: Sequence[Mapping[str, Any]], definition: Mapping[str, Any]) -> Replay:
    """Play an episode again from its records (one per robot) and its scenario definition.

    Args:
        records: the episode's results records (same planner, seed and episode).
        definition: the scenario definition, as kept in ``scenarios.json`` under
            ``"definition"``.

    Raises:
        ResultsError: a record lacks the planner's name or parameters.
    """
    first = records[0]
    if "planner_name" not in first or "planner_params" not in first:
        raise ResultsError(
            f"{first.get('planner')}: record has no planner_name/planner_params: cannot replay"
        )
    scenario = from_dict(definition, f"scenario {first.get('scenario_hash')}")
    choice = PlannerChoice(first["planner_name"], dict(first["planner_params"]))
    built = build_sim(scenario, choice)
    if isinstance(built, str):
        raise ConfigError(built)
    sim = built.sim
    positions: list[np.ndarray] = []
    active: list[np.ndarray] = []

    def keep(sim: CrowdSim) -> None:  # every agent, where the records keep the robots only
        positions.append(sim.positions.copy())
        active.append(sim.world.active.copy())

    # played as the runner played it (one path for an episode), every agent kept
    seed, k = int(first["seed"]), int(first["episode"])
    played = episode_record(built, scenario, choice, seed, k, on_step=keep)
    error = played[0]["reason"] if played[0]["outcome"] == "planner_error" else None
    pos = np.stack(positions)
    ordered = tuple(sorted((dict(r) for r in records), key=lambda r: int(r.get("robot", 0))))
    deviation = 0.0
    for rec in ordered:
        r = int(rec.get("robot", 0))
        recorded = np.asarray(rec["positions"], dtype=float).reshape(-1, 2)
        again = np.round(pos[: len(recorded), r], ROUND_DIGITS)
        if again.shape != recorded.shape:
            deviation = math.inf
            break
        deviation = max(deviation, float(np.max(np.hypot(*(again - recorded).T), initial=0.0)))
    return Replay(
        planner=str(first["planner"]),
        scenario=scenario,
        records=ordered,
        positions=pos,
        active=np.stack(active),
        radii=sim.radii.copy(),
        segments=np.asarray(sim.world.segments, dtype=float).copy(),
        deviation=deviation,
        error=error,
    )


def find_episode(
    results_paths: str | Path | Sequence[str | Path],
    seed: int,
    k: int,
    planners: Sequence[str] | None = None,
    suite: str | None = None,
) -> list[Replay]:
    """Replay episode ``k`` of ``seed`` for each planner found in results files or folders.

    Args:
        results_paths: ``results.jsonl`` files, or folders holding them (searched below).
        seed, k: the episode.
        planners: planner labels (as in the results' ``planner`` field), in panel order;
            default every planner that has the episode, in the order met.
        suite: the suite, needed when the results hold several.

    Raises:
        ConfigError: the episode, a planner or the suite is not in the results, or the
            planners met different scenario definitions.
        ResultsError: a results file or its scenario manifest is unreadable or missing.
    """
    if isinstance(results_paths, (str, Path)):
        results_paths = [results_paths]
    records, manifest = collect(results_paths)
    where = ", ".join(map(str, results_paths))
    suites = sorted({r["suite"] for r in records})
    if suite is None:
        if len(suites) > 1:
            raise ConfigError(f"{where} holds suites {', '.join(suites)}: choose one (--suite)")
    elif suite not in suites:
        raise ConfigError(f"suite {suite!r} is not in {where} (suites: {', '.join(suites)})")
    chosen = suite or (suites[0] if suites else None)
    mine = [
        r
        for r in records
        if r["suite"] == chosen and int(r["seed"]) == seed and int(r["episode"]) == k
    ]
    if not mine:
        seeds = sorted({int(r["seed"]) for r in records if r["suite"] == chosen})
        raise ConfigError(
            f"no episode {seed}:{k} (seed:episode) of {chosen} in {where} "
            f"(seeds there: {', '.join(map(str, seeds)) or 'none'})"
        )
    by_planner: dict[str, dict[int, ResultRecord]] = {}
    for r in mine:  # a repeated line (a resumed run) counts once
        by_planner.setdefault(r["planner"], {})[int(r.get("robot", 0))] = r
    labels = list(planners) if planners else list(by_planner)
    for label in labels:
        if label not in by_planner:
            raise ConfigError(
                f"planner {label!r} has no episode {seed}:{k} in {where} "
                f"(planners: {', '.join(by_planner)})"
            )
    hashes = {r["scenario_hash"] for label in labels for r in by_planner[label].values()}
    if len(hashes) > 1:
        raise ConfigError(
            f"episode {seed}:{k} of {chosen}: the planners ran different scenario definitions "
            f"({', '.join(sorted(hashes))}): they did not meet the same scene"
        )
    digest = hashes.pop()
    if digest not in manifest:
        raise ResultsError(f"scenario {digest} is not in any scenarios.json beside {where}")
    definition = manifest[digest]["definition"]
    return [replay(list(by_planner[label].values()), definition) for label in labels]


def disc_instants(n_steps: int, dt: float, interval: float = DISC_INTERVAL) -> list[int]:
    """Steps at which a figure draws the discs: every ``interval`` (s) and the last step."""
    end = n_steps * dt
    times = np.arange(0.0, end, interval)
    times = times[end - times >= DISC_END_GAP * interval]
    steps = sorted({int(round(t / dt)) for t in times} | {n_steps})
    return steps


def _limits(replays: Sequence[Replay]) -> tuple[float, float, float, float]:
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


def _panel_inches(limits: tuple[float, float, float, float]) -> tuple[float, float]:
    """Width and height of a panel (in) showing ``limits`` at equal aspect."""
    ratio = (limits[1] - limits[0]) / (limits[3] - limits[2])
    if ratio >= 1:
        return PANEL_INCHES, PANEL_INCHES / ratio
    return PANEL_INCHES * ratio, PANEL_INCHES


def _scene(rp: Replay, limits: tuple[float, float, float, float]) -> Scene:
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


def _outcome_text(rp: Replay) -> str:
    parts = []
    for rec in rp.records:
        who = f"robot {rec.get('robot', 0)}: " if len(rp.records) > 1 else ""
        parts.append(f"{who}{rec['outcome']} at {float(rec['time']):.2f} s")
    return "; ".join(parts)


def _mismatch_text(rp: Replay) -> str | None:
    if rp.matches:
        return None
    how = "in length" if math.isinf(rp.deviation) else f"by up to {rp.deviation:.2g} m"
    return f"replay differs from the record {how}: the crowd drawn may not be the one met"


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


def _panel_grid(n: int) -> tuple[int, int]:
    if n <= 4:
        return 1, n
    cols = math.ceil(math.sqrt(n))
    return math.ceil(n / cols), cols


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


def _colorbar(fig: Figure, axes: Sequence[Axes], tau_k: float) -> None:
    sm = ScalarMappable(norm=dk_norm(tau_k), cmap=dk_cmap())
    cbar = fig.colorbar(sm, ax=list(axes), extend="max", shrink=0.85, pad=0.02, aspect=30)
    cbar.set_label("curvature change |dk| (1/m)")
    cbar.ax.axhline(tau_k, color=DISCONTINUITY_COLOR, lw=1.4)
    ticks = [f * tau_k for f in np.linspace(0.0, DK_SCALE, 5)]
    cbar.set_ticks(ticks)
    cbar.set_ticklabels([f"\u03c4k = {t:.2f}" if t == tau_k else f"{t:.2f}" for t in ticks])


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
    for rp in replays:
        msg = _mismatch_text(rp)
        if msg:
            warnings.warn(f"{rp.planner} seed {seed} episode {k}: {msg}", stacklevel=2)
    limits = _limits(replays)
    rows, cols = _panel_grid(len(replays))
    pw, ph = _panel_inches(limits)
    # room for the colour bar on the right, the titles above and the legend below (in)
    width = pw * cols + 1.3
    legend_cols = 4 if width >= LEGEND_WIDE_INCHES else 2
    legend_height = 0.5 if legend_cols == 4 else 0.9
    fig = _offscreen(width, ph * rows + 0.8 * rows + legend_height, dpi, "constrained")
    axes = [fig.add_subplot(rows, cols, i + 1) for i in range(len(replays))]
    panels_steps: list[list[int]] = []
    curv: list[tuple[PathCurvature, ...]] = []
    n_jumps = 0
    for ax, rp in zip(axes, replays, strict=True):
        steps = disc_instants(rp.n_steps, rp.dt, interval)
        panels_steps.append(steps)
        stats = _draw_panel(ax, rp, _scene(rp, limits), steps, tau_k)
        curv.append(stats)
        n_jumps += sum(len(s.discontinuities) for s in stats)
        lines = [rp.planner, _outcome_text(rp)]
        windows = sum(s.n_windows for s in stats)
        jumps = sum(len(s.discontinuities) for s in stats)
        lines.append(f"{jumps} of {windows} windows with |dk| \u2265 \u03c4k")
        ax.set_title("\n".join(lines), fontsize=10)
        msg = _mismatch_text(rp)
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
    _colorbar(fig, axes, tau_k)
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
    _frame_axes(ax, scene.limits)
    return stats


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
        results_paths, seed, k, planners, suite: as :func:`plot_episode`.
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
    for rp in replays:
        msg = _mismatch_text(rp)
        if msg:
            warnings.warn(f"{rp.planner} seed {seed} episode {k}: {msg}", stacklevel=2)
    limits = _limits(replays)
    scenes = [_scene(rp, limits) for rp in replays]
    rows, cols = _panel_grid(len(replays))
    # even pixel sizes: H.264 in yuv420p needs them
    pw, ph = _panel_inches(limits)
    w_px = 2 * round((pw * cols + 1.3) * dpi / 2)
    h_px = 2 * round((ph * rows + 0.9 * rows + 0.3) * dpi / 2)
    fig = _offscreen(w_px / dpi, h_px / dpi, dpi, "constrained")
    axes = [fig.add_subplot(rows, cols, i + 1) for i in range(len(replays))]
    _colorbar(fig, axes, tau_k)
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
                status = _outcome_text(rp) if s == rp.n_steps else "running"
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
