"""docs/: the definitions that the code cites exist, and the extending guide's examples run."""

from __future__ import annotations

import re
import subprocess
import textwrap
from pathlib import Path

import numpy as np

import crowdbench
from crowdbench.scenario import load, resolve_scenario

ROOT = Path(__file__).resolve().parents[1]
DEFINITIONS = ROOT / "docs" / "definitions.md"
EXTENDING = ROOT / "docs" / "extending.md"
CITATION = re.compile(r"docs/definitions\.md(?:'s)?,? (?:§|section )(\d+)")


def _sections() -> set[int]:
    return {int(n) for n in re.findall(r"^## (\d+)\. ", DEFINITIONS.read_text(), re.M)}


def _blocks(path: Path, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", path.read_text(), re.S)


def test_definitions_has_the_sections_in_order():
    numbers = [int(n) for n in re.findall(r"^## (\d+)\. ", DEFINITIONS.read_text(), re.M)]
    assert numbers == list(range(1, len(numbers) + 1)) and len(numbers) >= 7


def test_every_citation_of_the_definitions_names_a_section():
    tracked = subprocess.run(
        ["git", "-C", str(ROOT), "ls-files", "-co", "--exclude-standard"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    sections, bad, cited = _sections(), [], 0
    for f in tracked:
        path = ROOT / f
        if path.suffix not in (".py", ".md", ".yaml", ".toml") or not path.is_file():
            continue
        for n in CITATION.findall(path.read_text(errors="replace")):
            cited += 1
            if int(n) not in sections:
                bad.append(f"{f}: §{n}")
    assert not bad, f"citations of missing sections: {bad}"
    assert cited > 0


def test_the_extending_guides_planner_drives_a_robot_to_its_goal():
    namespace: dict = {}
    exec(compile(_blocks(EXTENDING, "python")[0], str(EXTENDING), "exec"), namespace)
    planner = namespace["Cautious"](slow_within=0.5)
    assert planner.sensing().range == 4.0
    env = crowdbench.parallel_env("low_density", world={"time_limit": 30.0})
    obs, _ = env.reset(seed=0)
    planner.reset(1, env.scenario.world.dt)
    while env.agents:
        batch = {k: v[None] for k, v in obs["robot_0"].items()}  # a batch of one row
        action = planner.act(batch)
        assert action.shape == (1, 2) and np.all(np.isfinite(action))
        obs, _, _, _, infos = env.step({"robot_0": action[0]})
    assert infos["robot_0"]["event"] in ("success", "collision", "timeout")


def test_the_extending_guides_suite_loads_and_plays(tmp_path):
    suite, _ = _blocks(EXTENDING, "yaml")
    path = tmp_path / "dense_corridor.yaml"
    path.write_text(suite)
    spec = load(path)
    assert (spec.name, spec.layout.kind, spec.n_humans) == ("dense_corridor", "corridor", 8)
    for k in range(100):  # placement by rejection: a too dense example fails in some episodes
        spec.episode(0, k)
    env = crowdbench.parallel_env(path)
    obs, _ = env.reset(seed=0)
    assert obs["robot_0"]["position"][1] == -5.0
    for _ in range(4):  # 1 s up the corridor, unless a human is in the way
        obs, *_ = env.step({"robot_0": np.array([0.0, 1.0])})
        if not env.agents:
            break
    assert obs["robot_0"]["position"][1] > -5.0


def test_the_extending_guides_suite_that_extends_another_loads(tmp_path):
    _, variant = _blocks(EXTENDING, "yaml")
    path = tmp_path / "low_density_crowdsim.yaml"
    path.write_text(textwrap.dedent(variant))
    spec, base = load(path), resolve_scenario("low_density")
    assert spec.name == "low_density_crowdsim" and spec.flow.clear_of == "robots"
    assert spec.flow.switch_period == base.flow.switch_period and spec.humans == base.humans
    assert spec.digest() != base.digest()
