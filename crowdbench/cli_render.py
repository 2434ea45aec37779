"""``crowdbench render``: an episode drawn from results, as a figure or an animation.

Building the parser imports no matplotlib (the drawing modules are imported when the command
runs), so that every other command starts faster.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

from crowdbench.cli_args import ALLOW_IMPORT_HELP, bounded
from crowdbench.config import ConfigError
from crowdbench.figure_formats import ANIMATION_SUFFIXES, DISC_INTERVAL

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


def add_parser(sub: Any) -> argparse.ArgumentParser:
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
        type=bounded(int, 1, MAX_FPS),
        help=f"animation frames per second, 1 to {MAX_FPS} (default: 2x real time)",
    )
    p.add_argument(
        "--dpi",
        type=bounded(float, MIN_DPI, MAX_DPI),
        help=f"resolution in dots per inch, {MIN_DPI:g} to {MAX_DPI:g}",
    )
    p.add_argument("--out", required=True, help="FILE.png|.pdf|.svg, or with --animate .gif|.mp4")
    p.add_argument(
        "--allow-import",
        action="append",
        default=[],
        metavar="NAME",
        help=ALLOW_IMPORT_HELP,
    )
    return p


def run(args: argparse.Namespace) -> int:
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
