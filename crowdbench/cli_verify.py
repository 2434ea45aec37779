"""``crowdbench verify``: a results file checked complete and a sample of it replayed exactly."""

from __future__ import annotations

import argparse
from typing import Any

from crowdbench.cli_args import ALLOW_IMPORT_HELP, non_negative_int
from crowdbench.provenance import short_commit
from crowdbench.training.arguments import positive_int


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench verify`` to an ``add_subparsers()`` object; return its parser."""
    ve: argparse.ArgumentParser = sub.add_parser(
        "verify", help="replay a sample of a results file and compare exactly"
    )
    ve.add_argument("results", help="a results.jsonl file or the folder holding it")
    ve.add_argument("--sample", type=positive_int, default=20, help="episodes to replay (20)")
    ve.add_argument("--seed", type=non_negative_int, default=0, help="seed of the sampling (0)")
    ve.add_argument("--allow-import", action="append", default=[], metavar="NAME",
                    help=ALLOW_IMPORT_HELP)  # fmt: skip
    return ve


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench verify``: exit code 1 when an episode does not reproduce."""
    from crowdbench.verify import verify

    checked, problems, code = verify(
        args.results, sample=args.sample, rng_seed=args.seed, allow_import=args.allow_import
    )
    for line in problems:
        print(f"mismatch: {line}")
    status = "reproduced exactly" if not problems else f"{len(problems)} did not reproduce"
    print(f"{checked} episodes replayed with code {short_commit(code['commit'])}: {status}")
    return 1 if problems else 0
