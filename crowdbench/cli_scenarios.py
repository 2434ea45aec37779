"""``crowdbench scenarios``: the shipped suites listed, or suite files validated."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from crowdbench.cli_args import UsageError
from crowdbench.config import ConfigError


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench scenarios`` to an ``add_subparsers()`` object; return its parser."""
    sc: argparse.ArgumentParser = sub.add_parser(
        "scenarios", help="list shipped suites, or validate suite files"
    )
    sc.add_argument(
        "action",
        nargs="?",
        default="list",
        choices=["list", "validate"],
        help="list: the shipped suites, a line each (the default); validate: check suite "
        "files (default: the shipped ones), a line each, exit 2 if one does not load",
    )
    sc.add_argument("files", nargs="*", help="suite files to validate")
    return sc


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench scenarios``; exit code 2 when a file does not validate."""
    from crowdbench.scenario import load, shipped_suites

    if args.action == "list":
        if args.files:
            raise UsageError("crowdbench scenarios list: takes no files (use 'validate FILE...')")
        for name, path in shipped_suites().items():
            spec = load(path)
            print(
                f"{name}: {spec.layout.kind}, {spec.n_humans} humans, {spec.n_robots} robot(s), "
                f"{spec.protocol.seeds} x {spec.protocol.episodes} episodes  ({path})"
            )
        return 0
    files = args.files or [str(p) for p in shipped_suites().values()]
    failed = 0
    for f in files:
        try:
            spec = load(f)
            spec.episode(spec.protocol.first_seed, 0)
            print(f"ok: {f} ({spec.name}, scenario {spec.digest()})")
        except ConfigError as exc:
            print(f"invalid: {exc}", file=sys.stderr)
            failed += 1
    return 2 if failed else 0
