"""What the ``crowdbench`` commands share on the command line: argument types, the usage error.

Each command is a module of its own (``crowdbench/cli_*.py``); :mod:`crowdbench.cli` builds
the parser from them and dispatches. A bad value is an ``argparse`` type error, which the
parser turns into one line and exit code 2; a command that finds its arguments inconsistent
raises :class:`UsageError`, which ends the same way. Nothing here imports more than the
standard library and crowdbench's config checks, so that building the parser stays fast.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from crowdbench.config import ConfigError, check_field
from crowdbench.results import unique_records
from crowdbench.training.arguments import positive_int

MAX_WORKERS = 256  # runner.MAX_WORKERS, not imported here: the parser starts fast
MAX_TIMEOUT = 86_400.0  # s: runner.MAX_PLANNER_TIMEOUT
ALLOW_IMPORT_HELP = (
    "a 'pkg.mod:Class' planner the results name that may be imported (repeatable): a name "
    "read from a file is never imported otherwise"
)


class UsageError(Exception):
    """A command-line usage error (exit code 2)."""


def protocol_int(field: str) -> Any:
    """An argparse type: an integer within the bounds the suite file's ``protocol.FIELD`` has."""

    def parse(text: str) -> int:
        from crowdbench.specs import ProtocolSpec

        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text[:40]!r}") from None
        try:
            check_field(ProtocolSpec, field, value, "value", key=field)
        except ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc).partition(": ")[2]) from None
        return value

    parse.__name__ = field  # argparse names the type in some messages
    return parse


def workers_int(text: str) -> int:
    """An argparse type: a number of worker processes, 1 to :data:`MAX_WORKERS`."""
    value = positive_int(text)
    if value > MAX_WORKERS:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_WORKERS} workers, got {text}")
    return value


def timeout_seconds(text: str) -> float | None:
    """An argparse type: seconds in (0, 86400], or 0 for no limit (None)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text[:40]!r}") from None
    if value == 0:
        return None
    if not (math.isfinite(value) and 0 < value <= MAX_TIMEOUT):
        raise argparse.ArgumentTypeError(
            f"expected seconds in (0, 86400], or 0 for no limit, got {text[:40]!r}"
        )
    return value


def non_negative_int(text: str) -> int:
    """An argparse type: an integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def bounded(kind: type, lo: float, hi: float) -> Any:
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


def add_selection(p: argparse.ArgumentParser) -> None:
    """Add the results-reading commands' ``results``, ``--planner`` and ``--suite``."""
    p.add_argument("results", nargs="+", help="results.jsonl files or folders holding them")
    p.add_argument("--planner", action="append", default=[], metavar="LABEL",
                   help="only this planner (its label in the results; repeatable)")  # fmt: skip
    p.add_argument("--suite", action="append", default=[], metavar="NAME",
                   help="only this suite (repeatable)")  # fmt: skip


def selected(records: list[Any], args: argparse.Namespace) -> dict[tuple[str, str], list[Any]]:
    """The records :func:`add_selection`'s arguments ask for, by ``(suite, planner)``, in order.

    One record per seed, episode and robot, the last one read, as a board counts them: a
    resumed run may have written a line twice.

    Raises:
        ConfigError: a suite or planner asked for is not in the results, or no record is left.
    """
    unique = unique_records(
        r
        for r in records
        if (not args.suite or r["suite"] in args.suite)
        and (not args.planner or r["planner"] in args.planner)
    )
    groups: dict[tuple[str, str], list[Any]] = {}
    for r in unique:
        groups.setdefault((r["suite"], r["planner"]), []).append(r)
    for name, asked, known in (
        ("--suite", args.suite, {s for s, _ in groups}),
        ("--planner", args.planner, {p for _, p in groups}),
    ):
        missing = sorted(set(asked) - known)
        if missing:
            raise ConfigError(f"{name} {', '.join(missing)}: not in the results")
    if not groups:
        raise ConfigError(f"{', '.join(args.results)}: no episodes")
    return dict(sorted(groups.items()))
