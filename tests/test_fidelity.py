"""A cheap version of bench/fidelity.py: the ORCA robot stays CrowdSim's within sampling error."""

from __future__ import annotations

import json
import math

import pytest
from conftest import load_script

from crowdbench.results import in_protocol
from crowdbench.scenario import resolve_scenario


def _fidelity():
    return load_script("bench/fidelity.py")


@pytest.mark.slow
@pytest.mark.parametrize("suite", ["low_density", "high_density"])
def test_orca_robot_matches_crowdsim_within_sampling_error(suite, tmp_path):
    """200 episodes of seed 0 (random start): within 3 points plus 3.3 standard errors.

    3 points is the issue's tolerance at 10 x 500 episodes; 3.3 standard errors of the
    difference of two binomials (these 200 episodes, CrowdSim's 500) make a false alarm a
    1-in-1000 event. The suites before CrowdSim's rules (success 14 % low, 5 % high) fail by
    far: this catches a crowd, an ORCA or an episode rule that drifts.
    """
    fid = _fidelity()
    episodes = 200
    ours = fid.rates(fid.measure(resolve_scenario(suite), 1, episodes, tmp_path, workers=1))
    ref = fid.CROWDSIM[(suite, "random")]
    for outcome in ("success", "collision"):
        p, q = ours[outcome] / 100, ref[outcome] / 100
        se = math.sqrt(p * (1 - p) / episodes + q * (1 - q) / fid.CROWDSIM_EPISODES)
        assert abs(ours[outcome] - ref[outcome]) <= 3.0 + 3.3 * 100 * se, (outcome, ours, ref)


def test_the_table_compares_what_it_says():
    fid = _fidelity()
    # the fixed start replaces the drawn ends and changes nothing else
    suite = resolve_scenario("high_density")
    fixed = fid.with_start(suite, "fixed")
    assert fixed.robots[0].random_ends is None
    assert (fixed.robots[0].start, fixed.robots[0].goal) == (fid.FIXED_START, fid.FIXED_GOAL)
    assert fixed.layout == suite.layout and fixed.humans == suite.humans
    assert fid.with_start(suite, "random") is suite
    # the difference of two binomial rates and its 95 % half-width, by hand
    diff, half = fid.difference(75.0, 5000, 77.8, 500)
    assert diff == pytest.approx(-2.8)
    se = math.sqrt(0.75 * 0.25 / 5000 + 0.778 * 0.222 / 500)
    assert half == pytest.approx(100 * 1.959964 * se)
    assert set(fid.CROWDSIM) == {
        (s, start) for s in ("low_density", "high_density") for start in ("random", "fixed")
    }


def test_the_protocol_filter_keeps_the_rows_episodes_only():
    keep = in_protocol(0, seeds=2, episodes=3, planner="orca")
    assert keep({"planner": "orca", "seed": 1, "episode": 2})
    assert not keep({"planner": "orca", "seed": 2, "episode": 0})  # seeds 0 and 1 only
    assert not keep({"planner": "orca", "seed": 0, "episode": 3})  # episodes 0-2
    assert not keep({"planner": "linear", "seed": 0, "episode": 0})


def test_the_table_runs_and_says_how_the_collisions_came_about(tmp_path, capsys):
    fid = _fidelity()
    table = tmp_path / "fidelity.json"
    argv = ["--seeds", "1", "--episodes", "4", "--workers", "1", "--contacts"]
    assert fid.main([*argv, "--out", str(tmp_path / "runs"), "--json", str(table)]) == 0
    rows = json.loads(table.read_text())
    assert [(r["suite"], r["start"]) for r in rows] == list(fid.CROWDSIM)
    for row in rows:
        collided = row["ours"]["collision"] * 4 / 100  # of the row's four episodes
        assert row["contacts"]["contacts"] <= round(collided)  # walls are not humans
    assert "collisions with humans" in capsys.readouterr().out
