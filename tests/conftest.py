"""Shared fixtures (small scenarios built from the shipped suites) and the ``slow`` marks.

A test file may mark its own tests ``@pytest.mark.slow``; :data:`SLOW` marks, by node id, the
slow tests of files whose owners have not marked them yet. `make test-fast` deselects them.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import types
from pathlib import Path
from typing import Any

import pytest
import yaml

from crowdbench.scenario import Scenario, resolve_scenario

os.environ.setdefault("MPLBACKEND", "Agg")

# the slow tests by file and name (without parameters), each with why; measured with
# pytest --durations=30 on 2 cores
SLOW: dict[str, dict[str, str]] = {
    "test_ray_backend.py": {
        "test_ray_gives_the_local_pools_records_and_resumes_its_file": "a Ray cluster",
        "test_timeouts_and_dying_workers_on_ray_are_recorded_as_in_the_local_pool": "Ray, kills",
        "test_killing_a_ray_worker_mid_run_loses_nothing": "a Ray cluster, a kill",
    },
    "test_training.py": {
        "test_tiny_training_run_resumes_and_its_checkpoint_drives_the_robot": "training runs",
        "test_a_run_can_start_from_another_runs_weights": "training runs",
        "test_evaluate_snapshots_scores_every_state_of_a_run": "a training run",
    },
    "test_render.py": {
        "test_leaderboard_page_in_headless_chromium": "a browser",
        "test_mp4_with_ffmpeg": "video encoding",
        "test_animation_gif_has_a_frame_per_step": "animation encoding, ~8 s",
        "test_a_replay_that_differs_from_the_record_is_said": "replays, ~9 s",
    },
    "test_reliability.py": {
        "test_killing_a_worker_mid_run_loses_nothing": "a kill",
        "test_workers_die_with_their_parent_and_free_the_results_lock": "kills a run, ~6 s each",
    },
    "test_runner.py": {"test_killed_run_resumes_with_no_episode_lost_or_counted_twice": "a kill"},
    "test_fuzz_yaml.py": {"test_mutated_suites_run_or_fail_with_config_error": "fuzzing, ~20 s"},
    "test_intention_gru.py": {"test_onnx_matches_torch": "ONNX export, ~6 s"},
}


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark the tests :data:`SLOW` names; a name that its file does not define is an error."""
    checked = set()
    for item in items:
        if not isinstance(item, pytest.Function):
            continue
        slow = SLOW.get(item.path.name, {})
        if item.originalname in slow:
            item.add_marker(pytest.mark.slow)
        if item.path.name in SLOW and item.path.name not in checked:
            checked.add(item.path.name)
            stale = [name for name in slow if not hasattr(item.module, name)]
            if stale:
                raise pytest.UsageError(f"tests/conftest.py SLOW: {item.path.name} has no {stale}")


# an IntentionGRU small enough to train in a test
TINY_MODEL = dict(
    name="tiny",
    edge_hidden=8,
    attn_dim=8,
    attn_heads=2,
    spatial_dim=8,
    robot_dim=8,
    rh_attn_dim=4,
    gru_embed=4,
    gru_hidden=8,
    gru_output=8,
    head_hidden=8,
)


def tiny_training_config(folder: Path, file: str = "tiny.yaml", **changes: Any) -> str:
    """A training config of the tiny model (4 envs, 2 iterations of 8 steps) in ``folder``."""
    cfg = {
        "name": "tiny_low",
        "scenario": "low_density",
        "model": TINY_MODEL,
        "num_envs": 4,
        "total_steps": 64,
        "print_every": 0,
        "ppo": {"num_steps_per_env": 8, "learning_rate": 1e-3},
    }
    cfg.update(changes)
    path = folder / file
    path.write_text(yaml.safe_dump(cfg))
    return str(path)


def with_humans(name: str, planner: str = "linear", **changes) -> Scenario:
    """A shipped suite with its crowd's planner replaced (and other top-level changes)."""
    spec = resolve_scenario(name)
    humans = [dict(g, planner=planner) for g in spec.to_dict()["humans"]]
    return spec.replace(humans=humans, **changes)


@pytest.fixture
def low_linear() -> Scenario:
    return with_humans("low_density")


def load_script(relative: str) -> types.ModuleType:
    """A script of the repository (``bench/fidelity.py``) loaded as a module, by its path.

    Scripts are not packages: loading one by path needs no ``sys.path`` edit.
    """
    path = Path(__file__).resolve().parents[1] / relative
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec and spec.loader, path
    module = importlib.util.module_from_spec(spec)
    # registered, as an import would: a dataclass of the script looks its module up there
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def write_planner_package(folder: Path, package: str, module: str = "planner") -> str:
    """A package of one planner, ``Straight`` (straight to the goal at ``v_pref``), written in
    ``folder`` as a user's project would hold it; the ``pkg.mod:Straight`` that names it."""
    (folder / package).mkdir()
    (folder / package / "__init__.py").write_text("")
    (folder / package / f"{module}.py").write_text(
        "from crowdbench import Planner\nfrom crowdbench.planner import preferred_velocity\n\n"
        "class Straight(Planner):\n"
        "    def act(self, obs):\n"
        "        return preferred_velocity(obs)\n"
    )
    return f"{package}.{module}:Straight"


def git(folder: Path, *args: str) -> str:
    """``git -C folder ARGS`` under a test identity (it commits), checked; its output, stripped."""
    out = subprocess.run(
        ["git", "-C", str(folder), "-c", "user.name=t", "-c", "user.email=t@t", *args],
        check=True,
        capture_output=True,
        text=True,
    )
    return out.stdout.strip()
