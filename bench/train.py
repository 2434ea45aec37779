"""Training throughput: PPO env-steps/s beside the network-only ceiling, for both model sizes.

Run ``python bench/train.py`` (about four minutes on 2 cores). For each model size, env
count and number of training processes (``--processes``, 1 and 2 by default, measured in turn:
a config's ``processes``, :mod:`crowdbench.training.parallel`) it

1. builds the real pipeline (``CrowdVecEnv`` + rsl-rl runner with ``CrowdPPO``, the PPO
   settings of docs/definitions.md §6: 30 steps per env, 5 epochs x 2 mini-batches), runs one
   warm-up iteration, then times ``ITERATIONS`` iterations: **PPO env-steps/s**, recording
   every observation, reward and done the env returned;
2. replays the same rollouts without the env: the same ``act`` forwards, storage and GAE, and
   the same updates, on the recorded observations: **the network-only ceiling**;
3. prints their ratio (the share of wall time the network gets; the targets on 2 cores are
   >= 0.75, and >= 2,000 env-steps/s for the ``cpu`` size), the same figures per second of
   the processes' CPU time (steadier than wall time on a machine that other jobs share; equal
   to them on an idle machine with one torch thread in one process), and where the env's wall
   time goes, in microseconds per world-step (of rank 0's worlds): ``step_many`` (the crowd's
   planners and the worlds' steps), episode restarts (generation and reset), the robots'
   observations (``observe_many``), the tensors for rsl-rl.

The first line is the machine's own yardstick: one core's float32 matrix-product rate
(GFLOP/s) on the shape of the ``cpu`` model's widest layer, the self-attention's input
projection over a mini-batch's neighbour slots. The update is mostly such products (about
55 % of its time), so the figures above follow this rate from machine to machine, and the
network, not the env (about 18 % of the wall time), holds the figure: where the ceiling is
below about 2,200, 2,000 env-steps/s needs a ratio above 0.9. One process leaves the second
core idle; two (``processes: 2``) each step half the worlds and average their gradients,
each slower beside the other on the project's 2-vCPU machines (x1.04-1.34, not x2). Every
measurement so far, with its machine's rate, date and command: docs/benchmarks.md.

``--repeats N`` measures each size N times, PPO and its replay side by side each time, and
adds a row of the medians: on a machine that other jobs share, one measurement's PPO figure and
ceiling each swing by 20-30 % (the ratio more: the two are timed apart and swing apart), so
figures to judge a target by are medians.

``--profile`` adds a cProfile of the env alone (top functions by own time).
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import pstats
import statistics
import time
from pathlib import Path

import torch

from crowdbench.training.parallel import SOLO, Group, gather, ranks, worker
from crowdbench.training.train import PPOConfig, TrainConfig, make_runner

ITERATIONS = {"cpu": 3, "published": 1}
GEMM_SHAPE = (13_000, 64, 192)  # rows (robot-steps x slots of a mini-batch), in, out


def gemm_rate(shape: tuple[int, int, int] = GEMM_SHAPE, repeats: int = 30) -> float:
    """One thread's float32 ``linear`` rate on ``shape`` (GFLOP/s): the machine's yardstick."""
    rows, n_in, n_out = shape
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        x, w, b = torch.randn(rows, n_in), torch.randn(n_out, n_in), torch.randn(n_out)
        for _ in range(3):
            torch.nn.functional.linear(x, w, b)
        t0 = time.perf_counter()
        for _ in range(repeats):
            torch.nn.functional.linear(x, w, b)
        seconds = (time.perf_counter() - t0) / repeats
    finally:
        torch.set_num_threads(threads)
    return 2 * rows * n_in * n_out / seconds / 1e9


def measure(
    model: str,
    scenario: str,
    num_envs: int,
    iterations: int,
    threads: int,
    mini_batches: int = 2,
    update_threads: int = 0,
    group: Group = SOLO,
) -> dict[str, float]:
    """Time PPO with the env and the network-only replay of the same rollouts.

    ``group``: this process's place in a data-parallel run of ``num_envs`` worlds in all (the
    figures are the run's; the env's per world-step, this process's).
    """
    cfg = TrainConfig(
        name="bench",
        scenario=scenario,
        model=model,
        num_envs=num_envs,
        print_every=0,
        torch_threads=threads,
        update_threads=update_threads,
        processes=group.size,
        ppo=PPOConfig(num_mini_batches=mini_batches),
    )
    with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl prints the models
        runner, env = make_runner(cfg, None, group=group)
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
    t0, c0 = time.perf_counter(), time.process_time()
    runner.learn(iterations)
    ppo_time, ppo_cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = iterations * cfg.ppo.num_steps_per_env * num_envs
    env_time = sum(env.timing.values())
    local_steps = iterations * cfg.ppo.num_steps_per_env * env.num_envs

    alg = runner.alg
    per_it = cfg.ppo.num_steps_per_env
    t0, c0 = time.perf_counter(), time.process_time()
    obs = obs0
    for it in range(iterations):
        with torch.inference_mode():
            for t in range(per_it):
                alg.act(obs)
                obs, rewards, dones, extras = record[it * per_it + t]
                alg.process_env_step(obs, rewards, dones, extras)
            alg.compute_returns(obs)
        alg.update()
    net_time, net_cpu = time.perf_counter() - t0, time.process_time() - c0
    cpu = gather(group, (ppo_cpu, net_cpu))  # every process's CPU time counts
    if cpu is not None:
        ppo_cpu, net_cpu = (sum(part) for part in zip(*cpu, strict=True))
    world_steps = local_steps / 1e6
    return {
        "ppo": steps / ppo_time,
        "ceiling": steps / net_time,
        "ratio": net_time / ppo_time,
        "ppo_cpu": steps / ppo_cpu,
        "ceiling_cpu": steps / net_cpu,
        "ratio_cpu": net_cpu / ppo_cpu,
        "env_share": env_time / ppo_time,
        **{f"us_{k}": v / world_steps for k, v in env.timing.items()},
    }


Setting = tuple[str, str, int, int, int, int, int]
""":func:`measure`'s arguments before ``group``: model, scenario, envs, iterations, threads..."""


def _measure_rank(rank: int, size: int, store: Path, *setting: *Setting) -> None:
    """Rank ``rank`` of a data-parallel :func:`measure` (rank 0 reports the figures)."""
    with worker(rank, size, store) as group:
        measure(*setting, group=group)


def measure_processes(processes: int, setting: Setting) -> dict[str, float]:
    """:func:`measure` in ``processes`` processes (``processes: P`` of a training config)."""
    if processes == 1:
        return measure(*setting)
    with ranks(_measure_rank, processes, setting) as group:
        return measure(*setting, group=group)


def profile_env(scenario: str, num_envs: int, steps: int = 60) -> str:
    """cProfile of the env alone stepping with zero actions; top functions by own time."""
    from crowdbench.training.learner import learner_of
    from crowdbench.training.vec_env import CrowdVecEnv

    env = CrowdVecEnv(scenario, num_envs, seed=1000, inputs=learner_of("intention_gru").inputs)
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


def row(model: str, envs: str, processes: int, r: dict[str, float]) -> str:
    """One line of the table: a measurement's figures (or their medians)."""
    return (
        f"{model:>10} {envs:>5} {processes:>5} {r['ppo']:>8.0f} {r['ceiling']:>8.0f}"
        f" {r['ratio']:>6.2f}"
        f" {100 * r['env_share']:>5.0f}% | {'':>11}{r['ppo_cpu']:>6.0f}"
        f" {r['ceiling_cpu']:>7.0f} {r['ratio_cpu']:>5.2f} |"
        f" {'':>19}{r['us_step_many']:>6.1f} {r['us_reset']:>6.1f}"
        f" {r['us_observe']:>7.1f} {r['us_tensors']:>7.1f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", default="cpu,published", help="model sizes")
    parser.add_argument("--envs", default="64", help="env counts, comma-separated")
    parser.add_argument("--scenario", default="high_density")
    parser.add_argument("--iterations", type=int, help="timed iterations (default per size)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (configs: 1)")
    parser.add_argument(
        "--update-threads", type=int, default=0, help="torch threads of the update (0: --threads)"
    )
    parser.add_argument(
        "--mini-batches", type=int, default=2, help="PPO mini-batches (docs/definitions.md §6: 2)"
    )
    parser.add_argument(
        "--repeats", type=int, default=1, help="measurements per size, then a row of medians"
    )
    parser.add_argument(
        "--processes",
        default="1,2",
        help="training processes (a config's processes), comma-separated: each measured in turn",
    )
    parser.add_argument("--profile", action="store_true", help="cProfile the env alone")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, got {args.repeats}")
    try:
        processes = [int(p) for p in args.processes.split(",")]
    except ValueError:
        parser.error(f"--processes: expected counts such as 1,2, got {args.processes!r}")
    if min(processes) < 1:
        parser.error(f"--processes must be at least 1, got {args.processes}")
    rows, n_in, n_out = GEMM_SHAPE
    print(
        f"machine: {gemm_rate():.1f} GFLOP/s, one thread's float32 linear"
        f" {rows} x {n_in} -> {n_out} (the cpu model's widest layer)"
    )
    print(
        f"{args.scenario}, torch threads {args.threads}"
        f" (update: {args.update_threads or args.threads}), {args.mini_batches} mini-batches; "
        "env-steps/s: PPO with the env | network only on recorded observations"
    )
    header = (
        f"{'model':>10} {'envs':>5} {'proc.':>5} {'PPO':>8} {'ceiling':>8} {'ratio':>6}"
        f" {'env %':>6}"
        f" | per CPU-s: {'PPO':>6} {'ceiling':>7} {'ratio':>5}"
        f" | us per world-step: {'step':>6} {'reset':>6} {'observe':>7} {'tensors':>7}"
    )
    print(header)
    settings = (args.threads, args.mini_batches, args.update_threads)
    for model in args.models.split(","):
        for n in (int(e) for e in args.envs.split(",")):
            its = args.iterations or ITERATIONS.get(model, 2)
            runs: dict[int, list[dict[str, float]]] = {p: [] for p in processes}
            for _ in range(args.repeats):  # the process counts in turn: paired in time
                for p in processes:
                    setting: Setting = (model, args.scenario, n, its, *settings)
                    r = measure_processes(p, setting)
                    runs[p].append(r)
                    print(row(model, str(n), p, r), flush=True)
            for p, done in runs.items():
                if len(done) > 1:
                    medians = {k: statistics.median(r[k] for r in done) for k in done[0]}
                    print(row(model, "med.", p, medians), flush=True)
    if args.profile:
        print(profile_env(args.scenario, int(args.envs.split(",")[0])))


if __name__ == "__main__":
    main()
