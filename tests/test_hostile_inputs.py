"""Hostile files and arguments: every one ends in exit code 2 and one line, within seconds.

Each case is a defect found by probing the CLI as a careless user or an attacker would (issue
16): counts past the suite file's caps, a timeout of ``inf``, ``--out`` that is empty, a file
or under one, YAML that is nested 100,000 deep or an alias bomb, values that validate but
could not run, a plugin that does not import, and results files edited by hand.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
import yaml

from crowdbench.cli import main
from crowdbench.config import ConfigError
from crowdbench.runner import run_suite
from crowdbench.scenario import resolve_scenario

SUITE = resolve_scenario("low_density").replace(world={"time_limit": 3.0})
BASE = resolve_scenario("low_density").to_dict()


def _suite(tmp_path: Path, **changes: object) -> str:
    """The low-density suite with top-level sections updated by ``changes``, as a file."""
    doc = json.loads(json.dumps(BASE))
    for section, value in changes.items():
        if isinstance(value, dict) and isinstance(doc.get(section), dict):
            doc[section].update(value)
        else:
            doc[section] = value
    path = tmp_path / "suite.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def _one_line_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str], fragment: str) -> None:
    t0 = time.monotonic()
    assert main(argv) == 2
    assert time.monotonic() - t0 < 20
    err = capsys.readouterr().err.strip()
    assert fragment in err, err
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err


RUN = ["run", "low_density", "--planner", "linear", "--no-progress"]


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--seeds", "99999999999999999999999"], "seeds: must be <= 100000"),
        (["--episodes", "10000001"], "episodes: must be <= 10000000"),
        (["--seeds", "0"], "seeds: must be >= 1"),
        (["--first-seed", "-1"], "first_seed: must be >= 0"),
        (["--planner-timeout", "inf"], "expected seconds in (0, 86400]"),
        (["--planner-timeout", "nan"], "expected seconds in (0, 86400]"),
        (["--planner-timeout", "-1"], "expected seconds in (0, 86400]"),
        (["--workers", "100000"], "at most 256 workers"),
    ],
)
def test_cli_counts_are_capped_as_the_suite_file_caps_them(tmp_path, capsys, extra, fragment):
    _one_line_exit_2(capsys, [*RUN, "--out", str(tmp_path / "o"), *extra], fragment)
    assert not (tmp_path / "o").exists()


def test_out_that_is_empty_a_file_or_under_a_file_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _one_line_exit_2(capsys, [*RUN, "--out", ""], "--out: empty path")
    assert list(tmp_path.iterdir()) == []  # nothing written in the current folder
    afile = tmp_path / "afile"
    afile.write_text("x")
    _one_line_exit_2(capsys, [*RUN, "--out", str(afile)], "exists and is not a folder")
    _one_line_exit_2(capsys, [*RUN, "--out", str(afile / "sub")], "lies under a file")
    run_suite(SUITE, ["linear"], tmp_path / "r", seeds=1, episodes=1, workers=1, progress=False)
    for out in (afile, afile / "sub", ""):
        _one_line_exit_2(capsys, ["leaderboard", str(tmp_path / "r"), "--out", str(out)], "--out")


def test_bad_yaml_in_a_planner_value_is_one_line(tmp_path, capsys):
    argv = [*RUN[:3], "linear:x=[", "--out", str(tmp_path / "o")]
    _one_line_exit_2(capsys, argv, "planner 'linear:x=['")


@pytest.mark.parametrize(
    "source, fragment",
    [
        ("def broken(:\n", "SyntaxError"),
        ("raise RuntimeError('no import for you')\n", "RuntimeError: no import for you"),
        ("import sys\nsys.exit(4)\n", "SystemExit: 4"),
    ],
)
def test_a_plugin_that_fails_to_import_is_one_line(tmp_path, capsys, monkeypatch, source, fragment):
    (tmp_path / "bad_plugin.py").write_text(source)
    monkeypatch.syspath_prepend(str(tmp_path))
    argv = [*RUN[:3], "bad_plugin:P", "--out", str(tmp_path / "o")]
    _one_line_exit_2(capsys, argv, fragment)


def test_yaml_nested_100000_deep_is_one_line(tmp_path, capsys):
    path = tmp_path / "deep.yaml"
    path.write_text("name: " + "[" * 100_000 + "]" * 100_000 + "\n")
    _one_line_exit_2(capsys, ["run", str(path), "--out", str(tmp_path / "o")], "")


def test_a_yaml_alias_bomb_in_a_typed_field_is_reported_at_once(tmp_path, capsys):
    # 1.2 KB that expands to 9^9 strings; the anchors sit under a key the schema refuses
    # after the typed field has been read
    anchors = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    anchors += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 9)]
    doc = yaml.safe_dump({k: v for k, v in BASE.items() if k != "world"})
    path = tmp_path / "bomb.yaml"
    path.write_text("world:\n  dt: *a8\n".join(["x-anchors:\n" + "".join(
        f"  {line}\n" for line in anchors), doc]))  # fmt: skip
    t0 = time.monotonic()
    assert main(["scenarios", "validate", str(path)]) == 2
    assert time.monotonic() - t0 < 5  # was 87 s and 6.3 GB
    err = capsys.readouterr().err.strip()
    assert len(err) < 400 and len(err.splitlines()) == 1, err


@pytest.mark.parametrize(
    "changes, fragment",
    [
        ({"layout": {"type": [1, 2]}}, "layout.type: expected one of"),
        # refused by the suite's bounds now, before any run (was: never ends / OverflowError)
        ({"world": {"dt": 1e-300}}, "world.dt: must be >= 0.001"),
        ({"flow": {"switch_period": 1e308}}, "flow.switch_period: must be <= 3600.0"),
        # validates, but the episode is too long to run
        ({"world": {"dt": 0.001, "time_limit": 3600.0}}, "steps an episode"),
    ],
)
def test_values_that_validate_but_cannot_run_are_one_line(tmp_path, capsys, changes, fragment):
    argv = ["run", _suite(tmp_path, **changes), "--out", str(tmp_path / "o"), "--no-progress"]
    if "planners" not in changes:
        argv += ["--planner", "linear", "--seeds", "1", "--episodes", "1"]
    _one_line_exit_2(capsys, argv, fragment)


def test_a_sweep_past_the_cap_is_refused_before_its_list_is_built(tmp_path, monkeypatch):
    from crowdbench import runner

    suite = resolve_scenario(
        _suite(tmp_path, planners=[{"name": "orca", "sweep": {"time_horizon": [1.0, 2.0, 3.0]}}])
    )
    monkeypatch.setattr(runner, "MAX_SETTINGS", 2)
    with pytest.raises(ConfigError, match="has 3 settings, more than 2"):
        runner.suite_planners(suite)


@pytest.mark.parametrize(
    "manifest", ["[1, 2]", '{"abc": []}', '{"abc": {"code": {}}}', "{not json"]
)
def test_a_hand_edited_scenario_manifest_is_one_line(tmp_path, capsys, manifest):
    run_suite(SUITE, ["linear"], tmp_path / "r", seeds=1, episodes=1, workers=1, progress=False)
    (tmp_path / "r" / "scenarios.json").write_text(manifest)
    for argv in (["leaderboard", str(tmp_path / "r"), "--out", str(tmp_path / "lb")],
                 ["verify", str(tmp_path / "r")]):  # fmt: skip
        _one_line_exit_2(capsys, argv, "scenarios.json")
