"""Seeing an episode: crowdbench's drawing API in one namespace.

The work is done in modules of one job each, whose public names this module gathers, so that
``crowdbench.render.plot_episode`` and the env's ``render.scene_frame`` stay where users and
tests find them:

- :mod:`crowdbench.drawing`: the primitives (walls, discs, fading trails, the robot's path
  coloured by its curvature change ``|dk|``, docs/definitions.md §3) and their colours;
- :mod:`crowdbench.frames`: the env's frames (``render_mode="rgb_array"`` and ``"human"``);
- :mod:`crowdbench.replay`: an episode played again from its records, to draw its crowd;
- :mod:`crowdbench.panels`: the view, grid and titles that a figure and an animation share;
- :mod:`crowdbench.episode_figure`: the published-style figure, one panel per planner;
- :mod:`crowdbench.episode_animation`: the same episode as a GIF or MP4.
"""

from __future__ import annotations

from crowdbench.drawing import (
    DISCONTINUITY_COLOR,
    GOAL_COLOR,
    HUMAN_COLOR,
    ROBOT_COLOR,
    START_COLOR,
    WALL_COLOR,
    PathCurvature,
    Scene,
    disc_color,
    dk_cmap,
    dk_norm,
    draw_discs,
    draw_robot_path,
    draw_scene,
    draw_start_goal,
    draw_state,
    draw_trails,
    draw_walls,
    instant_strength,
    path_curvature,
)
from crowdbench.episode_animation import ANIMATION_DPI, ANIMATION_SPEED, animate_episode
from crowdbench.episode_figure import FIGURE_DPI, EpisodeFigure, Panel, disc_instants, plot_episode
from crowdbench.frames import FRAME_PIXELS, scene_frame, show_frame
from crowdbench.replay import REPLAY_TOLERANCE, Replay, find_episode, replay

__all__ = [
    "ANIMATION_DPI",
    "ANIMATION_SPEED",
    "DISCONTINUITY_COLOR",
    "FIGURE_DPI",
    "FRAME_PIXELS",
    "GOAL_COLOR",
    "HUMAN_COLOR",
    "REPLAY_TOLERANCE",
    "ROBOT_COLOR",
    "START_COLOR",
    "WALL_COLOR",
    "EpisodeFigure",
    "Panel",
    "PathCurvature",
    "Replay",
    "Scene",
    "animate_episode",
    "disc_color",
    "disc_instants",
    "dk_cmap",
    "dk_norm",
    "draw_discs",
    "draw_robot_path",
    "draw_scene",
    "draw_start_goal",
    "draw_state",
    "draw_trails",
    "draw_walls",
    "find_episode",
    "instant_strength",
    "path_curvature",
    "plot_episode",
    "replay",
    "scene_frame",
    "show_frame",
]
