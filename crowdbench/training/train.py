"""``train(config, out)``: PPO training of a learned planner's policy from a YAML config.

A config (``training/*.yaml``) names the planner (whose
:class:`crowdbench.training.learner.Learner` gives the model), the scenario, the model size,
reward overrides, the PPO hyperparameters (docs/definitions.md §6's by default) and the
budget; every key is declared in :class:`TrainConfig` / :class:`PPOConfig`, and an unknown key
is an error naming the file.

A run folder ``OUT`` holds:

* ``config.yaml``: the run's config: the one it started with, with what a resumed session
  may change (``total_steps`` from ``--steps``, the threads: ``OPERATIONAL_KEYS``) as the last
  session set it;
* ``checkpoints/last.pt``: the training state, rewritten atomically every
  ``checkpoint_minutes`` of wall time and at the end (a killed run loses at most that much);
  ``train(..., resume=True)`` continues from it, on fresh episodes;
* ``checkpoints/step_<steps>.pt``: the same state kept every ``snapshot_steps`` steps, when
  that is set;
* ``progress.jsonl``: one JSON line per PPO iteration (steps, wall time, mean return,
  success / collision / timeout rates of the episodes finished in the iteration, reward terms,
  losses, action std (m/s), the learning rate the update ended at, and ``actor_held: true``
  for an update of a critic warm-up, ``critic_warmup_steps``), read by
  :func:`crowdbench.training.curves.plot_training`;
* ``tb/``: rsl-rl's TensorBoard logs;
* at the end, ``NAME.pt`` (the policy as a state dict, loadable with
  ``torch.load(weights_only=True)``), ``NAME.json`` (steps, wall time, machine, config, final
  rates) and ``curves.png``; ``train(..., export_from=STATE)`` writes them for an earlier
  state of the run instead (a snapshot), saying so.

Training episodes are ``(env_seed, k)`` with ``env_seed`` away from the evaluation seeds
(``protocol.first_seed`` .. ``+ seeds``, 0-9 for the shipped suites), so that a policy is never
scored on scenes it was trained on.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import json
import math
import os
import platform
import signal
import sys
import time
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml

from crowdbench.config import ConfigError, to_dict
from crowdbench.training.config import (
    OPERATIONAL_KEYS,
    TrainConfig,
    learning_rate_at,
    load_config,
    resume_mismatch,
    rsl_config,
    training_scenario,
)
from crowdbench.training.config import PPOConfig as PPOConfig
from crowdbench.training.learner import Learner, learner_of
from crowdbench.training.parallel import (
    SOLO,
    Group,
    ParallelError,
    check_split,
    gather,
    ranks,
    seed_rank,
    share,
    worker,
)
from crowdbench.training.rsl import CrowdRunner, read_checkpoint
from crowdbench.training.vec_env import OUTCOMES, CrowdVecEnv, EpisodeStats

CHECKPOINT = Path("checkpoints") / "last.pt"
PROGRESS = "progress.jsonl"
AMENDED = "amended.jsonl"  # rate changes added to the config mid-run (amend_schedule)
FINAL_WINDOW = 1000  # episodes over which the final training rates are reported


def make_runner(
    cfg: TrainConfig, log_dir: str | Path | None, device: str = "cpu", group: Group = SOLO
) -> tuple[CrowdRunner, CrowdVecEnv]:
    """Seed torch, build the env and the rsl-rl runner of ``cfg`` (of ``group``'s worlds)."""
    if cfg.torch_threads:
        torch.set_num_threads(cfg.torch_threads)
    torch.manual_seed(cfg.seed)
    learner: Learner = learner_of(cfg.planner)
    check_split(cfg.num_envs, group.size, cfg.ppo.num_mini_batches)
    first, count = group.worlds(cfg.num_envs)
    env = CrowdVecEnv(
        training_scenario(cfg),
        count,
        seed=cfg.env_seed,
        device=device,
        inputs=learner.inputs,
        first_world=first,
        total_worlds=cfg.num_envs,
    )
    runner = CrowdRunner(
        env,
        rsl_config(cfg),
        log_dir=None if log_dir is None else str(log_dir),
        device=device,
        print_every=cfg.print_every if group.lead else 0,
        group=group,
    )
    seed_rank(cfg.seed, group, 0)
    return runner, env


class ProgressLog:
    """``progress.jsonl``: one line per iteration, appended and flushed (see the module doc)."""

    def __init__(self, path: Path, iterations_done: int) -> None:
        """Open ``path``, dropping lines of iterations after the checkpoint being resumed."""
        self.path = path
        self.recent: deque[EpisodeStats] = deque(maxlen=FINAL_WINDOW)
        kept = []
        if path.exists():
            for line in path.read_text().splitlines():
                try:
                    row = json.loads(line)
                except ValueError:
                    continue  # a torn last line of a killed run
                if row.get("iteration", math.inf) < iterations_done:
                    kept.append(line)
        path.write_text("".join(line + "\n" for line in kept))

    def write(
        self,
        runner: CrowdRunner,
        stats: dict[str, Any],
        episodes: list[EpisodeStats],
        terms: dict[str, float],
        worlds: int,
    ) -> None:
        """Append the row of the iteration just finished.

        ``episodes``: those finished in it; ``terms``: the reward terms' means per robot-step;
        ``worlds``: the run's worlds (of every process).
        """
        self.recent.extend(episodes)
        n = len(episodes)
        row: dict[str, Any] = {
            "iteration": stats["iteration"],
            "env_steps": runner.env_steps,
            "wall_time": round(runner.wall_time, 3),
            "episodes": n,
            "return": float(np.mean([e.ret for e in episodes])) if n else None,
            "episode_length": float(np.mean([e.length for e in episodes])) if n else None,
        }
        for outcome in OUTCOMES:
            row[f"{outcome}_rate"] = sum(e.outcome == outcome for e in episodes) / n if n else None
        row.update({f"reward/{k}": v for k, v in terms.items()})
        row.update({f"loss/{k}": float(v) for k, v in stats["loss"].items()})
        row["action_std"] = stats["action_std"]
        row["learning_rate"] = float(runner.alg.optimizer.param_groups[0]["lr"])
        if getattr(runner.alg, "actor_frozen", False):  # a critic warm-up's update
            row["actor_held"] = True
        row["fps"] = round(
            worlds
            * runner.cfg["num_steps_per_env"]
            / max(stats["collect_time"] + stats["learn_time"], 1e-9),
            1,
        )
        with self.path.open("a") as fh:
            fh.write(json.dumps(row) + "\n")
            fh.flush()

    def final_rates(self) -> dict[str, Any]:
        """Outcome rates over the last :data:`FINAL_WINDOW` training episodes."""
        n = len(self.recent)
        rates: dict[str, Any] = {"episodes": n}
        for outcome in OUTCOMES:
            rates[f"{outcome}_rate"] = (
                sum(e.outcome == outcome for e in self.recent) / n if n else None
            )
        return rates


def machine() -> dict[str, Any]:
    """Where a run trained: platform, CPU, core count, torch version and threads."""
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        "device": "cpu",
    }


def train(
    config_path: str | Path,
    out_dir: str | Path,
    resume: bool = True,
    total_steps: int | None = None,
    export_from: str | Path | None = None,
    processes: int | None = None,
) -> Path:
    """Train the policy of ``config_path`` in ``out_dir`` and export it; returns ``NAME.pt``.

    Args:
        config_path: training config YAML (see :class:`TrainConfig`).
        out_dir: run folder (see the module docstring); created if missing.
        resume: continue from ``OUT/checkpoints/last.pt`` when it exists.
        total_steps: environment steps of the whole run (overrides the config's).
        processes: training processes (overrides the config's ``processes``; see
            :mod:`crowdbench.training.parallel`).
        export_from: train nothing: export the policy of this training state of the run
            (a snapshot ``OUT/checkpoints/step_<steps>.pt``, or ``last.pt``; its path, or
            its name alone) instead; its
            steps, and the training rates of the episodes just before it, go in ``NAME.json``,
            and ``curves.png`` marks where it was taken.

    A SIGINT or SIGTERM stops the run after the current iteration, writes the checkpoint and
    exits with status ``128 + signal``; running the same command again resumes it.
    """
    cfg = load_config(config_path)
    if total_steps is not None:
        cfg = dataclasses.replace(cfg, total_steps=int(total_steps))
    if processes is not None:
        cfg = dataclasses.replace(cfg, processes=int(processes))
    try:  # before any process starts
        check_split(cfg.num_envs, cfg.processes, cfg.ppo.num_mini_batches)
    except ConfigError as exc:
        given = "--processes" if processes is not None else f"{config_path}"
        raise ConfigError(f"{given}: {exc}") from None
    out = Path(out_dir)
    if export_from is not None:
        return _export_state(cfg, out, Path(export_from))
    out.mkdir(parents=True, exist_ok=True)
    ckpt = out / CHECKPOINT
    if resume and ckpt.exists() and (out / "config.yaml").is_file():
        saved = yaml.safe_load((out / "config.yaml").read_text()) or {}
        state = read_checkpoint(ckpt)
        trained = int(state.get("env_steps", 0)) + init_steps(out)
        differ = resume_mismatch(saved, cfg, trained)
        if differ:
            raise ConfigError(
                f"{out} holds a run of another config (it differs in {', '.join(differ)}): "
                "give a new --out, or --no-resume to start this folder afresh"
            )
        before = (saved.get("ppo") or {}).get("learning_rate_steps") or {}
        if before != cfg.ppo.learning_rate_steps:  # a later rate change: the past stays as it was
            amend_schedule(out, saved, cfg, trained)
        elif saved != to_dict(cfg):  # --steps or threads changed: the file says them as now
            (out / "config.yaml").write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))
        exported = finished_export(out, cfg, state)
        if exported is not None:  # building the envs and the runner alone takes seconds
            print(
                f"{out}: finished at {int(state.get('env_steps', 0)):,} steps (iteration"
                f" {state['iter']}), exported as {exported.name}: nothing to train"
            )
            return exported
    if not (resume and ckpt.exists()):
        (out / "config.yaml").write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))
    stop_signal: list[int] = []
    if cfg.processes == 1:
        runner, env, log = _session(cfg, out, resume, SOLO, stop_signal)
    else:
        runner, env, log = _parallel_session(cfg, out, resume, stop_signal)
    if stop_signal:
        print(
            f"stopped at iteration {runner.iterations_done}: run again to resume", file=sys.stderr
        )
        raise SystemExit(128 + stop_signal[0])
    assert log is not None  # rank 0 keeps the log
    return export_run(runner, env, cfg, out, log.final_rates())


def _parallel_session(
    cfg: TrainConfig, out: Path, resume: bool, stop_signal: list[int]
) -> tuple[CrowdRunner, CrowdVecEnv, ProgressLog | None]:
    """:func:`_session` as rank 0 of ``cfg.processes``, the other ranks started and joined."""
    with ranks(_rank_main, cfg.processes, (cfg, str(out), resume)) as group:
        return _session(cfg, out, resume, group, stop_signal)


def _rank_main(rank: int, size: int, store: Path, cfg: TrainConfig, out: str, resume: bool) -> None:
    """Rank ``rank`` of a data-parallel run: :func:`_session`, writing nothing, printing none.

    A Ctrl-C or SIGTERM reaches every process of the terminal or the job: this one ignores it
    and stops when rank 0 says (see :mod:`crowdbench.training.parallel`). A config error is one
    line, as rank 0's.
    """
    try:
        with (
            worker(rank, size, store) as group,
            open(os.devnull, "w") as quiet,
            contextlib.redirect_stdout(quiet),
        ):
            _session(cfg, Path(out), resume, group, [])
    except ConfigError as exc:
        print(f"crowdbench: rank {rank}: error: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


def _session(
    cfg: TrainConfig, out: Path, resume: bool, group: Group, stop_signal: list[int]
) -> tuple[CrowdRunner, CrowdVecEnv, ProgressLog | None]:
    """Train this session of the run in ``out``: its runner, env and progress log (rank 0's).

    Every process of a data-parallel run calls it (``group``); rank 0 alone writes files and
    prints. ``stop_signal`` gets the signal that stops the run: rank 0's handlers, installed
    while it learns, fill it, and the other ranks take it from rank 0.
    """
    lead = group.lead
    ckpt = out / CHECKPOINT
    runner, env = make_runner(cfg, out / "tb" if lead else None, group=group)
    runner.add_git_repo_to_log(__file__)
    if resume and ckpt.exists():
        runner.load(ckpt)
        seed_rank(cfg.seed, group, runner.iterations_done)
        if lead:
            print(f"resumed {ckpt} at iteration {runner.iterations_done}, {runner.env_steps} steps")
    elif cfg.init_from is not None and lead:  # the others take rank 0's weights as learning starts
        warm_start(runner, Path(cfg.init_from), out, cfg.planner, cfg.warm_start_std)
    batch = iteration_steps(cfg)
    iterations = max(1, math.ceil(cfg.total_steps / batch))
    log = ProgressLog(out / PROGRESS, runner.iterations_done) if lead else None
    last_save = time.monotonic()
    snapshots_done = runner.env_steps // cfg.snapshot_steps if cfg.snapshot_steps else 0

    # rank 0's count: it wrote init_from.json (a warm start) just now
    ppo, offset = to_dict(cfg.ppo), share(group, [init_steps(out) if lead else 0])[0]
    fixed = cfg.ppo.schedule == "fixed"
    if fixed:
        set_learning_rate(runner, learning_rate_at(ppo, runner.env_steps + offset))
    elif resume and ckpt.exists():  # rsl-rl's KL schedule goes on from the rate it had reached
        set_learning_rate(runner, float(runner.alg.optimizer.param_groups[0]["lr"]))
    else:  # and starts (a warm start too) from the config's
        set_learning_rate(runner, cfg.ppo.learning_rate)

    def hold_actor(r: CrowdRunner) -> None:
        """Hold the actor in the next update while the run is in its critic warm-up."""
        r.alg.actor_frozen = r.env_steps < cfg.critic_warmup_steps  # type: ignore[attr-defined]

    hold_actor(runner)
    if runner.alg.actor_frozen and lead:  # type: ignore[attr-defined]
        print(f"critic warm-up: the actor is held until {cfg.critic_warmup_steps} steps")

    def on_iteration(r: CrowdRunner, stats: dict[str, Any]) -> bool:
        nonlocal last_save, snapshots_done
        parts = gather(group, (env.pop_episodes(), env.pop_reward_terms()))
        if log is not None and parts is not None:
            episodes = [e for done, _ in parts for e in done]
            log.write(r, stats, episodes, mean_terms([terms for _, terms in parts]), cfg.num_envs)
        hold_actor(r)
        if fixed:  # the next one's; an adaptive schedule sets its own in each update
            set_learning_rate(r, learning_rate_at(ppo, r.env_steps + offset))
        late = time.monotonic() - last_save >= cfg.checkpoint_minutes * 60
        stop, due = share(group, [stop_signal[0] if stop_signal else 0, late])
        if stop and not stop_signal:  # rank 0's signal, in the other ranks
            stop_signal.append(stop)
        if due:
            r.save(ckpt)
            last_save = time.monotonic()
        if cfg.snapshot_steps and r.env_steps // cfg.snapshot_steps > snapshots_done:
            snapshots_done = r.env_steps // cfg.snapshot_steps
            r.save(ckpt.with_name(f"step_{r.env_steps}.pt"))
        # what every rank was told: a signal after it stops the next iteration, in all
        return bool(stop)

    runner.callbacks.append(on_iteration)
    previous = _install_stop_handlers(stop_signal) if lead else {}
    try:
        runner.learn(max(0, iterations - runner.iterations_done))
    finally:
        _restore_handlers(previous)
    runner.save(ckpt)
    return runner, env, log


def mean_terms(parts: list[dict[str, float]]) -> dict[str, float]:
    """The reward terms' means per robot-step over processes that stepped alike (``parts``)."""
    return {k: sum(p[k] for p in parts) / len(parts) for k in parts[0]}


def finished_export(out: Path, cfg: TrainConfig, state: dict[str, Any]) -> Path | None:
    """The run's own export, where ``state`` (its last checkpoint) ends ``cfg``'s run.

    None where the run has iterations left, or where ``NAME.pt`` and its JSON are missing, of
    another state (an ``--export-from`` snapshot, an earlier end) or of another config: then
    training goes on, or the end is exported again.
    """
    iterations = max(1, math.ceil(cfg.total_steps / iteration_steps(cfg)))
    path = out / f"{cfg.name}.pt"
    if int(state["iter"]) < iterations or not path.is_file():
        return None
    try:
        info = json.loads(path.with_suffix(".json").read_text())
    except (OSError, ValueError):
        return None
    same = info.get("iterations") == int(state["iter"]) and "exported_from" not in info
    config = json.loads(json.dumps(to_dict(cfg)))  # as the JSON holds it (string keys)
    # how the run ran (threads, processes, how often it printed) does not make another policy
    learned = {k: v for k, v in config.items() if k not in OPERATIONAL_KEYS}
    recorded = {k: v for k, v in (info.get("config") or {}).items() if k not in OPERATIONAL_KEYS}
    return path if same and recorded == learned else None


def init_steps(out: Path) -> int:
    """Env steps the run's policy had trained before the run began (its warm start's).

    As ``init_from.json`` recorded them when the run began: what its learning-rate schedule
    counts from, on any machine (:func:`warm_start_origin` completes an older record).
    """
    origin = out / "init_from.json"
    return int(json.loads(origin.read_text())["init_steps"]) if origin.is_file() else 0


def warm_start_origin(out: Path) -> dict[str, Any] | None:
    """The warm start of the run in ``out`` (``init_from.json``), or ``None`` if it had none.

    ``init_from``: the training state it started from; ``init_steps``: the env steps that
    policy had trained, its own warm start's included (a chain of warm starts adds up);
    ``init_scenario``: the suite the source run trained on, where its folder says. A record
    written before warm starts recorded the suite counted the source state's own steps alone:
    it is completed here from the source run's folder, for the exported provenance (the run's
    schedule keeps counting as it did, :func:`init_steps`).
    """
    path = out / "init_from.json"
    if not path.is_file():
        return None
    record: dict[str, Any] = json.loads(path.read_text())
    if "init_scenario" not in record:
        done = source_origin(Path(str(record["init_from"])), int(record["init_steps"]))
        record = {**done, **{k: v for k, v in record.items() if k != "init_steps"}}
    return record


def source_origin(source: Path, steps: int) -> dict[str, Any]:
    """What a warm start from training state ``source``, of ``steps`` env steps, records.

    The source run's folder (``RUN/checkpoints/STATE``) gives the suite it trained on (its
    ``config.yaml``) and the steps of its own warm start (its ``init_from.json``), which count
    in the policy's training: a curriculum or a chain of warm starts shows whole.
    """
    run = source.parent.parent
    suite = None
    if (run / "config.yaml").is_file():
        suite = (yaml.safe_load((run / "config.yaml").read_text()) or {}).get("scenario")
    return {
        "init_from": str(source),
        "init_steps": steps + init_steps(run),
        "init_scenario": None if suite is None else str(suite),  # null: not known
    }


def set_learning_rate(runner: CrowdRunner, rate: float) -> None:
    """Set the optimizer's learning rate (a resumed optimizer brings back its saved one)."""
    runner.alg.learning_rate = rate
    for group in runner.alg.optimizer.param_groups:
        group["lr"] = rate


def amend_schedule(out: Path, saved: dict[str, Any], cfg: TrainConfig, trained: int) -> None:
    """Record a rate change added mid-run, after ``trained`` steps of the policy's training.

    ``config.yaml`` becomes ``cfg``; ``amended.jsonl`` gets when, and the schedule before.
    """
    entry = {
        "steps": trained,
        "learning_rate_steps": to_dict(cfg.ppo)["learning_rate_steps"],
        "before": (saved.get("ppo") or {}).get("learning_rate_steps", {}),
    }
    with open(out / AMENDED, "a") as f:
        f.write(json.dumps(entry) + "\n")
    (out / "config.yaml").write_text(yaml.safe_dump(to_dict(cfg), sort_keys=False))
    print(f"{out}: from {trained} steps on, learning rates {entry['learning_rate_steps']}")


def iteration_steps(cfg: TrainConfig) -> int:
    """Environment steps of one PPO iteration: every env's rollout of ``num_steps_per_env``."""
    return cfg.num_envs * cfg.ppo.num_steps_per_env


def _export_state(cfg: TrainConfig, out: Path, state: Path) -> Path:
    """Export the policy of training state ``state`` of the run in ``out`` (see :func:`train`)."""
    from crowdbench.training.curves import read_progress

    # a path, or a state's name in the run: step_<steps>.pt, last.pt (in OUT/checkpoints)
    found = next((p for p in (state, out / "checkpoints" / state) if p.is_file()), None)
    if found is None:
        raise ConfigError(
            f"export_from: {state}: no such training state (nor {out / 'checkpoints' / state})"
        )
    state = found
    if not (out / PROGRESS).is_file():
        raise ConfigError(f"export_from: {out / PROGRESS} is missing: is {out} the run folder?")
    runner, env = load_state(cfg, state)
    if runner.env_steps >= cfg.total_steps + iteration_steps(cfg):
        # the JSON's config must be the one that made the state: a run extended by --steps
        raise ConfigError(
            f"export_from: {state} is at {runner.env_steps:,} steps, past the config's "
            f"total_steps of {cfg.total_steps:,}: the run was extended with --steps; give "
            "the same --steps to export it"
        )
    rows = [r for r in read_progress(out) if r["env_steps"] <= runner.env_steps]
    try:
        shown = state.resolve().relative_to(out.resolve())
    except ValueError:
        shown = state
    return export_run(runner, env, cfg, out, rates_before(rows), exported_from=str(shown))


def load_state(cfg: TrainConfig, state: str | Path) -> tuple[CrowdRunner, CrowdVecEnv]:
    """The runner and env of ``cfg`` with training state ``state`` (a checkpoint) loaded."""
    with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl prints the models
        runner, env = make_runner(cfg, None)
    runner.load(state)
    return runner, env


def rates_before(rows: list[dict[str, Any]], window: int = FINAL_WINDOW) -> dict[str, Any]:
    """Outcome rates of the last ``window`` or more episodes of ``progress.jsonl`` ``rows``.

    Whole iterations are taken from the last row back until they hold ``window`` episodes:
    the rates :meth:`ProgressLog.final_rates` gives at the end of a run, for any earlier step.
    """
    counts = dict.fromkeys(OUTCOMES, 0.0)
    n = 0
    for row in reversed(rows):
        if n >= window:
            break
        if not row.get("episodes"):
            continue
        n += row["episodes"]
        for outcome in OUTCOMES:
            counts[outcome] += row[f"{outcome}_rate"] * row["episodes"]
    rates: dict[str, Any] = {"episodes": n}
    for outcome in OUTCOMES:
        rates[f"{outcome}_rate"] = counts[outcome] / n if n else None
    return rates


def warm_start(
    runner: CrowdRunner, source: Path, out: Path, planner: str, std: float | None = None
) -> None:
    """Copy the weights of ``source`` into ``runner``: a training state, or a shipped policy.

    A training checkpoint gives the actor and the critic. A policy checkpoint of ``planner``
    (its learner's ``load_policy``; a shipped ``NAME.pt``, say) gives the actor alone: the
    critic keeps its fresh weights and learns the values from the first update on. The
    optimizer, counters and episodes start afresh; where the weights came from, after how many
    steps and on which suite is written to ``OUT/init_from.json`` and into the exported
    metadata. ``std`` (m/s), where given, then replaces the action std the source had
    (``warm_start_std``).
    """
    if not source.is_file():
        raise ConfigError(f"init_from: {source}: no such training checkpoint or policy file")
    try:
        state = read_checkpoint(source)
    except ConfigError as exc:
        load = learner_of(planner).load_policy
        if load is None or not _is_policy_file(source):
            raise ConfigError(f"init_from: {exc}") from None
        try:
            policy, meta = load(source)
            runner.alg.actor.from_policy(policy)
        except ConfigError as bad:
            raise ConfigError(f"init_from: {bad}") from None
        except (AttributeError, ValueError, KeyError) as bad:
            raise _misfit(source, bad) from None
        origin, what = policy_origin(source, meta), "the actor (a policy) "
    else:
        try:
            runner.alg.load(state, {"actor": True, "critic": True}, True)
        except (RuntimeError, KeyError, ValueError, TypeError) as bad:
            raise _misfit(source, bad) from None
        origin, what = source_origin(source, int(state.get("env_steps", 0))), ""
    if std is not None:
        was = set_action_std(runner, std)
        print(f"action std {was} -> {std:g} m/s (warm_start_std)")
    runner.alg.actor.reset()
    runner.alg.critic.reset()
    (out / "init_from.json").write_text(json.dumps(origin) + "\n")
    print(f"initialised {what}from {source} ({origin['init_steps']} steps)")


def set_action_std(runner: CrowdRunner, std: float) -> str:
    """Set the actor's Gaussian std to ``std`` m/s in every dimension; the std it had, printed.

    The std stays a learned parameter (rsl-rl's ``std_param``, or ``log_std_param`` for a
    log-space std).
    """
    dist = runner.alg.actor.distribution
    with torch.no_grad():
        if hasattr(dist, "log_std_param"):
            was = dist.log_std_param.exp().tolist()
            dist.log_std_param.fill_(math.log(std))
        else:
            was = dist.std_param.tolist()
            dist.std_param.fill_(std)
    return "[" + ", ".join(f"{v:.3f}" for v in was) + "]"


def _misfit(source: Path, exc: Exception) -> ConfigError:
    """The one-line error of weights in ``source`` that do not fit the run's model."""
    return ConfigError(f"init_from: {source}: does not fit this run's model: {exc}")


def _is_policy_file(path: Path) -> bool:
    """Whether ``path`` holds a planner's policy checkpoint (a dict with a ``state_dict``)."""
    try:
        blob = torch.load(path, weights_only=True, map_location="cpu")
    except Exception:  # noqa: BLE001 - unreadable: not a policy file either
        return False
    return isinstance(blob, dict) and "state_dict" in blob and "actor_state_dict" not in blob


def policy_origin(source: Path, meta: dict[str, Any]) -> dict[str, Any]:
    """What a warm start from an exported policy records (``meta``: its checkpoint's record)."""
    suite = meta.get("training_scenario")
    return {
        "init_from": str(source),
        # the policy's own steps and those of its warm start: its whole training
        "init_steps": int(meta.get("steps", 0)) + int(meta.get("init_steps", 0)),
        "init_scenario": None if suite is None else str(suite),
        "init_critic": "fresh",  # a shipped policy holds no critic
    }


def export_run(
    runner: CrowdRunner,
    env: CrowdVecEnv,
    cfg: TrainConfig,
    out: Path,
    rates: dict[str, Any],
    exported_from: str | None = None,
) -> Path:
    """Write ``NAME.pt`` (policy state dict), ``NAME.json`` (provenance) and ``curves.png``.

    ``rates`` are the training outcome rates reported as final; ``exported_from`` names the
    training state exported when it is not the end of the run.
    """
    from crowdbench.provenance import code_version
    from crowdbench.training.curves import plot_training

    scenario = env.scenario
    meta = {
        "name": cfg.name,
        "planner": cfg.planner,
        "training_scenario": scenario.name,
        "scenario_hash": scenario.digest(),
        "steps": runner.env_steps,
        "iterations": runner.iterations_done,
        "wall_time": round(runner.wall_time, 1),
    }
    origin = warm_start_origin(out)
    if origin is not None:  # a warm start: say from what, after how many steps, on which suite
        meta.update(origin)
    if (out / AMENDED).exists():  # rate changes added mid-run: when
        meta["amended"] = [json.loads(line) for line in (out / AMENDED).read_text().splitlines()]
    if exported_from is not None:
        meta["exported_from"] = exported_from
    actor = runner.alg.get_policy()
    save_policy = learner_of(cfg.planner).save_policy
    path = save_policy(actor.to_policy(), out / f"{cfg.name}.pt", meta)  # type: ignore[operator]
    info = {
        **meta,
        "model": to_dict(actor.cfg),
        "machine": machine(),
        "config": to_dict(cfg),
        "reward": to_dict(scenario.reward),
        "final_training_rates": rates,
        "code": code_version(),
    }
    path.with_suffix(".json").write_text(json.dumps(info, indent=1) + "\n")
    mark = runner.env_steps if exported_from is not None else None
    plot_training(out, out / "curves.png", mark_steps=mark)
    return path


def _install_stop_handlers(flag: list[int]) -> dict[int, Any]:
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}

    def handler(signum: int, frame: Any) -> None:
        flag.append(signum)

    previous: dict[int, Any] = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        previous[sig] = signal.signal(sig, handler)
    return previous


def _restore_handlers(previous: dict[int, Any]) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def run_train_command(args: argparse.Namespace) -> int:
    """``crowdbench train`` with parsed arguments (see :mod:`crowdbench.training.arguments`)."""
    out = args.out or str(Path("runs") / "train" / Path(args.config).stem)
    try:
        path = train(
            args.config,
            out,
            resume=not args.no_resume,
            total_steps=args.steps,
            export_from=args.export_from,
            processes=args.processes,
        )
    except ParallelError as exc:  # a worker's own traceback is above; rank 0's adds nothing
        print(f"crowdbench: error: {exc}", file=sys.stderr)
        return 1
    print(f"checkpoint: {path}")
    return 0


def main_train(argv: Sequence[str] | None = None) -> int:
    """``crowdbench train CONFIG.yaml [--out DIR] [--steps N] [--processes P] [--no-resume]``."""
    from crowdbench.training.arguments import add_train_arguments

    parser = argparse.ArgumentParser(prog="crowdbench train", description=train.__doc__)
    add_train_arguments(parser)
    return run_train_command(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main_train())
