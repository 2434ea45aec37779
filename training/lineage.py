"""The chain of training runs behind each shipped policy: show it, check it, train it again.

A shipped policy was not made by one ``crowdbench train`` command. It came from a chain of
runs, each starting from an earlier run's training state or exported policy: a curriculum, a
fork, a last stage. ``training/lineages.yaml`` writes the four chains down as data (its header
gives the format). This script reads that file.

``python training/lineage.py show [NAME ...]`` prints each chain from its first run to the
shipped one. For every run it gives the config, the start, the step handed on and the lineage's
steps at that point, and what retraining costs (every run trained to the largest step anything
takes from it). It also checks the plan:

* every config loads;
* a run with a ``start`` is not a scratch run and the reverse (its config's ``init_from`` must
  agree about that);
* every hand-off step is a state the run keeps: a snapshot, which a run saves at the first PPO
  iteration past each multiple of its ``snapshot_steps``, or the run's end;
* against the shipped ``planners/checkpoints/NAME.json``: the steps the policy was exported at,
  the lineage's total (its ``steps`` + ``init_steps``), and the final run's config, key by key,
  outside the keys that say only how long and how a run runs.

It exits 1 and names every problem it finds.

``python training/lineage.py history [NAME ...]`` prints every version of each shipped policy
that git's history holds, newest first: the commit that shipped it, its run and snapshot (from
the JSON of that commit), its lineage's env steps and the commit that replaced it. The sections
of ``planners/checkpoints/README.md`` are a journal, and "the shipped policy" in one of them is
the version shipped when it was written: ``git show COMMIT:planners/checkpoints/NAME.pt`` gives
it back.

``python training/lineage.py run NAME [NAME ...] --out runs/lineage`` trains the chains again,
one run after another, each in ``OUT/<run>/``, from a config written to ``OUT/configs/<run>.yaml``:
the run's config with ``init_from`` pointing at its start in ``OUT``. A policy hand-off is
exported to ``OUT/handoffs/<run>_<steps>.pt``, and the shipped policy's file, its JSON and its
curves end up in ``OUT/NAME.pt``, ``NAME.json`` and ``NAME_curves.png``. Everything is
resumable. A stopped run (Ctrl-C, or a session's end) goes on from its last checkpoint when
the same command is run again. A finished run, or a hand-off already exported, is not done
twice, so chains that share runs train them once. A run folder is locked while it trains: a
second process that comes to a run another one is training stops with an error, not waiting.

What it reproduces is the recipe, not the bits. Torch's float kernels differ between
processors, and the shipped runs were stopped and resumed across sessions: a resumed run starts
fresh episodes, where an unbroken one goes on with its own. So the same chain on another
machine gives another draw of the same training. Set beside the shipped policy with
``training/evaluate_snapshots.py`` and ``training/compare.py``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import fcntl
import json
import shutil
import subprocess
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import yaml

from crowdbench.config import ConfigError, load_yaml, read_yaml, to_dict

HERE = Path(__file__).resolve().parent
LINEAGES = HERE / "lineages.yaml"
CHECKPOINTS = HERE.parent / "planners" / "checkpoints"
TAKES = ("state", "policy")
# the config key a chain replaces (`start`): not compared with a shipped JSON's config
IGNORED_KEYS = frozenset({"init_from"})


@dataclasses.dataclass(frozen=True)
class Start:
    """Where a run begins: run ``run``'s training state or exported policy at ``steps``."""

    run: str
    steps: int
    take: str = "state"


@dataclasses.dataclass(frozen=True)
class Run:
    """One training run of a chain: its config (a path) and its start (``None``: scratch)."""

    name: str
    config: Path
    start: Start | None


@dataclasses.dataclass(frozen=True)
class Plan:
    """The runs and shipped policies of a lineages file (:func:`load_plan`)."""

    path: Path
    runs: dict[str, Run]
    shipped: dict[str, Start]

    def chain(self, name: str) -> list[tuple[Run, Start]]:
        """The runs behind shipped policy ``name``, first run first, each with its hand-off.

        Each pair is a run and what the chain takes from it (the next run's start, or the
        shipped export for the last one).
        """
        if name not in self.shipped:
            known = ", ".join(sorted(self.shipped))
            raise ConfigError(f"{self.path}: no shipped policy {name!r} (known: {known})")
        out = []
        take = self.shipped[name]
        while True:
            run = self.runs[take.run]
            out.append((run, take))
            if run.start is None:
                return out[::-1]
            take = run.start

    def handoffs(self, run: str) -> set[tuple[int, str]]:
        """Every ``(steps, take)`` that a run or a shipped policy of the file takes from ``run``."""
        starts = [r.start for r in self.runs.values() if r.start and r.start.run == run]
        taken = {(s.steps, s.take) for s in starts}
        return taken | {(s.steps, "policy") for s in self.shipped.values() if s.run == run}

    def length(self, run: str) -> int:
        """The env steps ``run`` is trained to: the largest step anything takes from it."""
        return max(steps for steps, _ in self.handoffs(run))

    def lineage_steps(self, name: str) -> int:
        """Env steps of shipped policy ``name``'s whole training, warm starts counted."""
        return sum(take.steps for _, take in self.chain(name))


def _problem(path: Path, where: str, what: str) -> ConfigError:
    return ConfigError(f"{path}: {where}: {what}")


def _steps(path: Path, where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise _problem(path, where, f"expected a positive number of env steps, got {value!r}")
    return value


def _mapping(path: Path, where: str, value: Any, keys: set[str], needed: set[str]) -> dict:
    if not isinstance(value, dict):
        raise _problem(path, where, f"expected a mapping, got {type(value).__name__}")
    unknown = sorted(set(value) - keys)
    if unknown:
        raise _problem(
            path, f"{where}.{unknown[0]}", f"unknown key (known: {', '.join(sorted(keys))})"
        )
    missing = sorted(needed - set(value))
    if missing:
        raise _problem(path, where, f"missing {missing[0]!r}")
    return value


def load_plan(path: str | Path = LINEAGES) -> Plan:
    """Read and check the structure of a lineages file (see ``training/lineages.yaml``).

    Config paths are relative to the file. Raises :class:`ConfigError` (one line, naming the
    file and the key) for an unknown key, a start or shipped entry naming no run, a ``take``
    other than ``state`` or ``policy``, or a cycle of starts.
    """
    path = Path(path)
    top = {"runs", "shipped"}
    data = _mapping(path, "<top>", read_yaml(path, "lineages file"), top, top)
    runs_data = _mapping(path, "runs", data["runs"], set(data["runs"] or {}), set())
    runs: dict[str, Run] = {}
    for name, entry in runs_data.items():
        where = f"runs.{name}"
        entry = _mapping(path, where, entry, {"config", "start"}, {"config"})
        start = None
        if entry.get("start") is not None:
            s = _mapping(
                path, f"{where}.start", entry["start"], {"run", "steps", "take"}, {"run", "steps"}
            )
            take = s.get("take", "state")
            if take not in TAKES:
                raise _problem(
                    path, f"{where}.start.take", f"expected state or policy, got {take!r}"
                )
            start = Start(str(s["run"]), _steps(path, f"{where}.start.steps", s["steps"]), take)
        runs[str(name)] = Run(str(name), path.parent / str(entry["config"]), start)
    shipped_data = _mapping(path, "shipped", data["shipped"], set(data["shipped"] or {}), set())
    shipped = {}
    for name, entry in shipped_data.items():
        entry = _mapping(path, f"shipped.{name}", entry, {"run", "steps"}, {"run", "steps"})
        steps = _steps(path, f"shipped.{name}.steps", entry["steps"])
        shipped[str(name)] = Start(str(entry["run"]), steps, "policy")
    for where, start in [(f"runs.{r.name}.start", r.start) for r in runs.values()] + [
        (f"shipped.{n}", s) for n, s in shipped.items()
    ]:
        if start is not None and start.run not in runs:
            raise _problem(path, f"{where}.run", f"no run {start.run!r} in runs")
    for run in runs.values():
        seen = [run.name]
        while (start := runs[seen[-1]].start) is not None:
            if start.run in seen:
                raise _problem(
                    path,
                    f"runs.{run.name}",
                    "a cycle of starts: " + " <- ".join(seen + [start.run]),
                )
            seen.append(start.run)
    return Plan(path, runs, shipped)


def iteration_steps(cfg: Any) -> int:
    """Env steps of one PPO iteration of a training config."""
    return int(cfg.num_envs * cfg.ppo.num_steps_per_env)


def kept(cfg: Any, steps: int, length: int) -> bool:
    """Whether a run of ``cfg`` trained to ``length`` steps keeps its state at ``steps``.

    It does at its end and at each snapshot: the first iteration whose steps pass a multiple
    of ``snapshot_steps`` (``crowdbench.training.train``).
    """
    batch = iteration_steps(cfg)
    if steps % batch or steps > length:
        return False
    snap = cfg.snapshot_steps
    return steps == length or bool(snap) and steps // snap > (steps - batch) // snap


def check(plan: Plan, checkpoints: Path | None = CHECKPOINTS) -> list[str]:
    """Every problem of ``plan`` (see the module docstring); ``[]`` when there is none.

    ``checkpoints``: the folder of the shipped policies' JSONs to check the chains against
    (``None``: not checked).
    """
    from crowdbench.training.config import OPERATIONAL_KEYS, load_config

    problems = []
    configs = {}
    for run in plan.runs.values():
        try:
            configs[run.name] = load_config(run.config)
        except ConfigError as exc:
            problems.append(f"run {run.name}: {exc}")
    for run in plan.runs.values():
        cfg = configs.get(run.name)
        if cfg is None:
            continue
        if run.start is None and cfg.init_from is not None:
            problems.append(f"run {run.name}: no start, but its config starts from {cfg.init_from}")
        if run.start is not None and cfg.init_from is None:
            problems.append(f"run {run.name}: a start, but its config trains from scratch")
        if not plan.handoffs(run.name):
            problems.append(f"run {run.name}: nothing starts from it and nothing ships from it")
            continue
        length = plan.length(run.name)
        batch = iteration_steps(cfg)
        for steps, take in sorted(plan.handoffs(run.name)):
            if steps % batch:
                problems.append(
                    f"run {run.name}: hands on ({take}) at {steps:,} steps, not a whole number "
                    f"of its PPO iterations ({batch} env steps each)"
                )
            elif not kept(cfg, steps, length):
                problems.append(
                    f"run {run.name}: nothing kept at {steps:,} steps to hand on ({take}): "
                    f"not its end ({length:,}) nor a snapshot (snapshot_steps "
                    f"{cfg.snapshot_steps})"
                )
    if checkpoints is None:
        return problems
    ignored = OPERATIONAL_KEYS | IGNORED_KEYS
    for name in sorted(plan.shipped):
        record = checkpoints / f"{name}.json"
        if not record.is_file():
            problems.append(f"shipped {name}: no {record}")
            continue
        info = json.loads(record.read_text())
        shipped = plan.shipped[name]
        if int(info["steps"]) != shipped.steps:
            problems.append(
                f"shipped {name}: exported at {info['steps']:,} steps, not {shipped.steps:,}"
            )
        total = int(info["steps"]) + int(info.get("init_steps") or 0)
        if total != plan.lineage_steps(name):
            problems.append(
                f"shipped {name}: {record.name} says {total:,} env steps in all, the chain "
                f"{plan.lineage_steps(name):,}"
            )
        cfg = configs.get(shipped.run)
        if cfg is not None:
            differ = config_differences(cfg, info.get("config") or {}, ignored)
            if differ:
                problems.append(
                    f"shipped {name}: run {shipped.run}'s config differs from {record.name}'s in "
                    + ", ".join(differ)
                )
    return problems


def config_differences(cfg: Any, recorded: dict[str, Any], ignored: frozenset[str]) -> list[str]:
    """The keys outside ``ignored`` where config ``cfg`` differs from a recorded one (a JSON's).

    Both are compared as JSON holds them (mapping keys as strings). A key the record lacks,
    one added to the code after the run, is no difference where ``cfg`` holds its default.
    """
    from crowdbench.training.config import TrainConfig

    now = json.loads(json.dumps(to_dict(cfg)))
    defaults = {}
    for field in dataclasses.fields(TrainConfig):
        if field.default is not dataclasses.MISSING:
            defaults[field.name] = field.default
        elif field.default_factory is not dataclasses.MISSING:
            defaults[field.name] = field.default_factory()
    defaults = json.loads(json.dumps(to_dict(dataclasses.replace(cfg, **defaults))))
    differ = []
    for key in sorted((set(now) | set(recorded)) - ignored):
        if key not in recorded and now.get(key) == defaults.get(key):
            continue
        if now.get(key) != recorded.get(key):
            differ.append(key)
    return differ


def show(plan: Plan, names: Sequence[str]) -> str:
    """The chains of shipped policies ``names`` as text, and what training them again costs."""
    lines = []
    trained: dict[str, int] = {}
    for name in names:
        chain = plan.chain(name)
        lines.append(f"{name}: {plan.lineage_steps(name):,} env steps in {len(chain)} runs")
        rows = [("", "run", "config", "starts from", "hands on", "lineage steps")]
        total = 0
        for k, (run, take) in enumerate(chain, 1):
            total += take.steps
            start = "scratch"
            if run.start is not None:
                start = f"{run.start.run} @ {run.start.steps:,} ({run.start.take})"
            handed = "ships" if k == len(chain) else take.take
            rows.append(
                (
                    f"{k}.",
                    run.name,
                    _shown(run.config),
                    start,
                    f"{handed} @ {take.steps:,}",
                    f"{total:,}",
                )
            )
            trained[run.name] = plan.length(run.name)
        widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
        for row in rows:
            cells = [cell.ljust(width) for cell, width in zip(row, widths, strict=True)]
            cells[-1] = row[-1].rjust(widths[-1])
            lines.append("  " + "  ".join(cells).rstrip())
    lines.append(
        f"to train again: {sum(trained.values()):,} env steps in {len(trained)} runs "
        "(each to the largest step anything takes from it; shared runs once)"
    )
    return "\n".join(lines)


def _git(cwd: Path, *args: str) -> str:
    """``git args`` in ``cwd``'s repository, its output; a ConfigError where git cannot."""
    try:
        done = subprocess.run(
            ["git", *args], cwd=cwd, capture_output=True, text=True, check=True, timeout=60
        )
    except (OSError, subprocess.SubprocessError) as exc:
        detail = getattr(exc, "stderr", "") or str(exc)
        raise ConfigError(f"history needs a git checkout: git {args[0]}: {detail.strip()}") from exc
    return done.stdout


def history(checkpoints: Path, names: Sequence[str]) -> str:
    """Every version of each shipped policy in git's history, newest first, as a markdown table.

    A version is a commit that changed ``NAME.pt``; its row gives the run its JSON (at that
    commit) names, the snapshot it was exported from, the lineage's env steps (``steps`` +
    ``init_steps``) and the commit that replaced it. ``git show COMMIT:PATH`` gives the file: what
    a section of ``planners/checkpoints/README.md`` written while it shipped calls "the shipped"
    policy.
    """
    top = Path(_git(checkpoints, "rev-parse", "--show-toplevel").strip())
    folder = checkpoints.resolve().relative_to(top.resolve()).as_posix()
    rows = ["| policy | shipped at | date | run | snapshot | lineage env steps | replaced at |"]
    rows.append("|---|---|---|---|---|---:|---|")
    for name in names:
        log = _git(top, "log", "--format=%H %ad", "--date=short", "--", f"{folder}/{name}.pt")
        versions = [line.split() for line in log.splitlines() if line.strip()]
        if not versions:
            raise ConfigError(f"{folder}/{name}.pt: no version in git's history")
        replaced = "now"
        for commit, date in versions:
            short = commit[:7]  # not git's %h, whose length grows with the repository
            try:
                record = json.loads(_git(top, "show", f"{commit}:{folder}/{name}.json"))
            except (ConfigError, ValueError):
                record = {}  # a version shipped without its JSON
            steps = record.get("steps")
            total = "" if steps is None else f"{steps + (record.get('init_steps') or 0):,}"
            snapshot = record.get("exported_from") or ("the run's end" if steps else "")
            run = f"`{record['name']}`" if record.get("name") else ""
            rows.append(
                f"| `{name}.pt` | `{short}` | {date} | {run} | {snapshot} | {total} | {replaced} |"
            )
            replaced = f"`{short}`"
    return "\n".join(rows)


def _shown(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


@contextlib.contextmanager
def locked(folder: Path) -> Iterator[None]:
    """Hold ``folder``'s lock while a run trains there; another holder is an error."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / ".lineage.lock", "w") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ConfigError(f"{folder}: another process is training this run") from None
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


class Trainer:
    """Trains runs of a :class:`Plan` in ``out`` (see the module docstring)."""

    def __init__(self, plan: Plan, out: Path) -> None:
        self.plan = plan
        self.out = out

    def folder(self, run: str) -> Path:
        """The run folder of ``run``."""
        return self.out / run

    def handoff_policy(self, run: str, steps: int) -> Path:
        """Where the policy ``run`` hands on at ``steps`` is exported."""
        return self.out / "handoffs" / f"{run}_{steps}.pt"

    def state_at(self, run: str, steps: int) -> Path:
        """The training state ``run`` kept at ``steps``: its snapshot, or its end."""
        from crowdbench.training.rsl import read_checkpoint

        folder = self.folder(run) / "checkpoints"
        snapshot = folder / f"step_{steps}.pt"
        if snapshot.is_file():
            return snapshot
        last = folder / "last.pt"
        if last.is_file() and int(read_checkpoint(last).get("env_steps", 0)) == steps:
            return last
        raise ConfigError(f"run {run}: no training state at {steps:,} steps in {folder}")

    def config(self, run: Run) -> Path:
        """``run``'s config with ``init_from`` at its start in ``out``, written for the run."""
        data = load_yaml(run.config.read_text())
        if run.start is None:
            data.pop("init_from", None)
        elif run.start.take == "state":
            data["init_from"] = str(self.state_at(run.start.run, run.start.steps))
        else:
            data["init_from"] = str(self.handoff_policy(run.start.run, run.start.steps))
        path = self.out / "configs" / f"{run.name}.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        head = f"# {run.name}: {run.config}, written by training/lineage.py for {self.out}\n"
        path.write_text(head + yaml.safe_dump(data, sort_keys=False))
        return path

    def trained_steps(self, run: str) -> int:
        """Env steps ``run``'s folder has trained (0: not started)."""
        from crowdbench.training.rsl import read_checkpoint

        last = self.folder(run) / "checkpoints" / "last.pt"
        return int(read_checkpoint(last).get("env_steps", 0)) if last.is_file() else 0

    def train(self, run: Run, label: str) -> None:
        """Train ``run`` to its length (resuming it), unless it is there already."""
        from crowdbench.training.train import train

        length = self.plan.length(run.name)
        done = self.trained_steps(run.name)
        if done >= length:
            print(f"{label} {run.name}: trained ({done:,} steps)", flush=True)
            return
        start = "scratch" if run.start is None else f"{run.start.run} @ {run.start.steps:,}"
        begin = f"resume at {done:,}" if done else f"start from {start}"
        print(f"{label} {run.name}: {begin}, to {length:,} steps", flush=True)
        config = self.config(run)
        with locked(self.folder(run.name)):
            train(config, self.folder(run.name), total_steps=length)

    def export(self, run: Run, steps: int) -> Path:
        """Export ``run``'s policy at ``steps`` to its hand-off file (once); return it."""
        from crowdbench.training.train import train

        target = self.handoff_policy(run.name, steps)
        if target.is_file():
            return target
        state = self.state_at(run.name, steps)
        config = self.config(run)
        with locked(self.folder(run.name)):
            made = train(
                config,
                self.folder(run.name),
                total_steps=self.plan.length(run.name),
                export_from=state,
            )
        target.parent.mkdir(parents=True, exist_ok=True)
        curves = self.folder(run.name) / "curves.png"
        if curves.is_file():
            shutil.copyfile(curves, target.with_name(f"{target.stem}_curves.png"))
        shutil.copyfile(made.with_suffix(".json"), target.with_suffix(".json"))
        shutil.copyfile(made, target)  # last: its presence says the export is whole
        return target

    def ship(self, name: str) -> Path:
        """Train shipped policy ``name``'s chain and write ``OUT/NAME.pt``; return it."""
        chain = self.plan.chain(name)
        exported = None
        for k, (run, take) in enumerate(chain, 1):
            self.train(run, f"[{name} {k}/{len(chain)}]")
            if take.take == "policy":
                exported = self.export(run, take.steps)
        assert exported is not None  # a shipped policy is always a policy hand-off
        target = self.out / f"{name}.pt"
        for suffix in (".json", "_curves.png"):
            source = exported.with_name(exported.stem + suffix)
            if source.is_file():
                shutil.copyfile(source, self.out / f"{name}{suffix}")
        shutil.copyfile(exported, target)
        print(f"{name}: {target}", flush=True)
        return target


def main(argv: Sequence[str] | None = None) -> int:
    """``python training/lineage.py {show,history,run}`` (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lineages", default=str(LINEAGES), help="the lineages file")
    sub = parser.add_subparsers(dest="command", required=True)
    p_show = sub.add_parser("show", help="print and check the chains (default: all)")
    p_show.add_argument("names", nargs="*", help="shipped policies (default: every one)")
    p_show.add_argument(
        "--checkpoints",
        default=str(CHECKPOINTS),
        help="the shipped policies' folder, whose JSONs the chains are checked against",
    )
    p_history = sub.add_parser(
        "history", help="every version of the shipped policies in git, as a markdown table"
    )
    p_history.add_argument("names", nargs="*", help="shipped policies (default: every one)")
    p_history.add_argument(
        "--checkpoints", default=str(CHECKPOINTS), help="the shipped policies' folder"
    )
    p_run = sub.add_parser("run", help="train chains again (resumable)")
    p_run.add_argument("names", nargs="+", help="shipped policies, or 'all'")
    p_run.add_argument("--out", default="runs/lineage", help="folder of the runs")
    args = parser.parse_args(argv)
    try:
        plan = load_plan(args.lineages)
        names = list(args.names) or sorted(plan.shipped)
        if names == ["all"]:
            names = sorted(plan.shipped)
        for name in names:
            plan.chain(name)  # an unknown name: the error says which are known
        if args.command == "history":
            print(history(Path(args.checkpoints), names))
            return 0
        if args.command == "show":
            print(show(plan, names))
            checkpoints = Path(args.checkpoints)
            problems = check(plan, checkpoints if checkpoints.is_dir() else None)
            for problem in problems:
                print(f"problem: {problem}", file=sys.stderr)
            if not checkpoints.is_dir():
                print(f"not checked against shipped JSONs: no folder {checkpoints}")
            print("checks: " + (f"{len(problems)} problem(s)" if problems else "all pass"))
            return 1 if problems else 0
        problems = check(plan, None)
        if problems:
            for problem in problems:
                print(f"problem: {problem}", file=sys.stderr)
            return 1
        trainer = Trainer(plan, Path(args.out))
        for name in names:
            trainer.ship(name)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
