"""``crowdbench plot-training``: the learning curves of a training run, as a figure."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from crowdbench.config import ConfigError
from crowdbench.figure_formats import STATIC_SUFFIXES


def add_parser(sub: Any) -> argparse.ArgumentParser:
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


def run(args: argparse.Namespace) -> int:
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
