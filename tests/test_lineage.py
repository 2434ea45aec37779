"""training/lineage.py: the shipped policies' chains of runs, checked, and a tiny chain trained."""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import pytest
import yaml
from conftest import TINY_MODEL, load_script

from crowdbench.config import ConfigError


def _module():
    return load_script("training/lineage.py")


def test_the_shipped_chains_add_up_to_the_shipped_policies():
    """Every run's config loads, every hand-off is kept, and each chain is its JSON's policy."""
    lineage = _module()
    plan = lineage.load_plan()
    assert lineage.check(plan) == []
    assert sorted(plan.shipped) == [
        "intention_gru_high",
        "intention_gru_low",
        "intention_gru_traj_high",
        "intention_gru_traj_low",
    ]
    for name in plan.shipped:
        info = json.loads((lineage.CHECKPOINTS / f"{name}.json").read_text())
        assert plan.lineage_steps(name) == info["steps"] + info["init_steps"]
        # the last run is the one the JSON's config names
        last, take = plan.chain(name)[-1]
        assert take.steps == info["steps"]
        assert yaml.safe_load(last.config.read_text())["name"] == info["name"]
    # the _Traj high-density policy is the long curriculum: 2e7 in all, with shared runs
    chain = [run.name for run, _ in plan.chain("intention_gru_traj_high")]
    assert chain[:4] == [run.name for run, _ in plan.chain("intention_gru_traj_low")]
    assert plan.lineage_steps("intention_gru_traj_high") == 18_501_120
    assert plan.length("intention_gru_high") == 9_000_000  # the low curriculum's hand-off


def test_the_checkpoints_readme_table_is_the_plan():
    """planners/checkpoints/README.md's table of chains says what lineages.yaml says."""
    lineage = _module()
    plan = lineage.load_plan()
    text = (lineage.CHECKPOINTS / "README.md").read_text()
    rows = {}
    for line in text.splitlines():
        match = re.match(r"\| `(\w+)\.pt` \| (`\w+` \([\d,]+(?: [sp])?\)(?: -> )?)+ \|", line)
        if match:
            cells = line.split(" | ")
            hops = re.findall(r"`(\w+)` \(([\d,]+)(?: ([sp]))?\)", cells[1])
            rows[match.group(1)] = (hops, int(cells[2].strip(" |").replace(",", "")))
    assert sorted(rows) == sorted(plan.shipped)
    for name, (hops, total) in rows.items():
        chain = plan.chain(name)
        want = [(run.name, f"{take.steps:,}", take.take[0]) for run, take in chain]
        want[-1] = (*want[-1][:2], "")  # the last one ships: no kind written
        assert hops == want, name
        assert total == plan.lineage_steps(name)


def test_check_names_a_config_that_disagrees_with_its_shipped_json(tmp_path):
    lineage = _module()
    plan = lineage.load_plan()
    for name in plan.shipped:
        info = json.loads((lineage.CHECKPOINTS / f"{name}.json").read_text())
        if name == "intention_gru_low":
            info["config"]["ppo"]["learning_rate"] = 1.0
            info["steps"] += 480
        (tmp_path / f"{name}.json").write_text(json.dumps(info))
    problems = lineage.check(plan, tmp_path)
    assert problems == [
        "shipped intention_gru_low: exported at 1,000,800 steps, not 1,000,320",
        "shipped intention_gru_low: intention_gru_low.json says 10,000,800 env steps in all, "
        "the chain 10,000,320",
        "shipped intention_gru_low: run curriculum_low_policy's config differs from "
        "intention_gru_low.json's in ppo",
    ]


def _tiny(tmp_path: Path, name: str, **changes) -> str:
    cfg = {
        "name": name,
        "scenario": "low_density",
        "model": TINY_MODEL,
        "num_envs": 4,
        "total_steps": 64,
        "snapshot_steps": 64,
        "print_every": 0,
        "ppo": {"num_steps_per_env": 8, "learning_rate": 1e-3},
        **changes,
    }
    (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump(cfg))
    return f"{name}.yaml"


def _plan(tmp_path: Path, runs: dict, shipped: dict) -> Path:
    path = tmp_path / "lineages.yaml"
    path.write_text(yaml.safe_dump({"runs": runs, "shipped": shipped}))
    return path


def test_a_chain_trains_once_and_ships_its_policy(tmp_path, capsys):
    """scratch -> state -> policy -> shipped, in a tiny model: each start is its parent's."""
    lineage = _module()
    runs = {
        "base": {"config": _tiny(tmp_path, "base")},
        "fork": {
            "config": _tiny(tmp_path, "fork", init_from="elsewhere/last.pt"),
            "start": {"run": "base", "steps": 64, "take": "state"},
        },
        "stage": {
            "config": _tiny(tmp_path, "stage", init_from="planners/checkpoints/x.pt"),
            "start": {"run": "fork", "steps": 64, "take": "policy"},
        },
    }
    path = _plan(tmp_path, runs, {"tiny": {"run": "stage", "steps": 96}})
    out = tmp_path / "out"
    assert lineage.main(["--lineages", str(path), "run", "tiny", "--out", str(out)]) == 0
    info = json.loads((out / "tiny.json").read_text())
    assert info["name"] == "stage" and info["steps"] == 96
    assert info["init_steps"] == 128  # base's 64 + fork's 64: the chain adds up
    assert info["init_from"] == str(out / "handoffs" / "fork_64.pt")
    assert info["init_critic"] == "fresh"  # a policy hand-off holds the actor alone
    fork = json.loads((out / "fork" / "init_from.json").read_text())
    assert fork["init_from"] == str(out / "base" / "checkpoints" / "step_64.pt")
    derived = yaml.safe_load((out / "configs" / "fork.yaml").read_text())
    assert derived["init_from"] == fork["init_from"]
    assert (out / "tiny.pt").is_file() and (out / "tiny_curves.png").is_file()
    # the same command again trains nothing: every run is there already
    rows = {r: (out / r / "progress.jsonl").read_text() for r in runs}
    capsys.readouterr()
    assert lineage.main(["--lineages", str(path), "run", "all", "--out", str(out)]) == 0
    assert {r: (out / r / "progress.jsonl").read_text() for r in runs} == rows
    said = capsys.readouterr().out
    assert "[tiny 1/3] base: trained (64 steps)" in said
    assert "[tiny 3/3] stage: trained (96 steps)" in said
    # show prints the chain, and the checks pass (no shipped JSONs to check against)
    assert (
        lineage.main(["--lineages", str(path), "show", "--checkpoints", str(tmp_path / "x")]) == 0
    )
    said = capsys.readouterr().out
    assert "tiny: 224 env steps in 3 runs" in said
    assert "fork @ 64 (policy)" in said and "to train again: 224 env steps in 3 runs" in said


def test_a_hand_off_that_no_state_keeps_is_a_problem(tmp_path, capsys):
    lineage = _module()
    runs = {
        "base": {"config": _tiny(tmp_path, "base", snapshot_steps=0)},
        "fork": {
            "config": _tiny(tmp_path, "fork", init_from="x.pt"),
            "start": {"run": "base", "steps": 32},
        },
        "other": {"config": _tiny(tmp_path, "other"), "start": {"run": "base", "steps": 64}},
        "idle": {"config": _tiny(tmp_path, "idle")},
    }
    path = _plan(tmp_path, runs, {"tiny": {"run": "fork", "steps": 40}})
    problems = lineage.check(lineage.load_plan(path), None)
    assert problems == [
        "run base: nothing kept at 32 steps to hand on (state): not its end (64) nor a snapshot "
        "(snapshot_steps 0)",
        "run fork: hands on (policy) at 40 steps, not a whole number of its PPO iterations "
        "(32 env steps each)",
        "run idle: nothing starts from it and nothing ships from it",
        "run other: a start, but its config trains from scratch",
        "run other: nothing starts from it and nothing ships from it",
    ]
    assert lineage.main(["--lineages", str(path), "run", "tiny", "--out", str(tmp_path)]) == 1
    assert "problem: run other" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("runs: {}\n", "missing 'shipped'"),
        ("runs: {a: {config: a.yaml, strat: {}}}\nshipped: {}\n", "runs.a.strat: unknown key"),
        (
            "runs: {a: {config: a.yaml, start: {run: b, steps: 1}}}\nshipped: {}\n",
            "runs.a.start.run: no run 'b' in runs",
        ),
        (
            "runs: {a: {config: a.yaml, start: {run: a, steps: 1}}}\nshipped: {}\n",
            "runs.a: a cycle of starts: a <- a",
        ),
        (
            "runs: {a: {config: a.yaml, start: {run: a, steps: 1, take: critic}}}\nshipped: {}\n",
            "runs.a.start.take: expected state or policy, got 'critic'",
        ),
        (
            "runs: {a: {config: a.yaml}}\nshipped: {p: {run: a, steps: -3}}\n",
            "shipped.p.steps: expected a positive number of env steps, got -3",
        ),
        ("runs: {a: {config: a.yaml}}\nruns: {}\nshipped: {}\n", "invalid YAML"),
    ],
)
def test_a_bad_lineages_file_is_one_line_naming_the_key(tmp_path, text, message):
    path = tmp_path / "lineages.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        _module().load_plan(path)


def test_an_unknown_policy_and_a_busy_run_are_errors(tmp_path, capsys):
    lineage = _module()
    path = _plan(
        tmp_path,
        {"base": {"config": _tiny(tmp_path, "base")}},
        {"tiny": {"run": "base", "steps": 64}},
    )
    assert lineage.main(["--lineages", str(path), "show", "nope"]) == 2
    assert "no shipped policy 'nope' (known: tiny)" in capsys.readouterr().err
    with lineage.locked(tmp_path / "out" / "base"):
        assert (
            lineage.main(["--lineages", str(path), "run", "tiny", "--out", str(tmp_path / "out")])
            == 2
        )
    assert "another process is training this run" in capsys.readouterr().err


def _git(cwd: Path, *args: str) -> str:
    env = {"GIT_AUTHOR_DATE": "2026-12-01T00:00:00", "GIT_COMMITTER_DATE": "2026-12-01T00:00:00"}
    run = subprocess.run(
        ["git", "-c", "user.name=t", "-c", "user.email=t@t", *args],
        cwd=cwd, capture_output=True, text=True, check=True, env={**os.environ, **env},
    )  # fmt: skip
    return run.stdout.strip()


def test_history_lists_every_shipped_version_newest_first(tmp_path):
    """Each commit of NAME.pt is a row: its JSON's run, snapshot and lineage steps, successor."""
    lineage = _module()
    folder = tmp_path / "planners" / "checkpoints"
    folder.mkdir(parents=True)
    _git(tmp_path, "init", "-q")
    shipped = []
    for k, record in enumerate(
        [
            None,  # the first version came without a JSON
            {"name": "run_a", "steps": 1000, "exported_from": "checkpoints/step_1000.pt"},
            {"name": "run_b", "steps": 500, "init_steps": 2000},
        ]
    ):
        (folder / "pol.pt").write_bytes(bytes([k]))
        if record is not None:
            (folder / "pol.json").write_text(json.dumps(record))
        _git(tmp_path, "add", "-A")
        _git(tmp_path, "commit", "-qm", f"version {k}")
        shipped.append(_git(tmp_path, "rev-parse", "HEAD")[:7])
    (folder / "README.md").write_text("a later commit that leaves the policy alone")
    _git(tmp_path, "add", "-A")
    _git(tmp_path, "commit", "-qm", "docs")
    rows = lineage.history(folder, ["pol"]).splitlines()
    assert rows[2:] == [
        f"| `pol.pt` | `{shipped[2]}` | 2026-12-01 | `run_b` | the run's end | 2,500 | now |",
        f"| `pol.pt` | `{shipped[1]}` | 2026-12-01 | `run_a` | checkpoints/step_1000.pt | 1,000 "
        f"| `{shipped[2]}` |",
        f"| `pol.pt` | `{shipped[0]}` | 2026-12-01 |  |  |  | `{shipped[1]}` |",
    ]
    with pytest.raises(ConfigError, match="no version in git's history"):
        lineage.history(folder, ["other"])
    with pytest.raises(ConfigError, match="history needs a git checkout"):
        lineage.history(tmp_path.parent, ["pol"])


def test_the_checkpoints_readme_versions_are_the_history():
    """planners/checkpoints/README.md's table of versions is what `lineage.py history` prints."""
    lineage = _module()
    try:
        shallow = _git(lineage.CHECKPOINTS, "rev-parse", "--is-shallow-repository")
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    if shallow == "true":
        pytest.skip("a shallow clone holds only the last versions")
    table = lineage.history(lineage.CHECKPOINTS, sorted(lineage.load_plan().shipped))
    assert table in (lineage.CHECKPOINTS / "README.md").read_text()
