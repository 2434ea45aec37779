"""verify: a results file checked complete, a sample replayed, every scored field compared."""

from __future__ import annotations

import json
from pathlib import Path

from crowdbench.runner import run_suite
from crowdbench.scenario import resolve_scenario
from crowdbench.verify import verify

SUITE = resolve_scenario("low_density").replace(world={"time_limit": 12.0})


def test_verify_replays_and_catches_a_tampered_record(tmp_path):
    path = run_suite(
        SUITE, ["orca_full", "sfm"], tmp_path, seeds=2, episodes=3, workers=1, progress=False
    )
    checked, problems, _ = verify(path, sample=100)
    assert checked == 12 and problems == []
    lines = path.read_text().splitlines()
    rec = json.loads(lines[4])
    rec["positions"][3][0] += 1e-5
    lines[4] = json.dumps(rec)
    path.write_text("\n".join(lines) + "\n")
    _, problems, _ = verify(path, sample=100)
    assert len(problems) == 1 and "positions differs" in problems[0]


def _verified(path: Path, lines: list[str]) -> list[str]:
    path.write_text("\n".join(lines) + "\n")
    return verify(path, sample=100)[1]


def test_verify_checks_completeness_and_every_scored_field(tmp_path):
    path = run_suite(SUITE, ["linear"], tmp_path, seeds=2, episodes=3, workers=1, progress=False)
    lines = path.read_text().splitlines()
    assert _verified(path, lines) == []
    # the last episode deleted: the run asked for 2 x 3 (kept in scenarios.json)
    assert _verified(path, lines[:-1]) == ["linear: 1 episodes missing (seed:episode 1:2)"]
    assert _verified(path, [*lines, lines[2]]) == [
        "linear seed 0 episode 2 robot 0: recorded 2 times"
    ]
    rec = json.loads(lines[1])
    rec["optimal_time"] += 1.0  # moves F_effic, so F
    assert _verified(path, [lines[0], json.dumps(rec), *lines[2:]]) == [
        "linear seed 0 episode 1 robot 0: optimal_time differs"
    ]


def test_verify_reports_a_torn_last_line(tmp_path):
    path = run_suite(SUITE, ["linear"], tmp_path, seeds=1, episodes=2, workers=1, progress=False)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) - 40])
    _, problems, _ = verify(path, sample=100)
    assert any("torn last line" in p for p in problems)
    assert any("episodes missing" in p for p in problems)
