"""The ``crowdbench render`` and ``crowdbench plot-training`` commands.

Kept apart from the drawing modules (:mod:`crowdbench.render`) so that building the
command-line parser does not import matplotlib: every other command starts faster.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

from crowdbench.config import ConfigError
from crowdbench.figure_formats import ANIMATION_SUFFIXES, DISC_INTERVAL, STATIC_SUFFIXES

MAX_FPS = 240
MIN_DPI, MAX_DPI = 10.0, 1200.0


def _episode_arg(text: str) -> tuple[int, int]:
    seed, sep, k = text.partition(":")
    try:
        if not sep:
            raise ValueError
        value = (int(seed), int(k))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected SEED:K (two integers, e.g. 3:17), got {text!r}"
        ) from None
    if min(value) < 0:
        raise argparse.ArgumentTypeError(f"expected SEED:K >= 0, got {text!r}")
    return value


def add_render_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench render`` to an ``add_subparsers()`` object and return its parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "render",
        help="draw an episode from results: a figure (one panel per planner) or an animation",
        description="Draw episode SEED:K from results files: a PNG/PDF/SVG figure, one panel "
        "per planner on the same scene, or with --animate a GIF/MP4 animation.",
    )
    p.add_argument("results", nargs="+", help="results.jsonl files or folders holding them")
    p.add_argument(
        "--episode", required=True, type=_episode_arg, metavar="SEED:K", help="seed and episode"
    )
    p.add_argument(
        "--planner",
        action="append",
        metavar="NAME",
        help="planner label as in the results (repeatable, one panel each; default: all)",
    )
    p.add_argument("--suite", help="suite name, when the results hold several")
    p.add_argument(
        "--interval",
        type=float,
        default=DISC_INTERVAL,
        metavar="SECONDS",
        help=f"figure: time between the instants whose discs are drawn (default {DISC_INTERVAL:g})",
    )
    p.add_argument("--animate", action="store_true", help="write an animation (.gif or .mp4)")
    p.add_argument(
        "--fps",
        type=_bounded(int, 1, MAX_FPS),
        help=f"animation frames per second, 1 to {MAX_FPS} (default: 2x real time)",
    )
    p.add_argument(
        "--dpi",
        type=_bounded(float, MIN_DPI, MAX_DPI),
        help=f"resolution in dots per inch, {MIN_DPI:g} to {MAX_DPI:g}",
    )
    p.add_argument("--out", required=True, help="FILE.png|.pdf|.svg, or with --animate .gif|.mp4")
    p.add_argument(
        "--allow-import",
        action="append",
        default=[],
        metavar="NAME",
        help="a 'pkg.mod:Class' planner the results name that may be imported (repeatable): "
        "a name read from a file is never imported otherwise",
    )
    return p


def _bounded(kind: type, lo: float, hi: float) -> Any:
    """An argparse type: a number of ``kind`` in ``[lo, hi]``."""

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected {'an integer' if kind is int else 'a number'}, got {text[:40]!r}"
            ) from None
        if not lo <= value <= hi:  # False for NaN too
            raise argparse.ArgumentTypeError(f"expected {lo:g} to {hi:g}, got {text[:40]!r}")
        return value

    return parse


def cmd_render(args: argparse.Namespace) -> int:
    """Run ``crowdbench render``; user errors raise :class:`ConfigError` or ``ResultsError``."""
    from crowdbench.episode_animation import ANIMATION_DPI, animate_episode
    from crowdbench.episode_figure import FIGURE_DPI, plot_episode
    from crowdbench.outputs import out_folder
    from crowdbench.registry import only_registered

    if not args.out.strip():
        raise ConfigError("--out: empty path (give FILE.png, .pdf, .svg, .gif or .mp4)")
    out = Path(args.out)
    if out.is_dir():
        raise ConfigError(f"--out {out}: is a folder (give a file name)")
    out_folder(out.parent)
    suffix = out.suffix.lower()
    seed, k = args.episode
    animate = args.animate or suffix in ANIMATION_SUFFIXES
    if animate and suffix not in ANIMATION_SUFFIXES:
        raise ConfigError(f"--out {out}: an animation is written as .gif or .mp4")
    if not animate and args.fps is not None:
        raise ConfigError("--fps is for animations (--animate)")
    if not 0 < args.interval <= 1e6:
        raise ConfigError(f"--interval: expected a time in (0, 1e6] s, got {args.interval}")
    with warnings.catch_warnings(record=True) as caught, only_registered(args.allow_import):
        warnings.simplefilter("always")
        if animate:
            path = animate_episode(
                args.results, seed, k, args.planner, out, suite=args.suite, fps=args.fps,
                dpi=args.dpi or ANIMATION_DPI,
            )  # fmt: skip
        else:
            path = plot_episode(
                args.results, seed, k, args.planner, out, suite=args.suite,
                interval=args.interval, dpi=args.dpi or FIGURE_DPI,
            ).path  # fmt: skip
    for w in caught:
        print(f"crowdbench: warning: {w.message}", file=sys.stderr)
    print(f"wrote {path}")
    return 0


def add_plot_training_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench plot-training`` to an ``add_subparsers()`` object; return its parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "plot-training",
        help="plot learning curves of a training run",
        description="Plot mean return, success and collision rates against environment steps "
        "from a training run folder's progress.jsonl.",
    )
    p.add_argument("logdir", help="training run folder (or its progress.jsonl)")
    p.add_argument("--out", required=True, help="the figure (FILE.png)")
    return p


def cmd_plot_training(args: argparse.Namespace) -> int:
    """Run ``crowdbench plot-training``; user errors raise :class:`ConfigError`."""
    from crowdbench.training.curves import plot_training, read_progress

    logdir = Path(args.logdir)
    log = logdir / "progress.jsonl" if logdir.is_dir() else logdir
    if not log.is_file():
        raise ConfigError(f"{logdir}: no training log (expected {log})")
    if not read_progress(log):
        raise ConfigError(f"{log}: no iteration logged yet")
    from crowdbench.outputs import out_folder

    out = Path(args.out)
    if out.suffix.lower() not in STATIC_SUFFIXES:
        raise ConfigError(f"--out {out}: learning curves are written as .png, .pdf or .svg")
    out_folder(out.parent)
    print(f"wrote {plot_training(logdir, out)}")
    return 0
