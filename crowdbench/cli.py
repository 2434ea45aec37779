"""The ``crowdbench`` command.

``crowdbench run SUITE.yaml --planner orca --out runs/x``, ``crowdbench leaderboard runs/x
--out leaderboards/x``, ``crowdbench planners``, ``crowdbench scenarios [list|validate]``,
``crowdbench train CONFIG.yaml``. A user error (bad flag, bad file, unknown planner) ends in one
line on stderr and exit code 2, never in a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from crowdbench.config import ConfigError, check_field
from crowdbench.registry import UnknownPlannerError
from crowdbench.render_cli import (
    add_plot_training_parser,
    add_render_parser,
    cmd_plot_training,
    cmd_render,
)
from crowdbench.training.arguments import add_train_arguments, positive_int

USER_ERRORS: tuple[type[BaseException], ...] = (
    ConfigError,
    UnknownPlannerError,
    FileNotFoundError,
    IsADirectoryError,
    NotADirectoryError,
    FileExistsError,
    PermissionError,
)
ALLOW_IMPORT_HELP = (
    "a 'pkg.mod:Class' planner the results name that may be imported (repeatable): a name "
    "read from a file is never imported otherwise"
)


class UsageError(Exception):
    """A command-line usage error (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        """One line, exit 2 (argparse prints the whole usage otherwise)."""
        raise UsageError(f"{self.prog}: {message} (see --help)")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="crowdbench", description="Benchmark robot navigation in crowds.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    run = sub.add_parser("run", help="run a suite for one or more planners")
    run.add_argument("suite", help="suite YAML file, or a shipped suite's name (low_density)")
    run.add_argument(
        "--planner",
        action="append",
        metavar="NAME",
        help="planner under test (repeatable): a registered name, 'pkg.mod:Class', or "
        "NAME:key=value,key=value for parameters; default: the suite's 'planners' list",
    )
    run.add_argument(
        "--seeds", type=_protocol("seeds"), help="number of seeds S (default: the suite's)"
    )
    run.add_argument(
        "--episodes", type=_protocol("episodes"), help="episodes per seed E (default: the suite's)"
    )
    run.add_argument(
        "--first-seed", type=_protocol("first_seed"), help="first seed (default: the suite's)"
    )
    run.add_argument(
        "--workers", type=_workers, help="worker processes, up to 256 (default: every core)"
    )
    run.add_argument("--out", required=True, help="output folder (a rerun resumes it)")
    run.add_argument(
        "--planner-timeout",
        type=_timeout,
        default=30.0,
        metavar="S",
        help="limit on one planner call in seconds, up to 86400; a call past it is a "
        "planner_error; 0: no limit (30)",
    )
    run.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help="where episodes run: a process pool here, or a Ray cluster (local)",
    )
    run.add_argument(
        "--address",
        metavar="HOST:PORT",
        help="Ray cluster for --backend ray (default: RAY_ADDRESS, the cluster `ray start` "
        "runs on this machine, or a new local one)",
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")

    lb = sub.add_parser("leaderboard", help="rank planners from results files")
    lb.add_argument("results", nargs="+", help="results.jsonl files or folders holding them")
    lb.add_argument("--out", required=True, help="folder for leaderboard.md/.csv/.html/.json")
    lb.add_argument(
        "--allow-mixed",
        action="store_true",
        help="accept results from different code versions or scenario definitions",
    )
    lb.add_argument("--quiet", action="store_true", help="do not print the markdown table")

    pl = sub.add_parser("planners", help="list registered planners and their parameters")
    pl.add_argument("--json", action="store_true", help="machine-readable output")

    sc = sub.add_parser("scenarios", help="list shipped suites, or validate suite files")
    sc.add_argument("action", nargs="?", default="list", choices=["list", "validate"])
    sc.add_argument("files", nargs="*", help="suite files to validate")

    ve = sub.add_parser("verify", help="replay a sample of a results file and compare exactly")
    ve.add_argument("results", help="a results.jsonl file or the folder holding it")
    ve.add_argument("--sample", type=positive_int, default=20, help="episodes to replay (20)")
    ve.add_argument("--seed", type=_non_negative, default=0, help="seed of the sampling (0)")
    ve.add_argument("--allow-import", action="append", default=[], metavar="NAME",
                    help=ALLOW_IMPORT_HELP)  # fmt: skip

    add_train_arguments(sub.add_parser("train", help="train a learned policy with rsl-rl PPO"))

    ex = sub.add_parser("export", help="write a trained policy for use outside Python")
    ex.add_argument("checkpoint", help="policy checkpoint (.pt) written by crowdbench train")
    ex.add_argument("--onnx", action="store_true", required=True, help="write ONNX")
    ex.add_argument("--out", help="output file (default: CHECKPOINT with .onnx)")

    add_render_parser(sub)
    add_plot_training_parser(sub)
    return p


def _protocol(field: str) -> Any:
    """An argparse type: an integer within the bounds the suite file's ``protocol.FIELD`` has."""

    def parse(text: str) -> int:
        from crowdbench.scenario import ProtocolSpec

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


def _workers(text: str) -> int:
    value = positive_int(text)
    if value > 256:  # runner.MAX_WORKERS, not imported here: the parser starts fast
        raise argparse.ArgumentTypeError(f"expected at most 256 workers, got {text}")
    return value


def _timeout(text: str) -> float | None:
    """Seconds in (0, 86400], or 0 for no limit."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text[:40]!r}") from None
    if value == 0:
        return None
    if not (math.isfinite(value) and 0 < value <= 86_400):
        raise argparse.ArgumentTypeError(
            f"expected seconds in (0, 86400], or 0 for no limit, got {text[:40]!r}"
        )
    return value


def _non_negative(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def _cmd_run(args: argparse.Namespace) -> int:
    from crowdbench.runner import parse_planner, run_suite, suite_planners
    from crowdbench.scenario import resolve_scenario

    scenario = resolve_scenario(args.suite)
    try:
        if args.planner:
            planners = [parse_planner(p) for p in args.planner]
        else:
            planners = suite_planners(scenario)
    except ValueError as exc:
        raise UsageError(f"crowdbench run: {exc}") from None
    if not planners:
        raise UsageError(f"crowdbench run: {args.suite} lists no planners: give --planner NAME")
    if len({p.label for p in planners}) != len(planners):
        raise UsageError(f"crowdbench run: a planner is listed twice: {args.planner}")
    if args.address is not None and args.backend != "ray":
        raise UsageError("crowdbench run: --address needs --backend ray")
    path = run_suite(
        scenario,
        planners,
        args.out,
        seeds=args.seeds,
        episodes=args.episodes,
        first_seed=args.first_seed,
        workers=args.workers,
        progress=not args.no_progress,
        planner_timeout=args.planner_timeout,
        backend=args.backend,
        address=args.address,
    )
    print(f"results: {path}")
    return 0


def _cmd_leaderboard(args: argparse.Namespace) -> int:
    from crowdbench import leaderboard
    from crowdbench.outputs import out_folder

    out_folder(args.out)  # before any work: a bad --out is the first thing to hear of

    def warn(msg: str) -> None:
        print(f"crowdbench: warning: {msg}", file=sys.stderr)

    records, manifest = leaderboard.collect(args.results, warn=warn)
    if not records:
        raise UsageError(f"crowdbench leaderboard: no episodes in {', '.join(args.results)}")
    from crowdbench.charts import leaderboard_charts

    boards = leaderboard.build_boards(records, manifest, allow_mixed=args.allow_mixed)
    paths = leaderboard.write(boards, args.out, extra_html=leaderboard_charts(boards))
    if not args.quiet:
        print(leaderboard.to_markdown(boards))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _cmd_planners(args: argparse.Namespace) -> int:
    from crowdbench.registry import available, resolve

    rows: list[dict[str, Any]] = []
    for name, target in available().items():
        try:
            cls = resolve(name)
            rows.append(
                {
                    "name": name,
                    "target": target,
                    "doc": (cls.__doc__ or "").strip().splitlines()[0],
                    "params": cls.describe_params(),
                }
            )
        except UnknownPlannerError as exc:
            rows.append(
                {"name": name, "target": target, "doc": f"(cannot load: {exc})", "params": []}
            )
    if args.json:
        print(json.dumps(rows, indent=1, default=str))
        return 0
    for row in rows:
        print(f"{row['name']}  ({row['target']})\n    {row['doc']}")
        for p in row["params"]:
            unit = f" {p['unit']}" if p["unit"] else ""
            print(f"    {p['name']}: {p['type']} = {p['default']!r}{unit}  - {p['doc']}")
    return 0


def _cmd_scenarios(args: argparse.Namespace) -> int:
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


def _cmd_verify(args: argparse.Namespace) -> int:
    from crowdbench.verify import verify

    checked, problems, code = verify(
        args.results, sample=args.sample, rng_seed=args.seed, allow_import=args.allow_import
    )
    for line in problems:
        print(f"mismatch: {line}")
    status = "reproduced exactly" if not problems else f"{len(problems)} did not reproduce"
    print(f"{checked} episodes replayed with code {code['commit'][:12]}: {status}")
    return 1 if problems else 0


def _cmd_export(args: argparse.Namespace) -> int:
    from crowdbench.training.export import export_onnx

    out = args.out or str(Path(args.checkpoint).with_suffix(".onnx"))
    print(f"wrote {export_onnx(args.checkpoint, out)}")
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    from crowdbench.training.train import run_train_command

    return run_train_command(args)


COMMANDS = {
    "run": _cmd_run,
    "leaderboard": _cmd_leaderboard,
    "planners": _cmd_planners,
    "scenarios": _cmd_scenarios,
    "verify": _cmd_verify,
    "render": cmd_render,
    "plot-training": cmd_plot_training,
    "train": _cmd_train,
    "export": _cmd_export,
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``crowdbench`` command; returns the exit code."""
    from crowdbench.results import ResultsError

    try:
        args = _parser().parse_args(argv)
        return COMMANDS[args.command](args)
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
