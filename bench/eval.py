"""Evaluation throughput: episodes/s and env-steps/s of the suite runner on both density suites.

Runs ORCA (the robot with responsibility 1.0) on ``low_density`` and ``high_density`` for a
fixed number of episodes with 1 and 2 worker processes, in this one run, and prints the rates
and what they mean for the published protocol (10 seeds x 500 episodes).
Usage: ``python bench/eval.py [--episodes N]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from crowdbench.runner import read_results, run_suite
from crowdbench.scenario import resolve_scenario


def measure(suite: str, episodes: int, workers: int) -> tuple[float, float]:
    spec = resolve_scenario(suite)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        path = run_suite(
            spec,
            ["orca_full"],
            Path(tmp),
            seeds=1,
            episodes=episodes,
            workers=workers,
            progress=False,
        )
        wall = time.perf_counter() - t0
        steps = sum(len(r["distances"]) for r in read_results(path))
    return episodes / wall, steps / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=200)
    args = parser.parse_args()
    measure("low_density", 4, 1)  # compile the numba kernels once, outside the timings
    print(
        f"{'suite':<14} {'workers':>7} {'episodes/s':>11} {'env-steps/s':>12} {'10x500 takes':>13}"
    )
    for suite in ("low_density", "high_density"):
        for workers in (1, 2):
            eps, steps = measure(suite, args.episodes, workers)
            print(
                f"{suite:<14} {workers:>7} {eps:>11.1f} {steps:>12.0f} {5000 / eps / 60:>11.1f} min"
            )
    print("reference: CrowdNav++'s published test of 500 episodes takes ~27 min (~0.3 episodes/s)")


if __name__ == "__main__":
    main()
