"""The Gymnasium ids: one per shipped suite, check_env, the same episodes as the PettingZoo env."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import crowdbench
from crowdbench.gym_env import ROBOT, CrowdGymEnv, env_id, register_envs
from crowdbench.resources import shipped_suites

README = Path(__file__).resolve().parents[1] / "README.md"


def test_an_id_per_shipped_suite():
    assert env_id("high_density") == "crowdbench/HighDensity-v0"
    assert env_id("corridor") == "crowdbench/Corridor-v0"
    ids = register_envs()  # idempotent: import crowdbench registered them already
    assert ids == [env_id(s) for s in shipped_suites()]
    assert {i for i in gymnasium.registry if i.startswith("crowdbench/")} == set(ids)


def test_an_id_that_names_its_module_needs_no_import():
    code = (
        "import gymnasium, sys; env = gymnasium.make('crowdbench:crowdbench/LowDensity-v0'); "
        "assert 'crowdbench' in sys.modules; print(env.spec.id)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "crowdbench/LowDensity-v0"


@pytest.mark.parametrize("suite", sorted(shipped_suites()))
def test_check_env_passes_on_every_suite(suite):
    env = gymnasium.make(env_id(suite))
    assert env.unwrapped.scenario.name == suite
    check_env(env.unwrapped)
    env.close()


def test_episodes_are_the_parallel_envs():
    gym = gymnasium.make("crowdbench/HighDensity-v0").unwrapped
    par = crowdbench.parallel_env("high_density")
    rng = np.random.default_rng(0)
    for seed in (3, None):  # seed 3, then the next episode of it
        g_obs, g_info = gym.reset(seed=seed)
        p_obs, p_info = par.reset(seed=seed)
        assert g_info == p_info[ROBOT] and g_info["seed"] == 3
        done, steps = False, 0
        while not done:
            action = rng.uniform(-1, 1, 2).astype(np.float32)
            g_obs, g_rew, g_term, g_trunc, g_info = gym.step(action)
            p_obs, p_rew, p_term, p_trunc, p_info = par.step({ROBOT: action})
            for key in g_obs:
                np.testing.assert_array_equal(g_obs[key], p_obs[ROBOT][key])
            assert (g_rew, g_term, g_trunc) == (p_rew[ROBOT], p_term[ROBOT], p_trunc[ROBOT])
            assert g_info == p_info[ROBOT]
            done, steps = g_term or g_trunc, steps + 1
        assert not par.agents and steps > 1
        assert g_info["event"] in ("success", "collision", "timeout")
    assert gym.reset()[1]["episode"] == 2


def test_multi_robot_drives_robot_0_and_orca_the_others():
    env = CrowdGymEnv("multi_robot")
    assert env._env.possible_agents == [ROBOT]
    obs, _ = env.reset(seed=0)
    start = env._env.sim.positions[1:3].copy()  # robots 1 and 2 (robots come first)
    for _ in range(4):
        obs, *_ = env.step(np.zeros(2, np.float32))
    assert np.linalg.norm(env._env.sim.positions[1:3] - start, axis=1).min() > 0.5


def _readme_example() -> str:
    text = README.read_text()
    section = text[text.index("### Gymnasium") :]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match, "README's Gymnasium section has no python example"
    return match.group(1)


@pytest.mark.slow  # a (tiny) PPO training run
def test_readme_stable_baselines3_example_runs(capsys):
    pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")
    exec(compile(_readme_example(), str(README), "exec"), {})
    assert capsys.readouterr().out.split()[-1] in ("success", "collision", "timeout")
