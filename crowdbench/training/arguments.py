"""The arguments of ``crowdbench train``, shared by the CLI and ``-m crowdbench.training.train``.

Kept apart from :mod:`crowdbench.training.train` so that building the command line imports
neither torch nor rsl-rl.
"""

from __future__ import annotations

import argparse


def positive_int(text: str) -> int:
    """``text`` as an integer >= 1, or the argparse error that says why not."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a positive integer, got {text[:40]!r}"
        ) from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``crowdbench train`` (also ``python -m crowdbench.training.train``)."""
    parser.add_argument("config", help="training config YAML (see training/)")
    parser.add_argument("--out", help="run folder (default: runs/train/<config name>)")
    parser.add_argument(
        "--steps",
        type=positive_int,
        help="total environment steps (overrides config), rounded up to whole PPO iterations "
        "of num_envs x ppo.num_steps_per_env steps (480 in the shipped configs)",
    )
    parser.add_argument(
        "--processes",
        type=positive_int,
        help="training processes, one core each (overrides the config's processes): each "
        "steps num_envs / P of the worlds and PPO averages their gradients; a run may resume "
        "with another count",
    )
    parser.add_argument("--no-resume", action="store_true", help="start over in --out")
    parser.add_argument(
        "--export-from",
        metavar="STATE",
        help="train nothing: export the policy of this training state of the run "
        "(OUT/checkpoints/step_<steps>.pt or last.pt: its path, or its name alone)",
    )
