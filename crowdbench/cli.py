"""The ``crowdbench`` command: its parser, and the dispatch to one module per command.

``crowdbench run SUITE.yaml --planner orca --out runs/x``, ``crowdbench leaderboard runs/x
--out leaderboards/x``, ``crowdbench planners``, ``crowdbench scenarios [list|validate]``,
``crowdbench verify``, ``crowdbench train CONFIG.yaml``, ``crowdbench export``, ``crowdbench
render``, ``crowdbench collisions``, ``crowdbench curvature`` and ``crowdbench plot-training``:
each is a module
``crowdbench/cli_NAME.py`` with ``add_parser(sub)`` and ``run(args)``. A user error (bad flag,
bad file, unknown planner) ends in one line on stderr and exit code 2, never in a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import Any, NoReturn, Protocol

from crowdbench import (
    cli_collisions,
    cli_curvature,
    cli_export,
    cli_leaderboard,
    cli_planners,
    cli_plot_training,
    cli_render,
    cli_run,
    cli_scenarios,
    cli_train,
    cli_verify,
)
from crowdbench.cli_args import UsageError
from crowdbench.config import ConfigError
from crowdbench.registry import UnknownPlannerError

USER_ERRORS: tuple[type[BaseException], ...] = (
    ConfigError,
    UnknownPlannerError,
    FileNotFoundError,
    IsADirectoryError,
    NotADirectoryError,
    FileExistsError,
    PermissionError,
)


class Command(Protocol):
    """What a command's module gives: its parser, and what it does (the exit code)."""

    def add_parser(self, sub: Any) -> argparse.ArgumentParser: ...  # noqa: D102

    def run(self, args: argparse.Namespace) -> int: ...  # noqa: D102


COMMANDS: dict[str, Command] = {  # in the order --help lists them
    "run": cli_run,
    "leaderboard": cli_leaderboard,
    "planners": cli_planners,
    "scenarios": cli_scenarios,
    "verify": cli_verify,
    "train": cli_train,
    "export": cli_export,
    "render": cli_render,
    "collisions": cli_collisions,
    "curvature": cli_curvature,
    "plot-training": cli_plot_training,
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        """One line, exit 2 (argparse prints the whole usage otherwise)."""
        raise UsageError(f"{self.prog}: {message} (see --help)")


class _Version(argparse.Action):
    """``--version``: the version and commit of :func:`crowdbench.provenance.code_version`.

    Asked only when given (it runs git), not each time the parser is built.
    """

    def __call__(self, parser: Any, namespace: Any, values: Any, option: Any = None) -> None:
        from crowdbench.provenance import code_version

        code = code_version()
        print(f"crowdbench {code['version']} (commit {code['commit']})")
        parser.exit(0)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="crowdbench", description="Benchmark robot navigation in crowds.")
    p.add_argument(
        "--version",
        action=_Version,
        nargs=0,
        help="print the version and the commit that results record, and exit",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for command in COMMANDS.values():
        command.add_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``crowdbench`` command; returns the exit code."""
    from crowdbench.results import ResultsError

    try:
        args = _parser().parse_args(argv)
        return COMMANDS[args.command].run(args)
    except UsageError as exc:
        print(str(exc), file=sys.stderr)
        return 2
    except USER_ERRORS + (ResultsError,) as exc:
        print(f"crowdbench: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head`: not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the flush at exit
        return 0
    except KeyboardInterrupt:
        print("crowdbench: interrupted (a rerun of the same command resumes)", file=sys.stderr)
        return 130
    except RecursionError:  # a YAML or JSON file nested thousands deep
        print("crowdbench: error: input nested too deeply to read", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
