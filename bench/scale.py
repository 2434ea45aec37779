"""Scale-out: episodes/s of the local process pool (1 and 2 workers) and of Ray on 2 workers.

Runs ORCA (orca_full) on ``low_density`` for a fixed number of episodes: with the local pool on
1 and 2 worker processes, then on a Ray head node with 2 CPUs that this bench starts on the
machine (``ray start --head``), once cold (the run connects and starts its worker processes)
and once warm (connected, workers up). Prints the rates and the overhead ratio of Ray against
the process pool on the same number of workers (pool rate / Ray rate; 1.0 is no overhead).
Usage: ``python bench/scale.py [--episodes N]`` (needs ``pip install 'crowdbench[ray]'``).
"""

from __future__ import annotations

import argparse
import os
import secrets
import tempfile
import time
from pathlib import Path

from crowdbench.runner import run_suite
from crowdbench.scenario import resolve_scenario

SUITE = "low_density"
PLANNER = "orca_full"


def measure(episodes: int, repeat: int = 1, **backend) -> float:
    """Episodes/s of a run of ``episodes`` episodes (one seed), the best of ``repeat`` runs."""
    spec = resolve_scenario(SUITE)
    best = 0.0
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_suite(
                spec, [PLANNER], Path(tmp), seeds=1, episodes=episodes, progress=False, **backend
            )
            best = max(best, episodes / (time.perf_counter() - t0))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=2, help="best of this many runs each")
    args = parser.parse_args()
    # this process is a driver of the bench's cluster: Ray reads its token at import
    token = secrets.token_hex(32)
    os.environ.update(RAY_AUTH_MODE="token", RAY_AUTH_TOKEN=token)
    import ray

    from crowdbench.ray_backend import local_cluster

    measure(4, workers=1)  # compile the numba kernels once, outside the timings
    rates = {}
    for w in (1, 2):
        rates[f"local, {w} worker{'s' * (w > 1)}"] = measure(args.episodes, args.repeat, workers=w)
    with local_cluster(num_cpus=2, token=token) as cluster:
        # cold: this run connects, starts 2 worker processes and disconnects
        rates["ray, 2 workers, cold"] = measure(
            args.episodes, args.repeat, backend="ray", address=cluster.address
        )
        ray.init(address=cluster.address, logging_level="WARNING")
        try:
            measure(8, backend="ray", address=cluster.address)  # start the workers
            rates["ray, 2 workers, warm"] = measure(
                args.episodes, args.repeat, backend="ray", address=cluster.address
            )
        finally:
            ray.shutdown()
    print(f"{SUITE}, {PLANNER}, {args.episodes} episodes a run, best of {args.repeat}")
    print(f"{'backend':<24} {'episodes/s':>11} {'pool / this':>12}")
    base = rates["local, 2 workers"]
    for name, rate in rates.items():
        ratio = f"{base / rate:>12.2f}" if name.startswith("ray") else f"{'':>12}"
        print(f"{name:<24} {rate:>11.2f} {ratio}")
    speedup = rates["local, 2 workers"] / rates["local, 1 worker"]
    print(f"speed-up of the pool from 1 to 2 workers: {speedup:.2f}")


if __name__ == "__main__":
    main()
