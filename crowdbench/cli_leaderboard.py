"""``crowdbench leaderboard``: results files in, ranked tables out (markdown, CSV, HTML, JSON)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from crowdbench.cli_args import UsageError


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench leaderboard`` to an ``add_subparsers()`` object; return its parser."""
    lb: argparse.ArgumentParser = sub.add_parser(
        "leaderboard", help="rank planners from results files"
    )
    lb.add_argument("results", nargs="+", help="results.jsonl files or folders holding them")
    lb.add_argument("--out", required=True, help="folder for leaderboard.md/.csv/.html/.json")
    lb.add_argument(
        "--allow-mixed",
        action="store_true",
        help="accept results from different code versions or scenario definitions",
    )
    lb.add_argument("--quiet", action="store_true", help="do not print the markdown table")
    return lb


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench leaderboard``; user errors raise ``ResultsError`` or ``ConfigError``."""
    from crowdbench import leaderboard
    from crowdbench.outputs import out_folder
    from crowdbench.results import collect

    out_folder(args.out)  # before any work: a bad --out is the first thing to hear of

    def warn(msg: str) -> None:
        print(f"crowdbench: warning: {msg}", file=sys.stderr)

    records, manifest = collect(args.results, warn=warn)
    if not records:
        raise UsageError(f"crowdbench leaderboard: no episodes in {', '.join(args.results)}")
    from crowdbench.charts import leaderboard_charts

    boards = leaderboard.build_boards(records, manifest, allow_mixed=args.allow_mixed)
    for line in leaderboard.uneven_rows(records):
        warn(line)
    lost = leaderboard.dropped_suites(boards, args.out)
    if lost:
        warn(
            f"{args.out} held boards of {', '.join(lost)}, which these results do not hold: "
            "they are left out of the boards written now (give every suite's results to keep "
            "them)"
        )
    paths = leaderboard.write(boards, args.out, extra_html=leaderboard_charts(boards))
    if not args.quiet:
        print(leaderboard.to_markdown(boards))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
