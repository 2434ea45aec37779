"""``crowdbench train``: a learned policy trained with rsl-rl's PPO (:mod:`crowdbench.training`)."""

from __future__ import annotations

import argparse
from typing import Any

from crowdbench.training.arguments import add_train_arguments


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench train`` to an ``add_subparsers()`` object; return its parser."""
    parser: argparse.ArgumentParser = sub.add_parser(
        "train", help="train a learned policy with rsl-rl PPO"
    )
    add_train_arguments(parser)
    return parser


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench train`` (torch and rsl-rl are imported only now)."""
    from crowdbench.training.train import run_train_command

    return run_train_command(args)
