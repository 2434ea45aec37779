"""Charts for the leaderboard page: the composite and its parts, and the five scores.

:func:`leaderboard_charts` returns an HTML fragment with, per suite, two PNG images embedded
as base64 ``data:`` URIs (the page needs nothing from the network, so it opens offline):

* a stacked bar per planner of the composite ``F``: each part is a weight times a score,
  ``w_saf F_saf + w_suc F_suc + w_comf F_comf + w_traj F_traj + w_effic F_effic``
  (docs/definitions.md §4; 0.40, 0.25, 0.15, 0.12, 0.08 by default), so a bar's length is ``F``;
* a radar of the five scores, one polygon per planner.

Scores are the means over seeds shown in the table. Pass the fragment to
:func:`crowdbench.leaderboard.write` as ``extra_html``.
"""

from __future__ import annotations

import base64
import functools
import html
import io
import math
from collections.abc import Callable, Sequence
from typing import ParamSpec, TypeVar

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.projections.polar import PolarAxes

from crowdbench.leaderboard import Board, Row
from crowdbench.scoring import DEFAULT_WEIGHTS, Weights

P = ParamSpec("P")
R = TypeVar("R")


def plain_text(fn: Callable[P, R]) -> Callable[P, R]:
    """Run ``fn`` with matplotlib reading every text as plain text (no mathtext, no TeX).

    Wrap both the functions that create text and those that draw it: tick labels are made
    when the figure is drawn.
    """

    @functools.wraps(fn)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        # labels are data (suite names, planner labels): a "$" in one is a dollar, not TeX
        with matplotlib.rc_context({"text.usetex": False, "text.parse_math": False}):
            return fn(*args, **kwargs)

    return wrapper


PARTS = (
    ("F_saf", "saf", "safety"),
    ("F_suc", "suc", "success"),
    ("F_comf", "comf", "comfort"),
    ("F_traj", "traj", "trajectory"),
    ("F_effic", "effic", "efficiency"),
)
"""Score key, :class:`crowdbench.scoring.Weights` field and name of the composite's parts."""
PART_COLORS = ("#0072b2", "#009e73", "#e69f00", "#cc79a7", "#56b4e9")
"""Okabe-Ito colours (readable by colour-blind readers), one per part."""
PLANNER_COLORS = (
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#f0e442", "#000000",
)  # fmt: skip
CHART_DPI = 110
BAR_INCHES = 0.42
"""Height of one planner's bar (in)."""


LABEL_CHARS = 56
"""Longest planner label a chart prints whole; a longer one (a checkpoint path) keeps its
start and end: the axes would otherwise shrink to nothing beside it."""


def _label(text: str, limit: int = LABEL_CHARS) -> str:
    """``text``, or its first and last characters around an ellipsis when longer than ``limit``."""
    if len(text) <= limit:
        return text
    head = (limit - 1) // 2
    return text[:head] + "\u2026" + text[len(text) - (limit - 1 - head) :]


@plain_text
def _png(fig: Figure) -> str:
    """The figure as a base64 PNG data URI."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=CHART_DPI)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), dpi=CHART_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _mean0(row: Row, key: str) -> float:
    """Mean over seeds of ``key``, 0 where undefined (as the scorer counts it)."""
    value = row.mean(key)
    return 0.0 if math.isnan(value) else float(value)


@plain_text
def composite_chart(board: Board, weights: Weights = DEFAULT_WEIGHTS) -> Figure:
    """Stacked horizontal bars: each planner's ``F`` as its five weighted parts, best on top."""
    rows = board.rows
    fig = _figure(7.2, 1.3 + BAR_INCHES * max(len(rows), 1))
    ax = fig.add_subplot(1, 1, 1)
    y = np.arange(len(rows))[::-1]  # rank 1 at the top
    left = np.zeros(len(rows))
    for (key, field, name), color in zip(PARTS, PART_COLORS, strict=True):
        w = float(getattr(weights, field))
        part = np.array([w * _mean0(r, key) for r in rows])
        ax.barh(y, part, left=left, color=color, height=0.7, label=f"{w:.2f} {key} ({name})")
        left += part
    for yi, r, total in zip(y, rows, left, strict=True):
        f = r.mean("F")
        text = "-" if math.isnan(f) else f"{f:.3f}"
        ax.text(total + 0.01, yi, text, va="center", fontsize=8.5)
    names = [r.planner if not r.training else f"{r.planner} ({r.training})" for r in rows]
    ax.set_yticks(y, [_label(name) for name in names])
    ax.set_xlim(0, 1.08)
    ax.set_xlabel("composite score F (the bar) = sum of weighted scores")
    ax.set_title(f"{board.suite}: composite F and its weighted parts", fontsize=10)
    ax.grid(axis="x", color="#e6e6e6", lw=0.6)
    ax.set_axisbelow(True)
    fig.legend(loc="outside lower center", ncols=3, frameon=False, fontsize=7.5)
    return fig


@plain_text
def radar_chart(board: Board) -> Figure:
    """The five scores (0 to 1, outward is better) of each planner on one radar."""
    fig = _figure(4.6, 4.4)
    ax = fig.add_subplot(1, 1, 1, projection="polar")
    assert isinstance(ax, PolarAxes)
    angles = np.linspace(0.0, 2.0 * np.pi, len(PARTS), endpoint=False)
    closed = np.concatenate([angles, angles[:1]])
    for i, r in enumerate(board.rows):
        values = np.array([_mean0(r, key) for key, _, _ in PARTS])
        color = PLANNER_COLORS[i % len(PLANNER_COLORS)]
        ls = "-" if i < len(PLANNER_COLORS) else "--"
        vals = np.concatenate([values, values[:1]])
        ax.plot(closed, vals, color=color, lw=1.6, ls=ls, label=_label(r.planner))
        ax.fill(closed, vals, color=color, alpha=0.08)
    ax.set_theta_offset(np.pi / 2)  # safety, the heaviest weight, at the top; then clockwise
    ax.set_theta_direction(-1)
    ax.set_xticks(angles, [f"{key}\n({name})" for key, _, name in PARTS], fontsize=8)
    ax.set_ylim(0, 1)
    ax.set_rlabel_position(180.0 / len(PARTS))  # the radial ticks between two score axes
    ax.set_yticks([0.25, 0.5, 0.75, 1.0], ["0.25", "0.5", "0.75", "1"], fontsize=7)
    ax.set_title(f"{board.suite}: the five scores", fontsize=10)
    fig.legend(loc="outside lower center", ncols=3, frameon=False, fontsize=7.5)
    return fig


@plain_text
def leaderboard_charts(boards: Sequence[Board], weights: Weights = DEFAULT_WEIGHTS) -> str:
    """HTML with, per suite, the composite chart and the radar of scores as embedded PNGs.

    Args:
        boards: the leaderboards (:func:`crowdbench.leaderboard.build_boards`).
        weights: the composite's weights (the scorer's defaults, docs/definitions.md §4).

    Returns:
        A ``<section>`` to pass as ``extra_html`` to :func:`crowdbench.leaderboard.write`;
        empty when no board has a row.
    """
    parts = []
    for b in boards:
        if not b.rows:
            continue
        suite = html.escape(b.suite)
        bar = composite_chart(b, weights)
        radar = radar_chart(b)
        parts.append(
            f"<h3>{suite}</h3><div class='chart-row'>"
            f"<figure><img src='{_png(bar)}' alt='{suite}: composite F of each planner, as "
            "its five weighted parts'><figcaption>Composite F (bar length) as the sum of its "
            "weighted scores, means over seeds.</figcaption></figure>"
            f"<figure><img src='{_png(radar)}' alt='{suite}: the five scores of each planner'>"
            "<figcaption>The five scores, 0 at the centre to 1 at the rim (higher is better)."
            "</figcaption></figure></div>"
        )
    if not parts:
        return ""
    style = (
        "<style>.charts .chart-row{display:flex;flex-wrap:wrap;gap:1.5em;align-items:flex-start}"
        ".charts figure{margin:0}.charts img{max-width:100%;height:auto}"
        ".charts figcaption{font-size:13px;color:#555;max-width:36em}</style>"
    )
    return f"{style}<section class='charts'><h2>Scores at a glance</h2>{''.join(parts)}</section>"
