"""Score a training run's snapshots with the deterministic policy, to choose one to export.

Run ``python training/evaluate_snapshots.py CONFIG.yaml --out RUN [--seed 500]
[--episodes 100]``. Every training state of the run (``RUN/checkpoints/step_<steps>.pt``
and ``last.pt``) is exported to a temporary policy file and played on ``--episodes``
episodes of seed ``--seed`` of the run's training suite, by the suite runner (the same path
as a leaderboard run); one line per state: steps, success, collision and timeout rates,
the curvature discontinuity ratio ``M_cdr`` and the composite ``F`` of these episodes.

Each line is also appended to ``RUN/evaluations.jsonl`` (state, steps, seed, the protocol's
seeds (first, last), episodes, rates, ``M_cdr``, ``F``, and what ``F`` is made of: ``M_dr``,
``M_md`` and the five parts ``F_saf`` ... ``F_effic``), which ``training/resume.py keep``
keeps with the run: a run that spans sessions keeps only the snapshots it may still export
(``keep --snapshot``), so the scores of the others are what the choice is made on.
``--skip-scored`` skips the states already in it for the same seed and episode count
(every seed of ``--seeds``). ``--state NAME`` (repeatable) scores only the named states:
the finalists of a 100-episode pass, played again on more episodes (``--episodes 500``) to
choose among them with less noise. ``--policy FILE`` (repeatable) scores an exported policy
the same way, the shipped one for instance, so that a new snapshot is compared with it on the
same episodes; its line is named by the file, its steps read from the JSON beside it, and
it records the file's digest (``sha256``), since the name may later hold another policy
(``--policies-only``: those files alone, none of the run's states).
``--paths`` adds a line of path statistics per state (:func:`path_statistics`): how fast and
how straight the robot goes, which tells a policy that stops or wanders from one that rushes,
and what its ``M_cdr`` is made of (swerves of 20 degrees or more in a step, slow steps).
``--collisions`` adds a line per state on how its collisions with humans came about
(:mod:`crowdbench.contacts`): each collision episode is played again with the whole crowd,
and its last step tells who closed the gap, how fast the robot went, where the human stood
from the robot's heading, and whether the flow had just placed the human there.
``--seeds K`` plays ``--episodes`` episodes of each of the K seeds from ``--seed`` on, prints
a line per seed and one with the mean over seeds of each seed's ``F`` (with its standard
deviation), the leaderboard's arithmetic, beside the ``F`` of all the episodes pooled: ``F_saf``
bends steeply near ``tau_S``, so the two differ, and only the first is what a board reports.

Choose on a seed that neither training (``env_seed``, 1000 by default) nor the leaderboards
(the suites' seeds 0-9) use, so that the choice is not fitted to the scores it is judged by;
then export it with ``crowdbench train CONFIG --out RUN --export-from STATE``.
"""

from __future__ import annotations

import argparse
import json
import re
import tempfile
from pathlib import Path

import numpy as np

from crowdbench.contacts import collision_contacts, contact_statistics, describe
from crowdbench.leaderboard import RECORD_KEYS
from crowdbench.metrics import (
    TAU_K,
    EpisodeRecord,
    compute_metrics,
    curvature_changes,
    merge_close_points,
)
from crowdbench.registry import resolve
from crowdbench.reward import curvature_change
from crowdbench.runner import read_results, run_suite
from crowdbench.scoring import score
from crowdbench.specs import RewardSpec
from crowdbench.training.curves import exported_steps, policy_digest
from crowdbench.training.learner import learner_of
from crowdbench.training.train import load_config, load_state, training_scenario

EVALUATIONS = "evaluations.jsonl"
SLOW = 0.3  # m/s: a step slower than this counts as slow in the path statistics
SHARP = 20.0  # deg: a heading change this large from one step to the next is a swerve
# the curvature term as the _Traj reward charges it (docs/definitions.md §5), whatever the
# run's own reward: tau_c on p = 1 - exp(-|dk|) (the reward's default), and w_smooth * lam_c
# (the published w_smooth 0.2 at lam_c 1, as the _Traj runs train)
TAU_C, W_SMOOTH_LAM_C = RewardSpec().curvature_threshold, 0.2


def path_statistics(rows: list[dict], dt: float) -> dict[str, float]:
    """How the robot moved in these episodes (results rows with ``positions``).

    Episode means: ``steps``: steps an episode; ``speed``: mean speed (m/s); ``slow``: share
    of steps below :data:`SLOW`; ``penalised``: share of four-point windows whose
    ``p = 1 - exp(-|dk|)`` passes ``tau_c`` = 0.5; ``curvature_return``: what the _Traj
    reward's curvature term (``w_smooth`` 0.2, ``lam_c`` 1) charges an episode; ``swerve``:
    share of turns (heading changes from one step to the next, on the points ``M_cdr`` merges)
    of at least :data:`SHARP` degrees.

    Over every episode's windows together, where ``M_cdr`` comes from: ``cdr_swerve`` and
    ``cdr_slow``: the shares of the discontinuous windows (``dk >= tau_k``, the scorer's
    threshold) that hold a swerve, and whose mean speed is below :data:`SLOW` (``nan`` when no
    window is discontinuous).
    """
    keys = ("steps", "speed", "slow", "penalised", "curvature_return", "swerve")
    stats: dict[str, list[float]] = {k: [] for k in keys}
    discontinuous = swerving = slow = 0
    for row in rows:
        positions = np.asarray(row["positions"], dtype=float)
        speeds = np.linalg.norm(np.diff(positions, axis=0), axis=1) / dt
        stats["steps"].append(len(speeds))
        stats["speed"].append(float(speeds.mean()) if len(speeds) else 0.0)
        stats["slow"].append(float((speeds < SLOW).mean()) if len(speeds) else 0.0)
        p = np.zeros(0)  # an episode of under three steps has no four-point window
        if len(positions) >= 4:
            windows = np.lib.stride_tricks.sliding_window_view(positions, (4, 2))[:, 0]
            p = 1.0 - np.exp(-curvature_change(windows))
        stats["penalised"].append(float((p > TAU_C).mean()) if len(p) else 0.0)
        stats["curvature_return"].append(-W_SMOOTH_LAM_C * float(p[p > TAU_C].sum()))
        merged = merge_close_points(positions)
        legs = np.diff(merged, axis=0)
        heading = np.arctan2(legs[:, 1], legs[:, 0])
        turn = np.degrees(np.abs((np.diff(heading) + np.pi) % (2 * np.pi) - np.pi))
        stats["swerve"].append(float((turn >= SHARP).mean()) if len(turn) else 0.0)
        hit = curvature_changes(merged) >= TAU_K  # window i: points i..i+3, turns i, i+1
        if hit.any():
            sharp = turn >= SHARP
            leg_speed = np.hypot(legs[:, 0], legs[:, 1]) / dt
            window_speed = (leg_speed[:-2] + leg_speed[1:-1] + leg_speed[2:]) / 3.0
            discontinuous += int(hit.sum())
            swerving += int((hit & (sharp[:-1] | sharp[1:])).sum())
            slow += int((hit & (window_speed < SLOW)).sum())
    out = {k: float(np.mean(v)) if v else float("nan") for k, v in stats.items()}
    out["cdr_swerve"] = swerving / discontinuous if discontinuous else float("nan")
    out["cdr_slow"] = slow / discontinuous if discontinuous else float("nan")
    return out


def scored(run: Path, seed: int, episodes: int) -> set[tuple[str, int]]:
    """``(state name, steps)`` already in ``RUN/evaluations.jsonl`` at ``seed``, ``episodes``."""
    path = run / EVALUATIONS
    if not path.is_file():
        return set()
    done = set()
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except ValueError:
            continue
        if row.get("seed") == seed and row.get("episodes") == episodes:
            done.add((row["state"], row["steps"]))
    return done


def states(run: Path) -> list[Path]:
    """The run's snapshots in step order, then ``last.pt``."""
    snaps = sorted(
        (run / "checkpoints").glob("step_*.pt"),
        key=lambda p: int(re.fullmatch(r"step_(\d+)\.pt", p.name).group(1)),  # type: ignore[union-attr]
    )
    last = run / "checkpoints" / "last.pt"
    return snaps + ([last] if last.exists() else [])


def main() -> None:
    """Print one line of deterministic outcome rates per training state of the run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", help="the run's training config")
    parser.add_argument("--out", required=True, help="the run folder")
    parser.add_argument("--seed", type=int, default=500, help="episode seed (not 0-9, not 1000)")
    parser.add_argument("--episodes", type=int, default=100, help="episodes per state and seed")
    parser.add_argument(
        "--seeds",
        type=int,
        default=1,
        help="seeds from --seed on (each scored apart, then F averaged over them as a board does)",
    )
    parser.add_argument("--workers", type=int, default=1, help="worker processes")
    parser.add_argument(
        "--skip-scored", action="store_true", help=f"skip states already in RUN/{EVALUATIONS}"
    )
    parser.add_argument(
        "--min-steps",
        type=int,
        default=0,
        help="only the states of at least this many env steps of the run (a warm start's "
        "not counted)",
    )
    parser.add_argument(
        "--state",
        action="append",
        default=[],
        metavar="NAME",
        help="score only this state (step_<steps>.pt or last.pt; repeatable)",
    )
    parser.add_argument(
        "--paths",
        action="store_true",
        help="also print each state's path statistics (speed, slow steps, curvature term)",
    )
    parser.add_argument(
        "--collisions",
        action="store_true",
        help="also print how each state's collisions with humans came about (replays them)",
    )
    parser.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="FILE",
        help="also score this exported policy (.pt, e.g. the shipped one; repeatable)",
    )
    parser.add_argument(
        "--policies-only",
        action="store_true",
        help="score the --policy files alone, none of the run's states",
    )
    args = parser.parse_args()
    if args.seeds < 1 or args.episodes < 1:
        parser.error("--seeds and --episodes must be at least 1")
    run = Path(args.out)
    policies = [Path(f) for f in args.policy]
    for policy_file in policies:
        if not policy_file.is_file():
            parser.error(f"--policy {policy_file}: no such file")
    if args.policies_only and (not policies or args.state):
        parser.error("--policies-only takes --policy FILE and no --state")
    chosen = [] if args.policies_only else states(run)
    if args.state:
        names = {p.name for p in chosen}
        missing = [name for name in args.state if name not in names]
        if missing:
            parser.error(
                f"no state {', '.join(missing)} in {run / 'checkpoints'} "
                f"(there: {', '.join(sorted(names)) or 'none'})"
            )
        chosen = [p for p in chosen if p.name in args.state]
    seeds = range(args.seed, args.seed + args.seeds)
    done: set[tuple[str, int]] = set()
    if args.skip_scored:  # scored at every one of the seeds
        done = set.intersection(*(scored(run, seed, args.episodes) for seed in seeds))
    cfg = load_config(args.config)
    save_policy = learner_of(cfg.planner).save_policy
    suite = training_scenario(cfg)
    planner_class = resolve(cfg.planner)
    which = f"seed {args.seed}" if args.seeds == 1 else f"each of seeds {seeds[0]}-{seeds[-1]}"
    print(f"{cfg.name}: {args.episodes} episodes of {which} of {suite.name}")
    print(
        f"{'state':<22} {'steps':>10} {'success':>8} {'collision':>9} {'timeout':>8} "
        f"{'M_cdr':>6} {'F':>6}"
    )
    print("(the policy's mean action, as a planner acts)")

    def play(
        label: str, steps: int | None, policy_file: Path, folder: Path, sha: str | None = None
    ) -> None:
        """Play one policy file on the held-out episodes; print and append its line.

        ``sha``: the file's digest, recorded for an exported policy (``--policy``), whose name
        may later hold another policy (``training/compare.py`` tells them apart by it).
        """
        name = f"{planner_class.__module__}:{planner_class.__name__}:checkpoint={policy_file}"
        results = run_suite(
            suite,
            [name],
            folder,
            seeds=args.seeds,
            episodes=args.episodes,
            first_seed=args.seed,
            workers=args.workers,
            progress=False,
        )
        rows = read_results(results)
        by_seed: dict[int, list[EpisodeRecord]] = {}
        for r in rows:
            record = EpisodeRecord.from_dict({k: r[k] for k in RECORD_KEYS})
            by_seed.setdefault(int(r["seed"]), []).append(record)
        per_seed = []
        for seed, records in sorted(by_seed.items()):
            metrics = compute_metrics(records)
            scores = score(metrics, tau_S=suite.scoring.tau_S)
            f = scores["F"]
            per_seed.append(f)
            shown = label if args.seeds == 1 else f"{label} (seed {seed})"
            print(f"{_rates(shown, steps, metrics)} {f:>6.3f}", flush=True)
            row = {
                "state": label,
                "steps": steps,
                "seed": seed,
                "seeds": [seeds[0], seeds[-1]],  # the protocol's, first and last
                "episodes": len(records),
                "success": metrics["M_sr"],
                "collision": metrics["M_cr"],
                "timeout": metrics["M_tr"],
                "M_cdr": metrics["M_cdr"],
                "F": f,
                # what F is made of: the comfort metrics and the five parts (SPEC 3-4)
                "M_dr": metrics["M_dr"],
                "M_md": metrics["M_md"],
                **{k: v for k, v in scores.items() if k != "F"},
                **({"sha256": sha} if sha is not None else {}),
            }
            with open(run / EVALUATIONS, "a") as out:
                out.write(json.dumps(row) + "\n")
        if args.seeds > 1:
            pooled = compute_metrics([e for records in by_seed.values() for e in records])
            pooled_f = score(pooled, tau_S=suite.scoring.tau_S)["F"]
            print(
                f"{_rates(label + ' (all)', steps, pooled)}  F mean of seeds "
                f"{np.mean(per_seed):.3f} ± {np.std(per_seed, ddof=1):.3f}, pooled {pooled_f:.3f}",
                flush=True,
            )
        if args.paths:
            paths = path_statistics(rows, suite.world.dt)
            print(
                f"{'':<22} {paths['steps']:.1f} steps/episode, {paths['speed']:.2f} m/s, "
                f"{paths['slow']:.1%} of steps below {SLOW} m/s, {paths['penalised']:.1%} of "
                f"windows penalised, curvature term {paths['curvature_return']:.2f}/episode; "
                f"{paths['swerve']:.1%} of turns >= {SHARP:g} deg; of the M_cdr windows "
                f"{paths['cdr_swerve']:.1%} hold one, {paths['cdr_slow']:.1%} are slow",
                flush=True,
            )
        if args.collisions:
            contacts, differed = collision_contacts([results])
            left = f"; {differed} replays left out: they did not follow the record"
            line = describe(contact_statistics(contacts)) + (left if differed else "")
            print(f"{'':<22} {line}", flush=True)

    seen: dict[int, str] = {}  # steps -> state: last.pt is often the final snapshot again
    with tempfile.TemporaryDirectory() as tmp:
        for state in chosen:
            runner, _ = load_state(cfg, state)
            if runner.env_steps < args.min_steps:
                continue
            if runner.env_steps in seen:
                same = seen[runner.env_steps]
                print(f"{state.name:<22} {runner.env_steps:>10}   (the state of {same})")
                continue
            seen[runner.env_steps] = state.name
            if (state.name, runner.env_steps) in done:
                print(f"{state.name:<22} {runner.env_steps:>10}   (scored: {EVALUATIONS})")
                continue
            policy = runner.alg.get_policy().to_policy()  # type: ignore[operator]
            meta = {"training_scenario": suite.name, "steps": runner.env_steps}
            path = save_policy(policy, Path(tmp) / f"{state.stem}.pt", meta)
            play(state.name, runner.env_steps, path, Path(tmp) / state.stem)
        for i, policy_file in enumerate(policies):
            play(
                policy_file.name,
                exported_steps(policy_file),
                policy_file,
                Path(tmp) / f"p{i}",
                policy_digest(policy_file),
            )


def _rates(label: str, steps: int | None, metrics: dict[str, float]) -> str:
    """A printed line's start: a state's label, steps, outcome rates and ``M_cdr``."""
    return (
        f"{label:<22} {steps if steps is not None else '?':>10} {metrics['M_sr']:>8.1%} "
        f"{metrics['M_cr']:>9.1%} {metrics['M_tr']:>8.1%} {metrics['M_cdr']:>6.3f}"
    )


if __name__ == "__main__":
    main()
