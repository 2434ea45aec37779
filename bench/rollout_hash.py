"""Rollout fingerprints: one hash per way of playing the shipped suites, to keep refactors exact.

A refactor of the world, the env, the runner or the training VecEnv must leave every rollout
bit-identical, so that leaderboards and training runs in progress stay valid. This script plays
each path a rollout can take and hashes what it produces:

* ``records/<suite>``: the suite runner's records (outcome, times, every robot position and
  distance) of ``orca``, ``sfm`` and ``crowdsim_sf`` on a few episodes;
* ``env/<suite>``: the PettingZoo ``parallel_env`` loop, the robots driven by seeded random
  actions, hashing every observation array, reward, termination and truncation;
* ``vec_env/<suite>``: the training ``CrowdVecEnv`` (16 worlds), seeded random actions, hashing
  the observation tensors, rewards, dones and time-outs of every step (episode restarts included);
* ``learned/high_density``: the shipped ``intention_gru`` planner's records. Its hash depends
  on the CPU too, not only on the code: torch's float kernels differ between processors (at
  6f18df2 it matched the committed baseline on one session's machine and did not on the next
  one's, an AMD EPYC, where the other ten did), so compare it before and after a change on
  one machine, as ``--save`` then ``--check`` do.

Run ``python bench/rollout_hash.py --save before.json`` before a change and
``python bench/rollout_hash.py --check before.json`` after it: the second exits 1 and names
every path whose hash moved. About 1-2 minutes on one core.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

SUITES = ("low_density", "high_density", "bottleneck", "multi_robot")
RECORD_PLANNERS = ("orca", "sfm", "crowdsim_sf")
EPISODES = 6  # episodes per planner and suite in the records paths
ENV_STEPS = 300  # PettingZoo steps per suite (episodes restart as they end)
VEC_STEPS = 120  # VecEnv steps (x 16 worlds)
VEC_WORLDS = 16
ACTION_SEED = 12345


def _update(h: hashlib._Hash, value: object) -> None:
    if isinstance(value, np.ndarray):
        h.update(str(value.dtype).encode())
        h.update(str(value.shape).encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, dict):
        for key in sorted(value):
            h.update(str(key).encode())
            _update(h, value[key])
    elif isinstance(value, (list, tuple)):
        for item in value:
            _update(h, item)
    else:
        h.update(json.dumps(value, sort_keys=True, default=str).encode())


def records_hash(suite: str, planners: tuple[str, ...] = RECORD_PLANNERS) -> str:
    """The suite runner's records of ``planners`` on ``EPISODES`` episodes of seed 0."""
    from crowdbench.runner import read_results, run_suite
    from crowdbench.scenario import resolve_scenario

    h = hashlib.sha256()
    with tempfile.TemporaryDirectory() as folder:
        path = run_suite(
            resolve_scenario(suite),
            list(planners),
            folder,
            seeds=1,
            episodes=EPISODES,
            workers=1,
            progress=False,
        )
        records = sorted(
            read_results(path), key=lambda r: (r["planner"], r["seed"], r["episode"], r["robot"])
        )
    for r in records:
        _update(
            h,
            [r["planner"], r["outcome"], r["time"], r["optimal_time"], r["positions"]]
            + [r["distances"], r.get("error")],
        )
    return h.hexdigest()


def env_hash(suite: str) -> str:
    """The PettingZoo loop under seeded random actions, episodes restarting as they end."""
    from crowdbench.env import parallel_env

    env = parallel_env(suite)
    rng = np.random.default_rng(ACTION_SEED)
    h = hashlib.sha256()
    obs, infos = env.reset(seed=3)
    _update(h, obs)
    for _ in range(ENV_STEPS):
        if not env.agents:
            obs, infos = env.reset()
            _update(h, obs)
            continue
        actions = {
            a: rng.uniform(-1.5, 1.5, size=env.action_space(a).shape).astype(np.float32)
            for a in env.agents
        }
        obs, rewards, terms, truncs, infos = env.step(actions)
        _update(h, [obs, rewards, terms, truncs])
    env.close()
    return h.hexdigest()


def vec_env_hash(suite: str) -> str:
    """The training VecEnv under seeded random actions: tensors, rewards, dones, time-outs."""
    import torch

    from crowdbench.training.learner import learner_of
    from crowdbench.training.vec_env import CrowdVecEnv

    inputs = learner_of("intention_gru").inputs  # what `crowdbench train` trains it with
    env = CrowdVecEnv(suite, VEC_WORLDS, seed=1000, inputs=inputs)
    gen = torch.Generator().manual_seed(ACTION_SEED)
    h = hashlib.sha256()

    def tensors(td: object) -> dict[str, np.ndarray]:
        return {k: td[k].numpy() for k in td.keys()}  # type: ignore[attr-defined]

    _update(h, tensors(env.get_observations()))
    for _ in range(VEC_STEPS):
        actions = torch.rand(VEC_WORLDS, 2, generator=gen) * 3.0 - 1.5
        obs, rewards, dones, extras = env.step(actions)
        _update(h, [tensors(obs), rewards.numpy(), dones.numpy(), extras["time_outs"].numpy()])
    return h.hexdigest()


def learned_hash() -> str:
    """The shipped ``intention_gru`` planner's records on the high-density suite."""
    return records_hash("high_density", ("intention_gru",))


def paths() -> dict[str, Callable[[], str]]:
    """Every fingerprinted path, by name."""
    out: dict[str, Callable[[], str]] = {}
    for suite in SUITES:
        out[f"records/{suite}"] = lambda s=suite: records_hash(s)
        out[f"env/{suite}"] = lambda s=suite: env_hash(s)
    for suite in ("low_density", "high_density"):
        out[f"vec_env/{suite}"] = lambda s=suite: vec_env_hash(s)
    out["learned/high_density"] = learned_hash
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--save", type=Path, help="write the hashes to this JSON file")
    group.add_argument("--check", type=Path, help="compare with the hashes in this JSON file")
    parser.add_argument("--only", action="append", help="a path name prefix (repeatable)")
    args = parser.parse_args(argv)
    todo = {
        name: fn
        for name, fn in paths().items()
        if not args.only or any(name.startswith(p) for p in args.only)
    }
    hashes = {}
    for name, fn in todo.items():
        hashes[name] = fn()
        print(f"{name:24s} {hashes[name][:16]}", flush=True)
    if args.save:
        args.save.write_text(json.dumps(hashes, indent=1) + "\n")
        print(f"saved {len(hashes)} hashes to {args.save}")
    if args.check:
        before = json.loads(args.check.read_text())
        moved = [n for n in hashes if n in before and before[n] != hashes[n]]
        missing = [n for n in hashes if n not in before]
        for n in moved:
            print(f"MOVED: {n}")
        for n in missing:
            print(f"not in {args.check}: {n}")
        if moved:
            return 1
        print(f"all {len(hashes) - len(missing)} hashes unchanged")
    return 0


if __name__ == "__main__":
    sys.exit(main())
