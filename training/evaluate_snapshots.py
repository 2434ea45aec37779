"""Score a training run's snapshots with the deterministic policy, to choose one to export.

Run ``python training/evaluate_snapshots.py CONFIG.yaml --out RUN [--seed 500]
[--episodes 100]``. Every training state of the run (``RUN/checkpoints/step_<steps>.pt``
and ``last.pt``) is exported to a temporary policy file and played on ``--episodes``
episodes of seed ``--seed`` of the run's training suite, by the suite runner (the same path
as a leaderboard run); one line per state: steps, success, collision and timeout rates,
the curvature discontinuity ratio ``M_cdr`` and the composite ``F`` of these episodes.

Choose on a seed that neither training (``env_seed``, 1000 by default) nor the leaderboards
(the suites' seeds 0-9) use, so that the choice is not fitted to the scores it is judged by;
then export it with ``crowdbench train CONFIG --out RUN --export-from STATE``.
"""

from __future__ import annotations

import argparse
import re
import tempfile
from pathlib import Path

from crowdbench.leaderboard import RECORD_KEYS
from crowdbench.metrics import EpisodeRecord, compute_metrics
from crowdbench.registry import resolve
from crowdbench.runner import read_results, run_suite
from crowdbench.scoring import score
from crowdbench.training.train import load_config, load_state, training_scenario
from planners.intention_gru.model import save_policy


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
    parser.add_argument("--episodes", type=int, default=100, help="episodes per state")
    parser.add_argument("--workers", type=int, default=1, help="worker processes")
    args = parser.parse_args()
    cfg = load_config(args.config)
    suite = training_scenario(cfg)
    planner_class = resolve(cfg.planner)
    print(f"{cfg.name}: {args.episodes} episodes of seed {args.seed} of {suite.name}")
    print(
        f"{'state':<22} {'steps':>10} {'success':>8} {'collision':>9} {'timeout':>8} "
        f"{'M_cdr':>6} {'F':>6}"
    )
    print("(the policy's mean action, as a planner acts)")
    with tempfile.TemporaryDirectory() as tmp:
        for state in states(Path(args.out)):
            runner, _ = load_state(cfg, state)
            policy = runner.alg.get_policy().to_policy()  # type: ignore[operator]
            meta = {"training_scenario": suite.name, "steps": runner.env_steps}
            path = save_policy(policy, Path(tmp) / f"{state.stem}.pt", meta)
            name = f"{planner_class.__module__}:{planner_class.__name__}:checkpoint={path}"
            results = run_suite(
                suite,
                [name],
                Path(tmp) / state.stem,
                seeds=1,
                episodes=args.episodes,
                first_seed=args.seed,
                workers=args.workers,
                progress=False,
            )
            rows = read_results(results)
            records = [EpisodeRecord.from_dict({k: r[k] for k in RECORD_KEYS}) for r in rows]
            metrics = compute_metrics(records)
            scores = score(metrics, tau_S=suite.scoring.tau_S)
            print(
                f"{state.name:<22} {runner.env_steps:>10} {metrics['M_sr']:>8.1%} "
                f"{metrics['M_cr']:>9.1%} {metrics['M_tr']:>8.1%} {metrics['M_cdr']:>6.3f} "
                f"{scores['F']:>6.3f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
