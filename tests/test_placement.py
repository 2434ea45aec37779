"""bench/placement.py on a few episodes: both rules played, every row printed and written."""

from __future__ import annotations

import json
import math

from conftest import load_script


def test_both_rules_are_played_for_every_planner(tmp_path, capsys):
    bench = load_script("bench/placement.py")
    table = tmp_path / "placement.json"
    argv = ["--seeds", "1", "--episodes", "3", "--suite", "high_density", "--workers", "1"]
    assert bench.main([*argv, "--out", str(tmp_path / "runs"), "--json", str(table)]) == 0
    rows = json.loads(table.read_text())
    assert [r["planner"] for r in rows] == [
        "orca", "intention_gru(density=high)", "intention_gru_traj(density=high)",
    ]  # fmt: skip
    for row in rows:
        for rule in ("ends", "robots"):
            rates = row[rule]
            assert 0 <= rates["collision"] <= 100 and 0 <= rates["F"] <= 1
        # placed onto the robot is a part of placed (both nan where nobody was hit)
        assert not row["on_robot_share"] > row["placed_share"]
        assert set(map(math.isnan, (row["on_robot_share"], row["placed_share"]))) != {True, False}
    # each rule's episodes are where the table says, under the scene it names
    for rule in ("ends", "robots"):
        assert (tmp_path / "runs" / f"high_density_{rule}" / "results.jsonl").stat().st_size
    printed = capsys.readouterr().out.splitlines()
    assert sum(line.startswith("high_density ") for line in printed) == 3
    # the rule changes the scene's hash only away from the suites' own
    suite = bench.resolve_scenario("high_density")
    assert bench.with_rule(suite, "ends").digest() == suite.digest()
    assert bench.with_rule(suite, "robots").digest() != suite.digest()


def test_planner_option_plays_only_that_row_on_every_suite_that_has_it(tmp_path):
    bench = load_script("bench/placement.py")
    table = tmp_path / "placement.json"
    argv = ["--seeds", "1", "--episodes", "2", "--workers", "1", "--planner", "orca"]
    assert bench.main([*argv, "--out", str(tmp_path / "runs"), "--json", str(table)]) == 0
    rows = json.loads(table.read_text())
    assert [(r["suite"], r["planner"]) for r in rows] == [
        ("high_density", "orca"), ("low_density", "orca"),
    ]  # fmt: skip
    # a row only one suite has: the other suite is not played at all
    only_low = ["--planner", "intention_gru:density=low", "--out", str(tmp_path / "low")]
    assert bench.main(["--seeds", "1", "--episodes", "2", "--workers", "1", *only_low]) == 0
    assert not (tmp_path / "low" / "high_density_ends").exists()
    assert (tmp_path / "low" / "low_density_robots" / "results.jsonl").stat().st_size
