"""Training throughput: PPO env-steps/s beside the network-only ceiling, for both model sizes.

Run ``python bench/train.py`` (about two minutes on 2 cores). For each model size and env
count it

1. builds the real pipeline (``CrowdVecEnv`` + rsl-rl runner with ``CrowdPPO``, SPEC 6's PPO
   settings: 30 steps per env, 5 epochs x 2 mini-batches), runs one warm-up iteration, then
   times ``ITERATIONS`` iterations: **PPO env-steps/s**, recording every observation, reward
   and done the env returned;
2. replays the same rollouts without the env: the same ``act`` forwards, storage and GAE, and
   the same updates, on the recorded observations: **the network-only ceiling**;
3. prints their ratio (the share of wall time the network gets; the targets on 2 cores are
   >= 0.75, and >= 2,000 env-steps/s for the ``cpu`` size), and where the env's time goes
   (crowd planners, ``CrowdSim.step``, ``CrowdSim.observations``, tensor building), in
   microseconds per world-step.

``--profile`` adds a cProfile of the env alone (top functions by own time).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from crowdbench.training.train import TrainConfig, make_runner  # noqa: E402

ITERATIONS = {"cpu": 3, "published": 1}


def measure(model: str, scenario: str, num_envs: int, iterations: int) -> dict[str, float]:
    """Time PPO with the env and the network-only replay of the same rollouts."""
    cfg = TrainConfig(
        name="bench", scenario=scenario, model=model, num_envs=num_envs, print_every=0
    )
    runner, env = make_runner(cfg, None)
    runner.learn(1)  # warm-up: numba compilation, allocator, first GRU state
    record: list[tuple] = []
    step = env.step

    def recording_step(actions: torch.Tensor) -> tuple:
        out = step(actions)
        record.append(out)
        return out

    env.step = recording_step  # type: ignore[method-assign]
    obs0 = env.get_observations()
    for key in env.timing:
        env.timing[key] = 0.0
    t0 = time.perf_counter()
    runner.learn(iterations)
    ppo_time = time.perf_counter() - t0
    steps = iterations * cfg.ppo.num_steps_per_env * num_envs
    env_time = sum(env.timing.values())

    alg = runner.alg
    per_it = cfg.ppo.num_steps_per_env
    t0 = time.perf_counter()
    obs = obs0
    for it in range(iterations):
        with torch.inference_mode():
            for t in range(per_it):
                alg.act(obs)
                obs, rewards, dones, extras = record[it * per_it + t]
                alg.process_env_step(obs, rewards, dones, extras)
            alg.compute_returns(obs)
        alg.update()
    net_time = time.perf_counter() - t0
    world_steps = steps / 1e6
    return {
        "ppo": steps / ppo_time,
        "ceiling": steps / net_time,
        "ratio": net_time / ppo_time,
        "env_share": env_time / ppo_time,
        **{f"us_{k}": v / world_steps for k, v in env.timing.items()},
    }


def profile_env(scenario: str, num_envs: int, steps: int = 60) -> str:
    """cProfile of the env alone stepping with zero actions; top functions by own time."""
    from crowdbench.training.vec_env import CrowdVecEnv

    env = CrowdVecEnv(scenario, num_envs, seed=1000)
    actions = torch.zeros(num_envs, 2)
    for _ in range(5):
        env.step(actions)
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(steps):
        env.step(actions)
    prof.disable()
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(18)
    return out.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", default="cpu,published", help="model sizes")
    parser.add_argument("--envs", default="64", help="env counts, comma-separated")
    parser.add_argument("--scenario", default="high_density")
    parser.add_argument("--iterations", type=int, help="timed iterations (default per size)")
    parser.add_argument("--profile", action="store_true", help="cProfile the env alone")
    args = parser.parse_args()
    print(
        f"{args.scenario}, torch threads {torch.get_num_threads()}; "
        "env-steps/s: PPO with the env | network only on recorded observations"
    )
    header = (
        f"{'model':>10} {'envs':>5} {'PPO':>8} {'ceiling':>8} {'ratio':>6} {'env %':>6}"
        f" | us per world-step: {'crowd':>6} {'step':>6} {'observe':>7} {'tensors':>7}"
    )
    print(header)
    for model in args.models.split(","):
        for n in (int(e) for e in args.envs.split(",")):
            its = args.iterations or ITERATIONS.get(model, 2)
            r = measure(model, args.scenario, n, its)
            print(
                f"{model:>10} {n:>5} {r['ppo']:>8.0f} {r['ceiling']:>8.0f} {r['ratio']:>6.2f}"
                f" {100 * r['env_share']:>5.0f}% | {'':>19}{r['us_planners']:>6.1f}"
                f" {r['us_sim_step']:>6.1f} {r['us_observe']:>7.1f} {r['us_tensors']:>7.1f}",
                flush=True,
            )
    if args.profile:
        print(profile_env(args.scenario, int(args.envs.split(",")[0])))


if __name__ == "__main__":
    main()
