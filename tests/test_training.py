"""Training: the VecEnv against the PettingZoo env, rewards by hand, a tiny PPO run end to end."""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from conftest import tiny_training_config as _tiny_config

import crowdbench
from crowdbench.config import ConfigError
from crowdbench.reward import curvature_change, reward_terms
from crowdbench.scenario import RewardSpec, resolve_scenario
from crowdbench.sim import CrowdSim
from crowdbench.specs import PUBLISHED_REWARD
from crowdbench.training.vec_env import CrowdVecEnv


def _robot_noise(steps: int, seed: int) -> np.ndarray:
    """Noise added to the robot's heading for its goal: some actions exceed v_max (clipped)."""
    return np.random.default_rng(seed).normal(0.0, 0.5, size=(steps, 2))


def _toward_goal(sim, noise: np.ndarray) -> np.ndarray:
    """1 m/s toward the robot's goal (its start and goal are drawn per episode), plus noise."""
    to_goal = sim.goals[0] - sim.positions[0]
    return to_goal / max(np.linalg.norm(to_goal), 1e-9) + noise


@pytest.mark.parametrize("suite", ["low_density", "high_density"])
def test_vecenv_world_matches_parallel_env(suite):
    """World b of the VecEnv replays episodes b, b + B of the seed as the PettingZoo env does."""
    seed, b, n, steps = 11, 2, 3, 80
    vec = CrowdVecEnv(suite, num_envs=n, seed=seed)
    env = crowdbench.parallel_env(suite)
    env.reset(seed=seed, options={"episode": b})
    noise = _robot_noise(steps, seed)
    others = np.random.default_rng(1).normal(size=(steps, n, 2))
    episodes = 1
    for t in range(steps):
        np.testing.assert_array_equal(vec.sims[b].positions, env.sim.positions)
        np.testing.assert_array_equal(vec.sims[b].goals, env.sim.goals)
        action = _toward_goal(env.sim, noise[t])
        batch = torch.as_tensor(others[t])
        batch[b] = torch.as_tensor(action)
        _, rewards, dones, _ = vec.step(batch)
        _, rew, term, trunc, _ = env.step({"robot_0": action})
        assert float(rewards[b]) == pytest.approx(rew["robot_0"], abs=1e-6)
        assert bool(dones[b]) == (term["robot_0"] or trunc["robot_0"])
        if bool(dones[b]):  # world b moved on to episode b + n: so does the PettingZoo env
            env.reset(seed=seed, options={"episode": b + n * episodes})
            episodes += 1
    np.testing.assert_array_equal(vec.sims[b].positions, env.sim.positions)
    assert episodes >= 2, "the test should cross an episode boundary"


def test_finished_worlds_restart_on_the_next_episode_of_the_scheme():
    spec = resolve_scenario("low_density").replace(world={"time_limit": 1.0})  # 4 steps
    vec = CrowdVecEnv(spec, num_envs=2, seed=5)
    assert vec.max_neighbors == 5  # 20 robot slots capped at the 5 other agents
    for _ in range(4):
        obs, _, dones, extras = vec.step(torch.zeros(2, 2))
    assert dones.tolist() == [1, 1]
    assert extras["time_outs"].tolist() == [True, True]
    assert extras["log"]["Episode/timeout_rate"].tolist() == [1.0, 1.0]
    assert [vec.episode_index(b) for b in range(2)] == [2, 3]  # k = b + B
    fresh = CrowdSim(spec, controlled=[0])
    fresh.reset(5, 3)
    np.testing.assert_array_equal(vec.sims[1].positions, fresh.positions)
    assert obs["neighbor_mask"].shape == (2, 5)
    assert [e.episode for e in vec.pop_episodes()] == [0, 1]
    _, rewards, _, _ = vec.step(torch.tensor([[float("nan"), 0.0], [1e30, -1e30]]))
    assert torch.isfinite(rewards).all()  # non-finite actions stand still, huge ones clip


def test_reward_terms_by_hand():
    spec = dataclasses.replace(PUBLISHED_REWARD, progress=1.0)  # the published terms, c = 1
    # collision, discomfort at d = 0.1, free, goal
    d = np.array([-0.05, 0.1, 0.6, 0.3])
    collided = np.array([True, False, False, False])
    reached = np.array([False, False, False, True])
    prev = np.array([5.0, 5.0, 5.0, 0.4])
    now = np.array([4.9, 5.1, 4.75, 0.2])
    t = reward_terms(spec, d, collided, reached, prev, now, None)
    np.testing.assert_allclose(t["event"], [-0.25, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(t["discomfort"], [0.0, -0.1 + 0.1 / 2, 0.0, 0.0])
    # progress c (dist_prev - dist_now) with c = 1 1/m
    np.testing.assert_allclose(t["progress"], [0.1, -0.1, 0.25, 0.2])
    np.testing.assert_allclose(t["curvature"], 0.0)
    # total: -0.25 + 0.1; -0.05 - 0.1; 0.25; 1 + 0.2
    np.testing.assert_allclose(t["total"], [-0.15, -0.15, 0.25, 1.2])


def test_the_default_reward_is_crowdnavs_scale_by_hand():
    """CrowdNav++: collision -20, goal +10, (d - 0.25) 10 dt within 0.25 m, progress 2/m."""
    d = np.array([-0.05, 0.1, 0.6, 0.3])
    collided = np.array([True, False, False, False])
    reached = np.array([False, False, False, True])
    prev = np.array([5.0, 5.0, 5.0, 0.4])
    now = np.array([4.9, 5.1, 4.75, 0.2])
    t = reward_terms(RewardSpec(), d, collided, reached, prev, now, None)
    np.testing.assert_allclose(t["event"], [-20.0, 0.0, 0.0, 10.0])
    np.testing.assert_allclose(t["discomfort"], [0.0, (0.1 - 0.25) * 10 * 0.25, 0.0, 0.0])
    np.testing.assert_allclose(t["progress"], [0.2, -0.2, 0.5, 0.4])
    np.testing.assert_allclose(t["total"], [-19.8, -0.375 - 0.2, 0.5, 10.4])


def test_curvature_penalty_on_a_zig_zag_by_hand():
    # straight, then a turn: k_0 = 0 (collinear), k_1 through (1,0), (2,0), (2.5,0.5)
    zig = np.array([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.5, 0.5]]])
    # k = 2 |cross| / (d01 d12 d02) with cross = 1 * 0.5 - 0 * 1.5
    k1 = 2 * 0.5 / (1.0 * math.sqrt(0.5) * math.sqrt(2.5))
    np.testing.assert_allclose(curvature_change(zig), [k1])
    p = 1 - math.exp(-k1)  # 0.59 > tau_c = 0.5: penalised
    spec = RewardSpec(w_smooth=0.2)
    zero = np.zeros(1)
    no = np.zeros(1, dtype=bool)
    t = reward_terms(spec, np.full(1, 9.0), no, no, zero, zero, zig)
    np.testing.assert_allclose(t["curvature"], [-0.2 * p])
    # a gentle bend: p below tau_c, no penalty; the base reward never has the term
    gentle = np.array([[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.1]]])
    assert 1 - math.exp(-curvature_change(gentle)[0]) < 0.5
    assert reward_terms(spec, np.full(1, 9.0), no, no, zero, zero, gentle)["curvature"][0] == 0.0
    assert (
        reward_terms(RewardSpec(), np.full(1, 9.0), no, no, zero, zero, zig)["curvature"][0] == 0.0
    )


def test_vecenv_logs_the_curvature_term_of_a_zig_zag():
    """A robot alone, driven along a right-angle turn, gets the hand-computed penalty."""
    spec = resolve_scenario("low_density")
    spec = spec.replace(humans=[{"count": 0}], reward={**spec.to_dict()["reward"], "w_smooth": 0.2})
    vec = CrowdVecEnv(spec, num_envs=1, seed=0)
    assert vec.max_neighbors == 0
    logs = [vec.step(torch.tensor([a]))[3]["log"] for a in ([0.0, 1.0], [0.0, 1.0], [1.0, 0.0])]
    # positions (0,-4), (0,-3.75), (0,-3.5), (0.25,-3.5): k_0 = 0, k_1 = 1 / (0.25 sqrt(2) / 2)
    k1 = 2 * 0.25 * 0.25 / (0.25 * 0.25 * 0.25 * math.sqrt(2))
    p = 1 - math.exp(-k1)
    assert float(logs[2]["Reward/curvature"][0]) == pytest.approx(-0.2 * p, abs=1e-4)
    assert float(logs[1]["Reward/curvature"][0]) == 0.0


def test_unknown_training_key_is_an_error(tmp_path):
    from crowdbench.training.train import load_config

    with pytest.raises(ConfigError, match="tiny.yaml: ppo.lr: unknown key"):
        load_config(_tiny_config(tmp_path, ppo={"lr": 0.1}))


def test_a_key_given_twice_is_an_error_not_the_last_one_silently(tmp_path):
    from crowdbench.training.train import load_config

    path = Path(_tiny_config(tmp_path))
    path.write_text(path.read_text() + "seed: 7\nseed: 8\n")  # _tiny_config has no seed
    with pytest.raises(ConfigError) as info:
        load_config(path)
    line = len(path.read_text().splitlines())
    assert str(info.value) == f"{path}: line {line}: invalid YAML: found duplicate key 'seed'"


def test_a_run_name_must_be_a_plain_file_name(tmp_path):
    from crowdbench.training.train import load_config

    for name in ("../x", "a/b", ".hidden", ""):
        with pytest.raises(ConfigError, match="name: must match"):
            load_config(_tiny_config(tmp_path, name=name))


def test_invalid_checkpoints_are_one_line_errors(tmp_path):
    import torch

    from crowdbench.training.train import CHECKPOINT, train

    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a checkpoint")
    other = tmp_path / "other.pt"
    torch.save({"x": torch.zeros(1)}, other)
    # resume: a state that is not one
    out = tmp_path / "resumed"
    (out / CHECKPOINT).parent.mkdir(parents=True)
    (out / CHECKPOINT).write_bytes(b"\x80\x02 torn")
    with pytest.raises(ConfigError, match="last.pt: not a training checkpoint"):
        train(_tiny_config(tmp_path), out)
    # a warm start from garbage, or from a file that holds no training state
    for bad, why in ((garbage, "not a training checkpoint"), (other, "no 'iter'")):
        with pytest.raises(ConfigError, match=f"init_from: .*{why}"):
            train(_tiny_config(tmp_path, init_from=str(bad)), tmp_path / f"warm_{bad.stem}")
    # exporting a snapshot that is not one, from a run folder
    (tmp_path / "export").mkdir()
    (tmp_path / "export" / "progress.jsonl").write_text("")
    with pytest.raises(ConfigError, match="garbage.pt: not a training checkpoint"):
        train(_tiny_config(tmp_path), tmp_path / "export", export_from=garbage)


def test_tiny_training_run_resumes_and_its_checkpoint_drives_the_robot(tmp_path, capsys):
    from crowdbench.runner import read_results, run_suite
    from crowdbench.training.train import CHECKPOINT, train
    from crowdbench_planners.intention_gru import IntentionGRU

    config = _tiny_config(tmp_path)
    out = tmp_path / "run"
    path = train(config, out)  # 2 iterations of 4 envs x 8 steps
    rows = [json.loads(line) for line in (out / "progress.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in rows] == [0, 1]
    assert rows[-1]["env_steps"] == 64
    assert (out / "curves.png").stat().st_size > 0
    assert any((out / "tb").glob("events.out.tfevents.*"))
    info = json.loads(path.with_suffix(".json").read_text())
    assert info["steps"] == 64 and info["machine"]["cpu_count"] >= 1
    assert info["training_scenario"] == "low_density"
    # run again, the finished run neither trains nor exports: it says so and gives the export
    written = path.stat().st_mtime_ns
    assert train(config, out) == path
    assert path.stat().st_mtime_ns == written
    assert len((out / "progress.jsonl").read_text().splitlines()) == 2
    assert "finished at 64 steps (iteration 2), exported as tiny_low.pt" in capsys.readouterr().out
    # how it runs (processes, threads, printing) is not what it learns: still finished
    (tmp_path / "how").mkdir()
    assert train(_tiny_config(tmp_path / "how", processes=2, print_every=5), out) == path
    assert path.stat().st_mtime_ns == written
    # the training state loads without unpickling code; a longer budget resumes from it
    state = torch.load(out / CHECKPOINT, weights_only=True)
    assert state["iter"] == 2
    rounds = np.array(state["env_state"]["rounds"])
    train(config, out, total_steps=96)
    rows = [json.loads(line) for line in (out / "progress.jsonl").read_text().splitlines()]
    assert [r["iteration"] for r in rows] == [0, 1, 2]
    assert rows[-1]["env_steps"] == 96
    resumed = torch.load(out / CHECKPOINT, weights_only=True)["env_state"]["rounds"]
    assert np.all(np.array(resumed) > rounds)  # the resumed run moved on to fresh episodes
    # snapshots: kept at the first iteration past each multiple of snapshot_steps, resumed too
    snap = tmp_path / "snap"
    train(_tiny_config(tmp_path, snapshot_steps=40), snap)
    assert sorted(p.name for p in (snap / "checkpoints").glob("step_*.pt")) == ["step_64.pt"]
    train(_tiny_config(tmp_path, snapshot_steps=40), snap, total_steps=96)
    kept = sorted(p.name for p in (snap / "checkpoints").glob("step_*.pt"))
    assert kept == ["step_64.pt", "step_96.pt"]
    assert torch.load(snap / "checkpoints" / "step_64.pt", weights_only=True)["iter"] == 2
    # a snapshot exports as the end of a run would, saying which state it is
    snapshot = snap / "checkpoints" / "step_64.pt"
    exported = train(_tiny_config(tmp_path, snapshot_steps=40), snap, export_from=snapshot)
    info = json.loads(exported.with_suffix(".json").read_text())
    assert info["steps"] == 64 and info["exported_from"] == "checkpoints/step_64.pt"
    rows = [json.loads(line) for line in (snap / "progress.jsonl").read_text().splitlines()]
    first_two = sum(r["episodes"] for r in rows[:2])
    assert info["final_training_rates"]["episodes"] == first_two  # rows up to 64 steps only
    assert IntentionGRU(checkpoint=str(exported)).training_scenario == "low_density"
    with pytest.raises(ConfigError, match="no such training state"):
        train(config, snap, export_from=snap / "checkpoints" / "step_1.pt")
    # or by its name alone, found in the run's checkpoints
    again = train(_tiny_config(tmp_path, snapshot_steps=40), snap, export_from="step_64.pt")
    assert json.loads(again.with_suffix(".json").read_text())["exported_from"] == (
        "checkpoints/step_64.pt"
    )
    with pytest.raises(ConfigError, match=r"step_1\.pt: no such training state \(nor "):
        train(config, snap, export_from="step_1.pt")
    # a state of the run's extension (--steps 96) exports with that budget only, so that the
    # JSON's config is the one that made it
    with pytest.raises(ConfigError, match="at 96 steps, past the config's total_steps of 64"):
        train(_tiny_config(tmp_path, snapshot_steps=40), snap, export_from="step_96.pt")
    longer = train(
        _tiny_config(tmp_path, snapshot_steps=40), snap, total_steps=96, export_from="step_96.pt"
    )
    assert json.loads(longer.with_suffix(".json").read_text())["config"]["total_steps"] == 96

    # the exported policy drives the robot of the PettingZoo env ...
    planner = IntentionGRU(checkpoint=str(path))
    assert planner.training_scenario == "low_density"
    env = crowdbench.parallel_env("low_density")
    obs, _ = env.reset(seed=0)
    planner.reset(1, env.sim.dt)
    start = env.sim.positions[0].copy()
    for _ in range(20):
        if not env.agents:
            break
        batch = {k: v[None] for k, v in obs["robot_0"].items()}
        obs, *_ = env.step({"robot_0": planner.act(batch)[0]})
    assert not np.array_equal(env.sim.positions[0], start)
    # ... and in the suite runner, which records its training scenario
    spec = resolve_scenario("low_density").replace(world={"time_limit": 5.0})
    name = f"crowdbench_planners.intention_gru:IntentionGRU:checkpoint={path}"
    results = run_suite(
        spec, [name], tmp_path / "eval", seeds=1, episodes=2, workers=1, progress=False
    )
    records = read_results(results)
    assert len(records) == 2 and {r["training"] for r in records} == {"low_density"}
    # ... and the model config and steps that made it, for the leaderboard's "Trained on"
    assert records[0]["training_run"] == {"model": "tiny", "steps": 96, "init_steps": 0}
    # forked workers run the torch planner too (the parent never builds it: no deadlock)
    results = run_suite(
        spec, [name], tmp_path / "eval2", seeds=1, episodes=4, workers=2, progress=False
    )
    assert len(read_results(results)) == 4


def test_ppo_shares_the_trunk_and_uses_spec_optimizer(tmp_path):
    from crowdbench.training.train import load_config, make_runner

    runner, _ = make_runner(load_config(_tiny_config(tmp_path, total_steps=32)), None)
    alg = runner.alg
    actor_ids = {id(p) for p in alg.actor.parameters()}
    assert not actor_ids & {id(p) for p in alg.critic.parameters()}  # trunk counted once
    group = alg.optimizer.param_groups[0]
    assert isinstance(alg.optimizer, torch.optim.RMSprop)
    assert (group["alpha"], group["eps"], group["lr"]) == (0.99, 1e-5, 1e-3)
    assert len(group["params"]) == len({id(p) for p in group["params"]})
    trunk = {k: v.clone() for k, v in alg.actor.trunk.state_dict().items()}
    calls = []
    encode = alg.actor.trunk.encode
    alg.actor.trunk.encode = lambda *a: calls.append(1) or encode(*a)
    runner.learn(1)
    # rollout: 8 steps, one trunk pass each (+1 for the bootstrap value); update: the critic
    # reuses the actor's pass, so 5 epochs x 2 mini-batches x (1 call per slot-count bucket)
    assert len(calls) <= 8 + 1 + 5 * 2 * 4
    changed = [k for k, v in alg.actor.trunk.state_dict().items() if not torch.equal(v, trunk[k])]
    assert changed


def test_a_critic_warm_up_holds_the_actor_then_lets_it_learn(tmp_path):
    from crowdbench.training.train import CHECKPOINT, train

    first = tmp_path / "first"
    train(_tiny_config(tmp_path), first)
    source = torch.load(first / CHECKPOINT, weights_only=True)
    warm = tmp_path / "warm"  # 4 envs x 8 steps an iteration: two held, then two free
    config = _tiny_config(
        tmp_path, total_steps=128, critic_warmup_steps=64, snapshot_steps=64,
        init_from=str(first / CHECKPOINT),
    )  # fmt: skip
    train(config, warm)
    held = torch.load(warm / "checkpoints" / "step_64.pt", weights_only=True)
    free = torch.load(warm / CHECKPOINT, weights_only=True)
    for key, value in source["actor_state_dict"].items():  # trunk, action head, std
        assert torch.equal(held["actor_state_dict"][key], value), key
    moved = [k for k, v in source["critic_state_dict"].items()
             if not torch.equal(held["critic_state_dict"][k], v)]  # fmt: skip
    assert moved  # the critic's head learned while the actor was held
    assert any(
        not torch.equal(free["actor_state_dict"][k], v) for k, v in held["actor_state_dict"].items()
    )  # and the actor learns after the warm-up
    rows = [json.loads(line) for line in (warm / "progress.jsonl").read_text().splitlines()]
    assert [r.get("actor_held", False) for r in rows] == [True, True, False, False]
    # a held update gives the actor's parameters back their gradients afterwards
    from crowdbench.training.train import load_config, make_runner

    runner, _ = make_runner(load_config(_tiny_config(tmp_path, total_steps=32)), None)
    runner.alg.actor_frozen = True
    before = {k: v.clone() for k, v in runner.alg.actor.state_dict().items()}
    runner.learn(1)
    assert all(torch.equal(v, before[k]) for k, v in runner.alg.actor.state_dict().items())
    assert all(p.requires_grad for p in runner.alg.actor.parameters())


def test_a_run_can_start_from_another_runs_weights(tmp_path):
    from crowdbench.training.train import CHECKPOINT, init_steps, train, warm_start_origin

    first = tmp_path / "first"
    train(_tiny_config(tmp_path), first)
    source = torch.load(first / CHECKPOINT, weights_only=True)
    second = tmp_path / "second"
    config = _tiny_config(tmp_path, total_steps=32, init_from=str(first / CHECKPOINT))
    path = train(config, second)
    info = json.loads(path.with_suffix(".json").read_text())
    assert info["init_from"] == str(first / CHECKPOINT) and info["init_steps"] == 64
    assert info["init_scenario"] == "low_density"  # the suite of the run it started from
    # a chain: a third run from the second's state counts both runs' steps
    third = tmp_path / "third"
    train(_tiny_config(tmp_path, total_steps=32, init_from=str(second / CHECKPOINT)), third)
    assert json.loads((third / "init_from.json").read_text())["init_steps"] == 32 + 64
    # a record from before warm starts named the suite is completed for the export alone
    (third / "init_from.json").write_text(
        json.dumps({"init_from": str(second / CHECKPOINT), "init_steps": 32})
    )
    assert init_steps(third) == 32  # the schedule counts as it did
    origin = warm_start_origin(third)
    assert origin is not None and origin["init_steps"] == 96
    assert origin["init_scenario"] == "low_density"
    assert info["steps"] == 32  # its own steps only; the warm start's are recorded apart
    rows = [json.loads(line) for line in (second / "progress.jsonl").read_text().splitlines()]
    assert rows[0]["iteration"] == 0
    # after one iteration at lr 1e-3 the weights are near the source's, not a fresh init
    after = torch.load(second / CHECKPOINT, weights_only=True)["actor_state_dict"]
    name = next(k for k in after if k.endswith("weight"))
    fresh_gap = (after[name] - source["actor_state_dict"][name]).abs().max()
    assert fresh_gap < 0.05


def test_update_threads_apply_to_the_update_alone(tmp_path, monkeypatch):
    from rsl_rl.algorithms import PPO

    from crowdbench.training.train import load_config, make_runner

    cfg = load_config(_tiny_config(tmp_path, total_steps=32, torch_threads=1, update_threads=2))
    runner, _ = make_runner(cfg, None)
    seen = []
    update = PPO.update

    def spy(alg):
        seen.append(torch.get_num_threads())
        return update(alg)

    monkeypatch.setattr(PPO, "update", spy)  # rsl-rl's update, which CrowdPPO wraps
    runner.learn(1)
    assert seen == [2]
    assert torch.get_num_threads() == 1  # the rollout's setting, restored


def test_evaluate_snapshots_scores_every_state_of_a_run(tmp_path, monkeypatch, capsys):
    import runpy

    from crowdbench.training.train import train

    config = _tiny_config(tmp_path, snapshot_steps=32)
    train(config, tmp_path / "run")  # snapshots at 32 and 64 steps, and last.pt
    script = Path(__file__).resolve().parents[1] / "training" / "evaluate_snapshots.py"
    argv = [str(script), config, "--out", str(tmp_path / "run"), "--episodes", "2"]
    monkeypatch.setattr(sys, "argv", argv)
    runpy.run_path(str(script), run_name="__main__")
    lines = capsys.readouterr().out.splitlines()
    rows = [line.split() for line in lines if line.endswith(".pt", 0, line.find(" "))]
    assert [r[:2] for r in rows] == [["step_32.pt", "32"], ["step_64.pt", "64"], ["last.pt", "64"]]
    # last.pt is the final snapshot again: named, not played twice
    assert rows[2][2:] == ["(the", "state", "of", "step_64.pt)"]
    for r in rows[:2]:  # success + collision + timeout of the 2 episodes, then M_cdr and F
        assert sum(float(x.rstrip("%")) for x in r[2:5]) == 100.0
        m_cdr, f = float(r[5]), float(r[6])
        assert (0.0 <= m_cdr <= 1.0 or m_cdr != m_cdr) and 0.0 <= f <= 1.0

    # --state: the named finalist alone, on more episodes, with its path statistics
    monkeypatch.setattr(sys, "argv", [*argv[:-1], "3", "--state", "step_64.pt", "--paths"])
    runpy.run_path(str(script), run_name="__main__")
    lines = capsys.readouterr().out.splitlines()
    assert sum("steps/episode" in line and "m/s" in line for line in lines) == 1
    scored_states = [line.split()[:2] for line in lines if line.startswith("step_")]
    assert scored_states == [["step_64.pt", "64"]]
    monkeypatch.setattr(sys, "argv", [*argv, "--state", "step_99.pt"])
    with pytest.raises(SystemExit):
        runpy.run_path(str(script), run_name="__main__")
    assert "no state step_99.pt" in capsys.readouterr().err

    # --policy: an exported policy (the run's own tiny_low.pt here) on the same episodes,
    # its steps read from the JSON beside it
    policy = tmp_path / "run" / "tiny_low.pt"
    monkeypatch.setattr(sys, "argv", [*argv, "--state", "last.pt", "--policy", str(policy)])
    runpy.run_path(str(script), run_name="__main__")
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[:2] for line in lines if ".pt " in line] == [
        ["last.pt", "64"],
        ["tiny_low.pt", "64"],
    ]
    monkeypatch.setattr(sys, "argv", [*argv, "--policies-only", "--policy", str(policy)])
    runpy.run_path(str(script), run_name="__main__")  # the policy alone, no state of the run
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[:2] for line in lines if ".pt " in line] == [["tiny_low.pt", "64"]]
    monkeypatch.setattr(sys, "argv", [*argv, "--policies-only"])
    with pytest.raises(SystemExit):
        runpy.run_path(str(script), run_name="__main__")
    assert "--policies-only takes --policy FILE" in capsys.readouterr().err
    logged = [json.loads(line) for line in (tmp_path / "run" / "evaluations.jsonl").open()]
    assert [r["state"] for r in logged[-3:]] == ["last.pt", "tiny_low.pt", "tiny_low.pt"]
    assert logged[-1]["episodes"] == 2
    # the same policy as last.pt, the same episodes
    assert logged[-1]["F"] == logged[-2]["F"] == logged[-3]["F"]
    parts = ("F_saf", "F_suc", "F_comf", "F_traj", "F_effic")  # and what F is made of
    weights = (0.40, 0.25, 0.15, 0.12, 0.08)  # SPEC 4's
    line = logged[-1]
    assert line["M_dr"] >= 0 and (line["M_md"] >= 0 or math.isnan(line["M_md"]))
    assert all(0 <= line[k] <= 1 for k in parts)  # never nan: scoring's rules for the undefined
    assert sum(w * line[k] for w, k in zip(weights, parts, strict=True)) == pytest.approx(line["F"])

    # --seeds: a line per seed, then the mean of the seeds' F (a board's arithmetic) and the
    # pooled episodes' F; each seed logged apart, the first seed's as the one-seed run's
    monkeypatch.setattr(sys, "argv", [*argv, "--state", "last.pt", "--seeds", "2"])
    runpy.run_path(str(script), run_name="__main__")
    lines = capsys.readouterr().out.splitlines()
    per_seed = [line for line in lines if line.startswith("last.pt (seed ")]
    assert [line.split()[2] for line in per_seed] == ["500)", "501)"]
    (summary,) = [line for line in lines if line.startswith("last.pt (all)")]
    fs = [float(line.split()[-1]) for line in per_seed]
    mean = float(summary.split("F mean of seeds ")[1].split()[0])
    assert mean == pytest.approx(sum(fs) / 2, abs=1e-3) and "pooled" in summary
    logged = [json.loads(line) for line in (tmp_path / "run" / "evaluations.jsonl").open()]
    assert [(r["seed"], r["seeds"], r["episodes"]) for r in logged[-2:]] == [
        (500, [500, 501], 2), (501, [500, 501], 2),
    ]  # fmt: skip
    assert logged[-2]["F"] == logged[-3]["F"]  # seed 500: the one-seed run's episodes again
    monkeypatch.setattr(sys, "argv", [*argv, "--seeds", "0"])
    with pytest.raises(SystemExit):
        runpy.run_path(str(script), run_name="__main__")
    assert "--seeds and --episodes must be at least 1" in capsys.readouterr().err


def test_path_statistics_tell_a_straight_path_from_a_kinked_or_creeping_one():
    import runpy

    script = Path(__file__).resolve().parents[1] / "training" / "evaluate_snapshots.py"
    path_statistics = runpy.run_path(str(script))["path_statistics"]
    straight = {"positions": [[0.0, 0.25 * i] for i in range(9)]}  # 8 steps at 1 m/s
    kinked = {"positions": [[0.1 * (i >= 4), 0.25 * i] for i in range(9)]}  # one 0.1 m jog
    creeping = {"positions": [[0.0, 0.05 * i] for i in range(9)]}  # 0.2 m/s
    alone = path_statistics([straight], dt=0.25)
    assert math.isnan(alone.pop("cdr_swerve")) and math.isnan(alone.pop("cdr_slow"))
    assert alone == {
        "steps": 8.0, "speed": pytest.approx(1.0), "slow": 0.0, "penalised": 0.0,
        "curvature_return": 0.0, "swerve": 0.0,
    }  # fmt: skip
    got = path_statistics([straight, kinked, creeping], dt=0.25)
    # the jog bends two triples by k = 2 |cross| / (d01 d12 d02) each: of the kinked path's
    # six four-point windows, the two where k jumps (0 -> k, k -> 0) pass tau_c
    k = 0.05 / (0.25 * math.hypot(0.1, 0.25) * math.hypot(0.1, 0.5))
    p = 1 - math.exp(-k)
    assert p > 0.5
    assert got["slow"] == pytest.approx(1 / 3) and got["penalised"] == pytest.approx(1 / 9)
    assert got["curvature_return"] == pytest.approx(-0.2 * 2 * p / 3)
    assert got["speed"] == pytest.approx((1 + (7 + math.hypot(0.4, 1)) / 8 + 0.2) / 3)
    # the jog turns the heading by atan(0.1 / 0.25) = 21.8 deg and back: two of seven turns
    assert got["swerve"] == pytest.approx(2 / 7 / 3)
    assert got["cdr_swerve"] == 1.0 and got["cdr_slow"] == 0.0
    # the same jog scaled by 0.2, at 0.2 m/s: the same turns, five times the curvature
    creeping_kinked = {"positions": [[0.02 * (i >= 4), 0.05 * i] for i in range(9)]}
    both = path_statistics([kinked, creeping_kinked], dt=0.25)
    assert both["swerve"] == pytest.approx(2 / 7)
    assert both["cdr_swerve"] == 1.0 and both["cdr_slow"] == 0.5  # two windows of four
    short = {"positions": [[0.0, 0.0], [0.0, 0.25], [0.0, 0.5]]}  # a collision at step 2
    assert path_statistics([short], dt=0.25)["penalised"] == 0.0


_TRAINING = Path(__file__).resolve().parents[1] / "training"
TRAINING_CONFIGS = sorted(
    p
    for p in [*_TRAINING.glob("*.yaml"), *_TRAINING.glob("probes/*.yaml")]
    if p.name != "lineages.yaml"  # the chains of runs (tests/test_lineage.py), not a config
)


@pytest.mark.parametrize("path", TRAINING_CONFIGS, ids=lambda p: p.stem)
def test_every_training_config_loads(path):
    from crowdbench.training.train import load_config, training_scenario

    cfg = load_config(path)
    assert cfg.name and training_scenario(cfg).name in ("low_density", "high_density")


def test_a_planner_without_a_learner_cannot_be_trained():
    from crowdbench.training.learner import learner_of

    with pytest.raises(ConfigError, match="'orca' cannot be trained"):
        learner_of("orca")
    with pytest.raises(ConfigError, match="planner:"):
        learner_of("no_such_planner")
    assert learner_of("intention_gru_traj") is learner_of("intention_gru")


def test_without_a_learner_the_vecenv_emits_every_observation_array():
    from crowdbench_planners.intention_gru.model import policy_inputs

    raw = CrowdVecEnv("high_density", num_envs=2, seed=3)
    adapted = CrowdVecEnv("high_density", num_envs=2, seed=3, inputs=policy_inputs)
    obs = raw.get_observations()
    k = raw.max_neighbors
    assert {"position", "goal", "velocity", "neighbor_position", "neighbor_mask"} <= set(obs.keys())
    assert obs["neighbor_position"].shape == (2, k, 2)
    assert all(obs[key].dtype == torch.float32 for key in obs.keys())
    got = adapted.get_observations()
    assert list(got.keys()) == ["robot", "neighbor_position", "neighbor_velocity", "neighbor_mask"]
    torch.testing.assert_close(got["neighbor_position"], obs["neighbor_position"])


def test_a_state_of_weights_alone_loads_for_evaluation_and_warm_starts(tmp_path):
    """What training/resume.py keeps of a snapshot: no optimizer; the rest as the full state."""
    from crowdbench.training.train import CHECKPOINT, load_config, load_state, train

    run = tmp_path / "run"
    config = _tiny_config(tmp_path)
    train(config, run)
    full = torch.load(run / CHECKPOINT, weights_only=True)
    keys = ("iter", "actor_state_dict", "critic_state_dict", "env_steps", "wall_time")
    torch.save({k: full[k] for k in keys}, tmp_path / "weights.pt")
    runner, _ = load_state(load_config(config), tmp_path / "weights.pt")
    assert runner.env_steps == full["env_steps"]
    got = runner.alg.get_policy().state_dict()
    assert all(torch.equal(got[k], v) for k, v in full["actor_state_dict"].items())
    second = tmp_path / "second"
    path = train(
        _tiny_config(tmp_path, total_steps=32, init_from=str(tmp_path / "weights.pt")), second
    )
    assert json.loads(path.with_suffix(".json").read_text())["init_steps"] == 64


def test_a_run_folder_resumes_only_under_its_own_config(tmp_path):
    """A folder holding another config's run is refused, not silently continued."""
    from crowdbench.training.train import train

    run = tmp_path / "run"
    train(_tiny_config(tmp_path), run)
    with pytest.raises(ConfigError, match="another config .*differs in reward"):
        train(_tiny_config(tmp_path, reward={"w_smooth": 0.2}), run)
    # how long it runs may change: 64 -> 96 steps goes on from the state
    path = train(_tiny_config(tmp_path, total_steps=96), run)
    assert json.loads(path.with_suffix(".json").read_text())["steps"] == 96


def test_a_later_learning_rate_change_resumes_and_takes_effect(tmp_path):
    """A rate change added mid-run resumes when it leaves the steps trained so far as they
    were; one that would have changed them is refused. The optimizer runs at the new rate."""
    from crowdbench.training.config import learning_rate_at
    from crowdbench.training.train import AMENDED, train

    ppo = {"num_steps_per_env": 8, "learning_rate": 1e-3}
    run = tmp_path / "run"
    train(_tiny_config(tmp_path, ppo=ppo), run)  # 64 steps at 1e-3
    past = {**ppo, "learning_rate_steps": {32: 1e-4}}  # would have changed steps 32-64
    with pytest.raises(ConfigError, match="another config .*differs in ppo"):
        train(_tiny_config(tmp_path, ppo=past, total_steps=96), run)
    later = {**ppo, "learning_rate_steps": {64: 1e-4}}
    path = train(_tiny_config(tmp_path, ppo=later, total_steps=96), run)
    state = torch.load(run / "checkpoints" / "last.pt", weights_only=True)
    assert [g["lr"] for g in state["optimizer_state_dict"]["param_groups"]] == [1e-4]
    amended = [json.loads(line) for line in (run / AMENDED).read_text().splitlines()]
    assert amended == [{"steps": 64, "learning_rate_steps": {"64": 1e-4}, "before": {}}]
    info = json.loads(path.with_suffix(".json").read_text())
    assert info["amended"] == amended and info["steps"] == 96
    # the amended config is the folder's now: it resumes under it without a new record
    train(_tiny_config(tmp_path, ppo=later, total_steps=128), run)
    assert len((run / AMENDED).read_text().splitlines()) == 1
    assert learning_rate_at(later, 63) == 1e-3 and learning_rate_at(later, 64) == 1e-4


def test_an_adaptive_schedule_keeps_the_rate_it_reaches(tmp_path):
    """rsl-rl's KL schedule moves the rate in each update; training neither sets it back to
    the config's between iterations nor when the run resumes."""
    from crowdbench.training.train import train

    # a KL target no update can meet: every mini-batch divides the rate by 1.5, down to 1e-5
    ppo = {"num_steps_per_env": 8, "learning_rate": 1e-3, "schedule": "adaptive"}
    ppo["desired_kl"] = 1e-12
    run = tmp_path / "run"

    def saved_rate() -> float:
        state = torch.load(run / "checkpoints" / "last.pt", weights_only=True)
        (group,) = state["optimizer_state_dict"]["param_groups"]
        return float(group["lr"])

    train(_tiny_config(tmp_path, ppo=ppo), run)
    first = saved_rate()
    assert first < 1e-3 / 1.5
    logged = [json.loads(line)["learning_rate"] for line in (run / "progress.jsonl").open()]
    assert logged[-1] == first and logged[0] < 1e-3  # each iteration's, as the update left it
    train(_tiny_config(tmp_path, ppo=ppo, total_steps=128), run)  # resumed: lower still
    assert saved_rate() < first or saved_rate() == pytest.approx(1e-5)


def test_learning_rate_steps_are_checked(tmp_path):
    from crowdbench.training.train import load_config

    for bad, why in (({0: 1e-4}, "steps >= 1"), ({10: -1.0}, "rate > 0")):
        ppo = {"learning_rate_steps": bad}
        with pytest.raises(ConfigError, match=f"tiny.yaml: ppo: learning_rate_steps: .*{why}"):
            load_config(_tiny_config(tmp_path, ppo=ppo))
    ppo = {"learning_rate_steps": {10: 1e-4}, "schedule": "adaptive"}
    with pytest.raises(ConfigError, match="needs schedule: fixed"):
        load_config(_tiny_config(tmp_path, ppo=ppo))


def test_a_run_can_start_from_a_shipped_policy(tmp_path):
    """init_from a policy checkpoint (NAME.pt): the actor is the policy's, the critic fresh."""
    from crowdbench.training.train import load_config, make_runner, train
    from crowdbench_planners.intention_gru.model import load_policy

    exported = train(_tiny_config(tmp_path), tmp_path / "first")  # first/tiny_low.pt
    policy, _ = load_policy(exported)
    # to_policy reversed: the actor loaded from the policy gives back the same policy
    runner, _ = make_runner(load_config(_tiny_config(tmp_path)), None)
    runner.alg.actor.from_policy(policy)
    again = runner.alg.actor.to_policy().state_dict()
    assert all(torch.equal(again[k], v) for k, v in policy.state_dict().items())
    with pytest.raises(ValueError, match="critic"):
        runner.alg.critic.from_policy(policy)
    second = tmp_path / "second"
    path = train(_tiny_config(tmp_path, total_steps=32, init_from=str(exported)), second)
    origin = json.loads((second / "init_from.json").read_text())
    assert origin == {
        "init_from": str(exported),
        "init_steps": 64,
        "init_scenario": "low_density",
        "init_critic": "fresh",
    }
    info = json.loads(path.with_suffix(".json").read_text())
    assert info["init_steps"] == 64 and info["init_critic"] == "fresh"
    # a policy of another size does not fit, and says so in one line
    from crowdbench_planners.intention_gru.model import (
        IntentionGRUPolicy,
        load_model_config,
        save_policy,
    )

    wide = save_policy(IntentionGRUPolicy(load_model_config("cpu")), tmp_path / "wide.pt", {})
    with pytest.raises(ConfigError, match="init_from: .*wide.pt: does not fit this run's model"):
        train(_tiny_config(tmp_path, init_from=str(wide)), tmp_path / "wide_run")
    # after one iteration at lr 1e-3 the actor is near the policy's weights
    after = torch.load(second / "checkpoints" / "last.pt", weights_only=True)["actor_state_dict"]
    name = next(k for k in after if k.startswith("trunk.") and k.endswith("weight"))
    assert (after[name] - policy.state_dict()[name]).abs().max() < 0.05


def test_warm_start_std_replaces_the_sources_std_and_is_learned_from_there(tmp_path, capsys):
    """warm_start_std: the policy, trunk and head as the source's, the std the config's."""
    from crowdbench.training.train import CHECKPOINT, load_config, load_state, train
    from crowdbench_planners.intention_gru.model import load_policy

    exported = train(_tiny_config(tmp_path), tmp_path / "first")
    source, _ = load_policy(exported)
    ppo = {"num_steps_per_env": 8, "learning_rate": 1e-9}  # one update that moves nothing
    config = _tiny_config(
        tmp_path, total_steps=32, init_from=str(exported), warm_start_std=0.05, ppo=ppo
    )
    train(config, tmp_path / "second")
    assert "-> 0.05 m/s (warm_start_std)" in capsys.readouterr().out
    runner, _ = load_state(load_config(config), tmp_path / "second" / CHECKPOINT)
    policy = runner.alg.actor.to_policy().state_dict()
    torch.testing.assert_close(policy["log_std"].exp(), torch.full((2,), 0.05), rtol=1e-5, atol=0)
    for key, value in source.state_dict().items():
        if key != "log_std":
            torch.testing.assert_close(policy[key], value, rtol=0, atol=1e-6)
    assert not torch.allclose(source.state_dict()["log_std"].exp(), torch.full((2,), 0.05))
    assert runner.alg.actor.distribution.log_std_param.requires_grad  # still learned
    # a run from scratch has init_std: the key is refused there, and must be positive
    with pytest.raises(ConfigError, match="warm_start_std needs init_from"):
        load_config(_tiny_config(tmp_path, warm_start_std=0.05))
    with pytest.raises(ConfigError, match="warm_start_std: must be > 0.0 m/s"):
        load_config(_tiny_config(tmp_path, init_from=str(exported), warm_start_std=0.0))


def test_min_std_floors_the_std_sampled_from_and_exported_and_is_absent_by_default(tmp_path):
    """min_std: rsl-rl's std_range on the actor; the std it samples with never below it."""
    from crowdbench.training.config import rsl_config
    from crowdbench.training.train import CHECKPOINT, load_config, load_state, train

    plain = rsl_config(load_config(_tiny_config(tmp_path)))["actor"]["distribution_cfg"]
    assert "std_range" not in plain  # runs without the key build the actor as before
    config = _tiny_config(tmp_path, min_std=1.5)  # TINY starts at init_std 1.0 m/s
    floored = rsl_config(load_config(config))["actor"]["distribution_cfg"]
    assert floored == {**plain, "std_range": [1.5, 1.0e6]}
    out = tmp_path / "run"
    train(config, out)
    rows = [json.loads(line) for line in (out / "progress.jsonl").read_text().splitlines()]
    assert rows and all(r["action_std"] == pytest.approx([1.5, 1.5]) for r in rows)
    runner, _ = load_state(load_config(config), out / CHECKPOINT)
    dist = runner.alg.actor.distribution
    # the parameter is under the floor (a clamp passes it no gradient); what is sampled is not
    torch.testing.assert_close(dist.log_std_param.exp(), torch.ones(2), rtol=1e-6, atol=0)
    exported = runner.alg.actor.to_policy().state_dict()["log_std"].exp()
    torch.testing.assert_close(exported, torch.full((2,), 1.5), rtol=1e-6, atol=0)
    with pytest.raises(ConfigError, match="min_std: must be > 0.0 m/s"):
        load_config(_tiny_config(tmp_path, min_std=0.0))
    source = train(_tiny_config(tmp_path), tmp_path / "source")
    with pytest.raises(ConfigError, match="warm_start_std 0.1 m/s is below min_std 0.2 m/s"):
        load_config(_tiny_config(tmp_path, init_from=str(source), warm_start_std=0.1, min_std=0.2))


def test_a_resumed_runs_console_counts_on_from_the_run(tmp_path, capsys):
    """rsl-rl's block says the run's steps after a resume, not the session's."""
    import re

    from crowdbench.training.train import train

    out = tmp_path / "run"
    train(_tiny_config(tmp_path, print_every=1), out)
    capsys.readouterr()
    train(_tiny_config(tmp_path, print_every=1), out, total_steps=96)
    said = capsys.readouterr().out
    assert re.search(r"Total steps:\s+96\b", said), said[-2000:]
    assert not re.search(r"Total steps:\s+32\b", said)
    # and the folder's config.yaml says what the run is now trained to
    assert yaml.safe_load((out / "config.yaml").read_text())["total_steps"] == 96
