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
        help="plot learning curves of a training run, or of several side by side",
        description="Plot mean return, success and collision rates against environment steps "
        "from a training run folder's progress.jsonl, with the held-out scores of its snapshots "
        "(evaluations.jsonl, written by training/evaluate_snapshots.py) where it has them. "
        "Several folders make one figure that compares them: a curve a run, and a panel of "
        "their held-out F.",
    )
    p.add_argument(
        "logdir", nargs="+", help="training run folder (or its progress.jsonl); several compare"
    )
    p.add_argument(
        "--label",
        action="append",
        metavar="NAME",
        help="with several runs: a run's name in the legend, once a run in order (default: "
        "each config's name); runs of one label share a colour and an entry",
    )
    p.add_argument("--out", required=True, help="the figure (FILE.png)")
    p.add_argument(
        "--exported",
        type=int,
        metavar="STEPS",
        help="draw a dashed line at this many env steps: the snapshot a policy was exported from",
    )
    p.add_argument(
        "--until",
        type=int,
        metavar="STEPS",
        help="plot only up to this many env steps (a run that went on after its export)",
    )
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench plot-training``; user errors raise :class:`ConfigError`."""
    from crowdbench.training.curves import plot_runs, plot_training, read_progress

    for logdir in map(Path, args.logdir):
        log = logdir / "progress.jsonl" if logdir.is_dir() else logdir
        if not log.is_file():
            raise ConfigError(f"{logdir}: no training log (expected {log})")
        if not read_progress(log):
            raise ConfigError(f"{log}: no iteration logged yet")
    runs = len(args.logdir)
    if args.label is not None and (runs == 1 or len(args.label) != runs):
        raise ConfigError(
            f"--label: {len(args.label)} given for {runs} run(s); with several runs, give one "
            "a run, in order, or none"
        )
    from crowdbench.outputs import out_folder

    out = Path(args.out)
    if out.suffix.lower() not in STATIC_SUFFIXES:
        raise ConfigError(f"--out {out}: learning curves are written as .png, .pdf or .svg")
    for flag, value in (("--exported", args.exported), ("--until", args.until)):
        if value is not None and value <= 0:
            raise ConfigError(f"{flag} {value}: env steps must be positive")
    out_folder(out.parent)
    marks = {"mark_steps": args.exported, "until": args.until}
    if runs == 1:
        print(f"wrote {plot_training(args.logdir[0], out, **marks)}")
    else:
        print(f"wrote {plot_runs(args.logdir, out, labels=args.label, **marks)}")
    return 0
