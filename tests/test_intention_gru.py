"""The IntentionGRU network, its rsl-rl wrapper, checkpoints, the planner and ONNX export."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
import yaml
from conftest import TINY_MODEL as TINY
from rsl_rl.utils import split_and_pad_trajectories
from tensordict import TensorDict

from crowdbench.config import ConfigError
from crowdbench.registry import make_planner
from crowdbench_planners.intention_gru import IntentionGRU, IntentionGRUTraj
from crowdbench_planners.intention_gru.model import (
    INPUT_KEYS,
    ROBOT_FEATURES,
    IntentionGRUPolicy,
    count_parameters,
    load_model_config,
    load_policy,
    make_head,
    policy_inputs,
    robot_features,
    save_policy,
)


def random_inputs(n: int, k: int, visible: list[int], seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    mask = torch.zeros(n, k)
    for i, v in enumerate(visible):
        mask[i, :v] = 1.0
    pos = torch.randn(n, k, 2, generator=g) * 3 * mask[..., None]
    vel = torch.randn(n, k, 2, generator=g) * mask[..., None]
    return {
        "robot": torch.randn(n, ROBOT_FEATURES, generator=g),
        "neighbor_position": pos,
        "neighbor_velocity": vel,
        "neighbor_mask": mask,
    }


def test_published_size_is_crowdnav_pp():
    cfg = load_model_config("published")
    policy = IntentionGRUPolicy(cfg)
    critic_head = make_head(cfg.gru_output, cfg.head_hidden, 1, 1.0)
    total = count_parameters(policy) + count_parameters(critic_head)
    assert 1.6e6 < total < 1.8e6
    cpu = load_model_config("cpu")
    assert 60e3 < count_parameters(IntentionGRUPolicy(cpu)) < 100e3


def test_unknown_model_key_names_the_key(tmp_path):
    bad = tmp_path / "m.yaml"
    bad.write_text("name: x\nattn_width: 3\n")
    with pytest.raises(ValueError, match="attn_width"):
        load_model_config(bad)
    bad.write_text("name: x\nattn_dim: 32\nattn_dim: 64\n")
    with pytest.raises(ConfigError, match="line 3: invalid YAML: found duplicate key 'attn_dim'"):
        load_model_config(bad)
    bad.write_text("name: [x\n")
    with pytest.raises(ConfigError, match="m.yaml: line .*: invalid YAML"):
        load_model_config(bad)


def test_robot_features_by_hand():
    obs = {
        "position": np.array([[1.0, 2.0]], np.float32),
        "goal": np.array([[4.0, 6.0]], np.float32),
        "velocity": np.array([[0.5, -0.5]], np.float32),
        "radius": np.array([[0.3]], np.float32),
        "v_max": np.array([[1.0]], np.float32),
    }
    np.testing.assert_allclose(
        robot_features(obs)[0], [1, 2, 3, 4, 5, 0.5, -0.5, 0.3, 1.0], rtol=1e-6
    )


def test_output_does_not_depend_on_slot_count():
    """Empty slots change nothing: a model trained with K slots runs with any K."""
    torch.manual_seed(0)
    policy = IntentionGRUPolicy(load_model_config(TINY)).eval()
    small = random_inputs(3, 5, [5, 2, 0])
    big = {k: v.clone() for k, v in small.items()}
    for key in ("neighbor_position", "neighbor_velocity"):
        big[key] = torch.cat([small[key], torch.randn(3, 15, 2)], dim=1)  # garbage in empty slots
    big["neighbor_mask"] = torch.cat([small["neighbor_mask"], torch.zeros(3, 15)], dim=1)
    h = torch.zeros(3, 8)
    with torch.no_grad():
        a1, h1 = policy(*(small[k] for k in INPUT_KEYS), h)
        a2, h2 = policy(*(big[k] for k in INPUT_KEYS), h)
        # K = 0: nobody sensed, the dummy edge only, same as row 2 above
        empty = {
            k: (v[2:, :0] if v.dim() > 2 or k == "neighbor_mask" else v[2:])
            for k, v in small.items()
        }
        a3, _ = policy(*(empty[k] for k in INPUT_KEYS), h[2:])
    torch.testing.assert_close(a1, a2, atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(h1, h2, atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(a1[2:], a3, atol=1e-6, rtol=1e-5)


def test_update_path_matches_rollout_path():
    """rsl-rl's padded trajectories give the features the step-by-step rollout gave."""
    from crowdbench_planners.intention_gru.training import IntentionGRUModel

    torch.manual_seed(1)
    t_len, n, k = 6, 3, 4
    steps = [random_inputs(n, k, [4, 1, 0], seed=s) for s in range(t_len)]
    obs = [TensorDict(s, batch_size=[n]) for s in steps]
    groups = {"actor": list(INPUT_KEYS)}
    dist = {"class_name": "rsl_rl.modules.distribution:GaussianDistribution", "std_type": "log"}
    model = IntentionGRUModel(obs[0], groups, "actor", 2, model=TINY, distribution_cfg=dist)
    dones = torch.zeros(t_len, n, 1, dtype=torch.long)
    dones[2, 0] = 1
    dones[4, 1] = 1
    rollout = []
    with torch.no_grad():
        for t in range(t_len):
            rollout.append(model(obs[t]))
            model.reset(dones[t, :, 0])
        stacked = torch.stack(obs)  # [T, N]
        padded, masks = split_and_pad_trajectories(stacked, dones)
        h0 = torch.zeros(1, masks.shape[1], 8)  # every trajectory starts from a zero state
        batch = model(padded, masks=masks, hidden_state=h0)
    torch.testing.assert_close(batch, torch.stack(rollout), atol=1e-6, rtol=1e-5)


def test_checkpoint_round_trip(tmp_path):
    torch.manual_seed(2)
    policy = IntentionGRUPolicy(load_model_config(TINY)).eval()
    path = save_policy(policy, tmp_path / "p.pt", {"training_scenario": "low_density", "steps": 5})
    blob = torch.load(path, weights_only=True)  # plain tensors and numbers only
    assert blob["meta"]["steps"] == 5
    loaded, meta = load_policy(path)
    assert meta["training_scenario"] == "low_density"
    x = random_inputs(2, 3, [3, 1])
    h = torch.randn(2, 8)
    with torch.no_grad():
        torch.testing.assert_close(
            policy(*(x[k] for k in INPUT_KEYS), h), loaded(*(x[k] for k in INPUT_KEYS), h)
        )


def test_missing_checkpoint_fails_clearly(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.pt"):
        IntentionGRU(checkpoint=str(tmp_path / "nowhere.pt"))
    assert IntentionGRUTraj.shipped_checkpoint("low").name == "intention_gru_traj_low.pt"
    if not IntentionGRU.shipped_checkpoint("high").exists():
        with pytest.raises(FileNotFoundError, match="intention_gru_high.pt"):
            IntentionGRU()


def _obs_rows(n: int, k: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    mask = np.zeros((n, k), np.float32)
    mask[:, : k // 2] = 1
    return {
        "position": rng.normal(size=(n, 2)).astype(np.float32),
        "velocity": rng.normal(size=(n, 2)).astype(np.float32),
        "goal": np.tile(np.float32([0.0, 4.0]), (n, 1)),
        "v_max": np.ones((n, 1), np.float32),
        "heading": np.zeros((n, 1), np.float32),
        "radius": np.full((n, 1), 0.3, np.float32),
        "neighbor_position": (rng.normal(size=(n, k, 2)) * mask[..., None]).astype(np.float32),
        "neighbor_velocity": (rng.normal(size=(n, k, 2)) * mask[..., None]).astype(np.float32),
        "neighbor_radius": np.full((n, k), 0.3, np.float32) * mask,
        "neighbor_mask": mask,
    }


@pytest.fixture
def tiny_checkpoint(tmp_path):
    torch.manual_seed(3)
    policy = IntentionGRUPolicy(load_model_config(TINY)).eval()
    return save_policy(policy, tmp_path / "tiny.pt", {"training_scenario": "low_density"})


def test_planner_keeps_state_per_row_and_forgets_on_reset(tiny_checkpoint):
    planner = IntentionGRU(checkpoint=str(tiny_checkpoint))
    assert planner.training_scenario == "low_density"
    obs = [_obs_rows(2, 6, s) for s in range(3)]
    planner.reset(2, 0.25)
    first = planner.act(obs[0])
    second = planner.act(obs[1])
    planner.reset_agents(np.array([0]))
    third = planner.act(obs[0])
    # row 0 restarted: it acts as at an episode start; row 1 carried its state on
    np.testing.assert_allclose(third[0], first[0], atol=1e-6)
    assert not np.allclose(third[1], first[1])
    # the same rows alone, one at a time, give the same answers (no cross-row leakage)
    solo = IntentionGRU(checkpoint=str(tiny_checkpoint))
    solo.reset(1, 0.25)
    one = {k: v[1:] for k, v in obs[0].items()}
    np.testing.assert_allclose(solo.act(one)[0], first[1], atol=1e-6)
    np.testing.assert_allclose(
        solo.act({k: v[1:] for k, v in obs[1].items()})[0], second[1], atol=1e-6
    )


def test_onnx_matches_torch(tiny_checkpoint, tmp_path):
    ort = pytest.importorskip("onnxruntime")
    from crowdbench.training.export import export_onnx

    path = export_onnx(tiny_checkpoint, tmp_path / "tiny.onnx")
    policy, _ = load_policy(tiny_checkpoint)
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    for n, k in ((1, 3), (4, 7)):
        h_torch = torch.zeros(n, 8)
        h_onnx = np.zeros((n, 8), np.float32)
        for step in range(3):
            x = policy_inputs(_obs_rows(n, k, 10 * n + step))
            with torch.no_grad():
                a_torch, h_torch = policy(
                    *(torch.from_numpy(x[key]) for key in INPUT_KEYS), h_torch
                )
            a_onnx, h_onnx = session.run(None, {**x, "h_in": h_onnx})
            np.testing.assert_allclose(a_onnx, a_torch.numpy(), atol=1e-5, rtol=1e-4)
            np.testing.assert_allclose(h_onnx, h_torch.numpy(), atol=1e-5, rtol=1e-4)
    assert math.isfinite(float(np.abs(a_onnx).sum()))


def test_the_export_command_writes_onnx_with_or_without_the_flag(tiny_checkpoint, tmp_path, capsys):
    pytest.importorskip("onnx")
    from crowdbench.cli import main

    assert main(["export", str(tiny_checkpoint)]) == 0
    assert tiny_checkpoint.with_suffix(".onnx").is_file()
    out = tmp_path / "named.onnx"
    assert main(["export", str(tiny_checkpoint), "--onnx", "--out", str(out)]) == 0
    assert out.is_file() and f"wrote {out}" in capsys.readouterr().out


def test_bad_checkpoint_files_are_one_clear_error(tmp_path):
    import torch

    from crowdbench.config import ConfigError
    from crowdbench_planners.intention_gru.model import load_policy

    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a checkpoint")
    with pytest.raises(ConfigError, match="not a readable torch checkpoint"):
        load_policy(garbage)
    other = tmp_path / "other.pt"
    torch.save({"x": torch.zeros(1)}, other)
    with pytest.raises(ConfigError, match="not an IntentionGRU policy checkpoint"):
        load_policy(other)
    with pytest.raises(FileNotFoundError, match="no such IntentionGRU checkpoint"):
        load_policy(tmp_path / "absent.pt")


SHIPPED = sorted(IntentionGRU.shipped_checkpoint("low").parent.glob("*.pt"))


def test_at_least_one_checkpoint_ships():
    assert SHIPPED, "planners/checkpoints/ holds no trained policy"


def is_cpu_model(model: dict) -> bool:
    """The ``cpu`` model's widths (planners/configs/intention_gru_cpu.yaml), any initial std."""
    configs = IntentionGRU.shipped_checkpoint("low").parent.parent / "configs"
    cpu = yaml.safe_load((configs / "intention_gru_cpu.yaml").read_text())
    loose = ("name", "init_std")
    return {k: v for k, v in model.items() if k not in loose} == {
        k: v for k, v in cpu.items() if k not in loose
    }


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_checkpoint_meets_its_budget_and_reaches_goals(path, tmp_path):
    """Each shipped policy: its provenance, the issue's 1e7-step budget, and its own suite solved.

    The policy is deterministic and episode ``k`` of seed ``s`` is a pure function of
    ``(s, k)``, so these episodes are reproducible: a change to the env that breaks a shipped
    policy shows here.
    """
    import json

    from crowdbench.runner import read_results, run_suite
    from crowdbench.scenario import resolve_scenario

    info = json.loads(path.with_suffix(".json").read_text())
    name, density = path.stem.rsplit("_", 1)
    assert info["planner"] == name and info["training_scenario"] == f"{density}_density"
    # the run's budget counts a warm start's steps (init_steps: the _Traj runs start from
    # their base run's 5e6-step snapshot and train 5e6 more); the policy shipped is the run's
    # best state on held-out episodes, which may come before the end (exported_from)
    init = info.get("init_steps", 0)
    assert info["config"]["total_steps"] + init >= 10_000_000 and info["wall_time"] > 0
    iteration = info["config"]["num_envs"] * info["config"]["ppo"]["num_steps_per_env"]
    assert 0 < info["steps"] < info["config"]["total_steps"] + iteration
    assert info["machine"]["cpu_count"] >= 1 and is_cpu_model(info["model"])
    assert path.with_name(f"{path.stem}_curves.png").stat().st_size > 0
    planner = f"{name}:density={density}"
    suite = resolve_scenario(f"{density}_density")
    policy = make_planner(name, density=density)
    if info["scenario_hash"] != suite.digest():
        # trained on an earlier definition of its suite: the leaderboard must say so, and its
        # own suite is no longer the crowd it learned, so reaching goals there is not asked
        assert policy.training_run.get("earlier_crowd") is True
        pytest.skip(
            f"{path.stem} was trained on an earlier {suite.name} (hash {info['scenario_hash']}, "
            f"now {suite.digest()}): it is retrained on the current one"
        )
    assert "earlier_crowd" not in policy.training_run
    # held-out success (seed 500, 100 episodes, deterministic) of the shipped policies on
    # their own suites: 75-89 % at low density, 84-89 % at high; a policy at 75 % has fewer
    # than 6 successes in 12 episodes 1.4 % of the time, one at 84 % fewer than 10 in 20
    # 0.02 % (these episodes are fixed, so the test is deterministic)
    episodes, least = (12, 6) if density == "low" else (20, 10)
    results = run_suite(
        suite, [planner], tmp_path, seeds=1, episodes=episodes, workers=1, progress=False
    )
    outcomes = [r["outcome"] for r in read_results(results)]
    assert outcomes.count("success") >= least, outcomes


def test_provenance_is_the_declared_hook():
    from crowdbench_planners.linear import Linear

    assert Linear().provenance() == (None, None)  # the base class: nothing learned
    policy = make_planner("intention_gru", density="low")
    suite, run = policy.provenance()
    assert suite == "low_density" and run is policy.training_run
    assert run["model"].startswith("cpu") and run["steps"] > 0


@pytest.mark.parametrize("init_suite", ["high_density", "low_density"])
def test_a_warm_start_from_another_suite_is_in_the_provenance(tmp_path, init_suite):
    """A curriculum (warm start on another suite) names that suite; one on the same does not."""
    torch.manual_seed(3)
    policy = IntentionGRUPolicy(load_model_config(TINY)).eval()
    meta = {"training_scenario": "low_density", "init_steps": 7, "init_scenario": init_suite}
    planner = IntentionGRU(checkpoint=str(save_policy(policy, tmp_path / "p.pt", meta)))
    assert planner.training_run["init_steps"] == 7
    if init_suite == "low_density":
        assert "init_scenario" not in planner.training_run
    else:
        assert planner.training_run["init_scenario"] == "high_density"
