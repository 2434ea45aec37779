"""Data-parallel training (``processes: P``): world slices, the ranks' agreement, failures."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import tiny_training_config

from crowdbench.config import ConfigError
from crowdbench.training.parallel import (
    SOLO,
    Group,
    ParallelError,
    Workers,
    check_same_weights,
    check_split,
    leave_group,
    ranks,
    worker,
)
from crowdbench.training.vec_env import CrowdVecEnv


def test_a_slice_of_the_worlds_plays_the_episodes_those_worlds_play_in_one_process():
    whole = CrowdVecEnv("low_density", num_envs=4, seed=7)
    part = CrowdVecEnv("low_density", num_envs=2, seed=7, first_world=2, total_worlds=4)
    assert [part.episode_index(b) for b in range(2)] == [2, 3]
    for key, value in part.get_observations().items():
        assert torch.equal(value, whole.get_observations()[key][2:]), key
    # and go on alike, bit for bit, through the end of an episode and into the next
    generator, ended = torch.Generator().manual_seed(0), 0
    for _ in range(100):
        actions = 0.8 * torch.randn(4, 2, generator=generator)  # m/s
        obs_w, rewards_w, dones_w, _ = whole.step(actions)
        obs_p, rewards_p, dones_p, _ = part.step(actions[2:])
        assert all(torch.equal(obs_w[k][2:], obs_p[k]) for k in obs_p.keys())
        assert torch.equal(rewards_w[2:], rewards_p) and torch.equal(dones_w[2:], dones_p)
        ended += int(dones_p.sum())
    assert ended
    # a run's state (every world's) loads into a slice: each world moves on to its next round
    part.load_state_dict({"num_envs": 4, "seed": 7, "rounds": [5, 6, 7, 8]})
    assert part.state_dict()["rounds"] == [8, 9]
    assert [part.episode_index(b) for b in range(2)] == [2 + 8 * 4, 3 + 9 * 4]
    with pytest.raises(ValueError, match="saved env state is for 2 worlds"):
        part.load_state_dict({"num_envs": 2, "seed": 7, "rounds": [0, 0]})
    with pytest.raises(ValueError, match="worlds 3..4 are not within a run of 4"):
        CrowdVecEnv("low_density", num_envs=2, seed=7, first_world=3, total_worlds=4)


def test_worlds_must_split_evenly_into_processes_and_then_mini_batches():
    check_split(64, 2, 2)
    assert Group(1, 2).worlds(64) == (32, 32)
    with pytest.raises(ConfigError, match="num_envs 6 is not a multiple of processes 4"):
        check_split(6, 4, 1)
    with pytest.raises(ConfigError, match="= 2 worlds per process is not a multiple of ppo"):
        check_split(4, 2, 4)


def _fail(rank: int, size: int, store, code: int) -> None:
    raise SystemExit(code)


def test_a_worker_that_fails_is_named_with_its_exit_code():
    workers = Workers(_fail, 2, (3,))
    with pytest.raises(ParallelError, match="rank 1 failed \\(exit code 3\\)"):
        workers.join(timeout=60)
    assert not workers.folder.exists()


def test_rank_0_does_not_wait_for_a_worker_that_ended_before_it_joined():
    workers = Workers(_fail, 2, (4,))
    try:
        with pytest.raises(ParallelError, match="rank 1 failed \\(exit code 4\\)"):
            workers.join_group(timeout=60)  # not the group's 600 s
    finally:
        workers.stop()


def _join(rank: int, size: int, store) -> None:
    with worker(rank, size, store):
        pass


_KILLED_RANK_0 = """
import sys, time
sys.path.insert(0, sys.argv[1])
from test_parallel import _join
from crowdbench.training.parallel import Workers
if __name__ == "__main__":
    workers = Workers(_join, 2, ())
    print(workers.folder, workers.processes[0].pid, flush=True)
    time.sleep(300)
"""


def _ended(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return True
    return "\tZ" in status  # a zombie: ended, not yet reaped by its new parent


def test_workers_end_and_remove_the_store_when_rank_0_is_killed(tmp_path):
    script = tmp_path / "rank0.py"
    script.write_text(_KILLED_RANK_0)
    rank0 = subprocess.Popen(
        [sys.executable, str(script), str(Path(__file__).parent)],
        stdout=subprocess.PIPE,
        text=True,
    )
    folder, pid = rank0.stdout.readline().split()
    assert Path(folder).exists()
    rank0.kill()  # SIGKILL: rank 0 cleans nothing up
    rank0.wait()
    deadline = time.monotonic() + 30
    while (Path(folder).exists() or not _ended(int(pid))) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _ended(int(pid)), "the worker outlived rank 0"
    assert not Path(folder).exists(), "the killed run's store was left behind"


def _weights_of(rank: int, size: int, store, value: float) -> None:
    with worker(rank, size, store) as group:
        layer = torch.nn.Linear(2, 2)
        torch.nn.init.constant_(layer.weight, value)
        torch.nn.init.constant_(layer.bias, 0.0)
        check_same_weights(group, [layer])


@pytest.mark.slow
def test_ranks_whose_weights_drifted_apart_are_not_saved_as_one_run():
    workers = Workers(_weights_of, 2, (0.5,))  # rank 1's weights: 0.5; rank 0's: 0.25
    group = workers.join_group()
    try:
        layer = torch.nn.Linear(2, 2)
        torch.nn.init.constant_(layer.weight, 0.25)
        torch.nn.init.constant_(layer.bias, 0.0)
        with pytest.raises(ParallelError, match="the weights of ranks \\[1\\] differ"):
            check_same_weights(group, [layer])
    finally:
        leave_group(group)
    workers.join(timeout=60)


def _config(tmp_path, processes: int = 2, **changes) -> str:
    return tiny_training_config(tmp_path, f"tiny_{processes}.yaml", processes=processes, **changes)


@pytest.mark.slow
def test_a_two_process_run_is_one_run_reproducible_and_resumable_in_one_process(tmp_path):
    from crowdbench.training.train import CHECKPOINT, train

    config = _config(tmp_path)
    paths = [train(config, tmp_path / run) for run in ("a", "b")]
    policies = [torch.load(p, weights_only=True)["state_dict"] for p in paths]
    assert all(torch.equal(policies[0][k], policies[1][k]) for k in policies[0])
    out = tmp_path / "a"
    rows = [json.loads(line) for line in (out / "progress.jsonl").read_text().splitlines()]
    assert [r["env_steps"] for r in rows] == [32, 64]  # both processes' worlds
    again = (tmp_path / "b" / "progress.jsonl").read_text().splitlines()
    timing = ("wall_time", "fps")  # the rest is the same, row for row
    assert [{k: v for k, v in json.loads(line).items() if k not in timing} for line in again] == [
        {k: v for k, v in r.items() if k not in timing} for r in rows
    ]
    state = torch.load(out / CHECKPOINT, weights_only=True)
    assert state["env_steps"] == 64 and state["env_state"]["num_envs"] == 4
    rounds = np.array(state["env_state"]["rounds"])
    assert rounds.shape == (4,)
    info = json.loads(paths[0].with_suffix(".json").read_text())
    assert info["steps"] == 64 and info["config"]["processes"] == 2
    # processes is how a run runs, not what it learns: the run goes on in one process
    train(_config(tmp_path, processes=1), out, total_steps=96)
    resumed = torch.load(out / CHECKPOINT, weights_only=True)
    assert resumed["env_steps"] == 96
    assert np.all(np.array(resumed["env_state"]["rounds"]) > rounds)


def test_a_run_that_does_not_split_into_its_processes_stops_before_any_starts(tmp_path, capsys):
    from crowdbench.cli import main
    from crowdbench.training.train import train

    config = _config(tmp_path, processes=3)
    with pytest.raises(ConfigError, match="tiny_3.yaml: num_envs 4 is not a multiple of proc"):
        train(config, tmp_path / "run")
    out = str(tmp_path / "run")
    assert main(["train", config, "--out", out, "--processes", "4"]) == 2
    assert "--processes: num_envs 4 / processes 4 = 1 worlds per process" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_advantages_are_normalised_over_every_process_rollout_not_each_its_own():
    from crowdbench.training.rsl import normalised_across

    generator = torch.Generator().manual_seed(3)
    halves = [torch.randn(30, 8, 1, generator=generator) * s + m for s, m in ((1, 0), (4, 3))]
    both = torch.cat(halves, dim=1)
    expected = (both - both.mean()) / (both.std() + 1e-8)  # one process holding both

    def other_half(sums: torch.Tensor, half: torch.Tensor) -> None:
        flat = half.double()
        sums += torch.stack([flat.sum(), flat.square().sum(), torch.tensor(float(half.numel()))])

    got = [
        normalised_across(halves[i], lambda sums, i=i: other_half(sums, halves[1 - i]))
        for i in (0, 1)
    ]
    assert torch.allclose(torch.cat(got, dim=1), expected, atol=1e-5)
    alone = normalised_across(halves[1], lambda sums: None)  # a group of one
    assert torch.allclose(
        alone, (halves[1] - halves[1].mean()) / (halves[1].std() + 1e-8), atol=1e-5
    )


ROLLOUT_FIELDS = ("actions", "rewards", "dones", "values", "actions_log_prob")


def _rollout(config: str) -> tuple[dict, dict]:
    """One process's first rollout of ``config``, as tensors, and its weights before any update."""
    from crowdbench.training.config import load_config
    from crowdbench.training.train import make_runner

    runner, env = make_runner(load_config(config), None)
    alg, obs = runner.alg, env.get_observations()
    with torch.inference_mode():
        for _ in range(alg.storage.num_transitions_per_env):
            obs, rewards, dones, extras = env.step(alg.act(obs))
            alg.process_env_step(obs, rewards, dones, extras)
    st = alg.storage
    rollout = {
        "observations": dict(st.observations.items()),
        "last": dict(obs.items()),  # what the critic bootstraps the returns from
        "state": alg.actor.get_hidden_state(),  # the GRU's, after the last step
        **{key: getattr(st, key) for key in ROLLOUT_FIELDS},
        "distribution_params": list(st.distribution_params),
        "hidden_a": list(st.saved_hidden_state_a),
        "hidden_c": list(st.saved_hidden_state_c),
    }
    return rollout, _weights(runner)


def _weights(runner) -> dict[str, torch.Tensor]:
    actor, critic = runner.alg.actor.state_dict(), runner.alg.critic.state_dict()
    return {f"actor.{k}": v.clone() for k, v in actor.items()} | {
        f"critic.{k}": v.clone() for k, v in critic.items()
    }


def _update_on(config: str, rollout: dict, worlds: list[int], group: Group) -> dict:
    """PPO's update of ``config``'s runner in ``group`` on ``rollout``'s ``worlds``: its weights."""
    from tensordict import TensorDict

    from crowdbench.training.config import load_config
    from crowdbench.training.train import make_runner

    runner, _ = make_runner(load_config(config), None, group=group)
    alg, st, at = runner.alg, runner.alg.storage, torch.tensor(worlds)
    if group.size > 1:
        alg.broadcast_parameters()  # as learning starts (CrowdRunner.learn)
    for key, value in rollout["observations"].items():
        st.observations[key].copy_(value[:, at])
    for key in ROLLOUT_FIELDS:
        getattr(st, key).copy_(rollout[key][:, at])
    st.distribution_params = tuple(p[:, at] for p in rollout["distribution_params"])
    # saved states: [steps, layers, worlds, hidden]
    st.saved_hidden_state_a = [h[:, :, at] for h in rollout["hidden_a"]]
    st.saved_hidden_state_c = [h[:, :, at] for h in rollout["hidden_c"]]
    st.step = st.num_transitions_per_env
    alg.actor.reset(hidden_state=rollout["state"][:, at].clone())
    last = TensorDict({k: v[at] for k, v in rollout["last"].items()}, batch_size=[len(worlds)])
    with torch.inference_mode():
        alg.compute_returns(last)
    alg.update()
    return _weights(runner)


def _update_rank(rank: int, size: int, store, config: str, rollout: str, worlds: list) -> None:
    with worker(rank, size, store) as group:
        _update_on(config, torch.load(rollout, weights_only=True), worlds, group)


@pytest.mark.slow
def test_an_update_in_two_processes_is_one_process_update_of_the_same_rollout(tmp_path):
    # 60 steps, so that episodes end inside the rollout and the update splits trajectories;
    # 2 mini-batches of 2 worlds each. Rank r holds worlds r and r + 2: its first mini-batch is
    # world r, so the two processes' first mini-batch is worlds 0 and 1, as one process's is.
    ppo = {"num_steps_per_env": 60, "learning_rate": 1e-3, "num_mini_batches": 2}
    one, two = (_config(tmp_path, processes=p, ppo=ppo) for p in (1, 2))
    rollout, before = _rollout(one)
    assert rollout["dones"].any()
    path = tmp_path / "rollout.pt"
    torch.save(rollout, path)
    alone = _update_on(one, rollout, [0, 1, 2, 3], SOLO)
    with ranks(_update_rank, 2, (two, str(path), [1, 3])) as group:
        together = _update_on(two, rollout, [0, 2], group)
    assert max((alone[k] - before[k]).abs().max() for k in alone) > 1e-2  # the update moved them
    # the same weights, but for the order of the floating-point sums
    assert all(torch.allclose(together[k], alone[k], rtol=0, atol=1e-6) for k in alone)


def test_a_workers_tally_buffers_its_episodes_as_rsl_rls_logger_does():
    from rsl_rl.utils.logger import Logger

    from crowdbench.training.rsl import EpisodeTally

    logger = Logger(None, {"algorithm": {}}, {}, 3, False, 1, 0, "cpu")
    logger.writer = object()  # rsl-rl buffers only where it writes
    tally = EpisodeTally(3)
    rng = np.random.default_rng(0)
    for _ in range(40):
        rewards = torch.tensor(rng.normal(size=3), dtype=torch.float32)
        dones = torch.tensor(rng.random(3) < 0.2).long()
        extras = {"log": {"Reward/goal": rewards.clone()}}
        logger.process_env_step(rewards, dones, extras)
        tally.add(rewards, dones, extras)
    returns, lengths, steps = tally.pop()
    assert returns == list(logger.rewbuffer) and lengths == list(logger.lenbuffer)
    assert len(returns) > 3  # episodes ended, some in several worlds at once
    assert steps == logger.ep_extras
    assert tally.pop() == ([], [], [])


def _tally_of(rank: int, size: int, store) -> None:
    from crowdbench.training.rsl import EpisodeTally, log_every_rank

    with worker(rank, size, store) as group:
        tally = EpisodeTally(2)
        reward = {"log": {"Reward/goal": torch.tensor([0.5, 0.5])}}
        tally.add(torch.tensor([1.0, 2.0]), torch.tensor([0, 0]), reward)
        tally.add(torch.tensor([3.0, 4.0]), torch.tensor([1, 0]), reward)  # world 0: 4 in 2 steps
        log_every_rank(group, None, tally)


@pytest.mark.slow
def test_rank_0s_console_and_tensorboard_logs_hold_every_ranks_episodes():
    from collections import deque
    from types import SimpleNamespace

    from crowdbench.training.rsl import log_every_rank

    workers = Workers(_tally_of, 2, ())
    group = workers.join_group()
    try:
        own = {"Reward/goal": torch.tensor([0.1])}
        logger = SimpleNamespace(
            writer=object(), rewbuffer=deque([7.0]), lenbuffer=deque([9.0]), ep_extras=[own]
        )
        log_every_rank(group, logger, None)
    finally:
        leave_group(group)
    workers.join(timeout=60)
    assert list(logger.rewbuffer) == [7.0, 4.0] and list(logger.lenbuffer) == [9.0, 2.0]
    assert len(logger.ep_extras) == 3 and logger.ep_extras[0] is own
    assert torch.equal(logger.ep_extras[2]["Reward/goal"], torch.tensor([0.5, 0.5]))
