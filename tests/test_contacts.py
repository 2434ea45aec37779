"""How collisions came about (crowdbench.contacts): hand-made contacts, then real replays."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from crowdbench.cli import main
from crowdbench.contacts import (
    collision_contacts,
    contact,
    contact_statistics,
    describe,
    record_contacts,
    score_ceiling,
)
from crowdbench.results import RESULTS_NAME, collect, read_results
from crowdbench.runner import run_suite
from crowdbench.scenario import resolve_scenario


def test_contact_tells_who_closed_the_gap_and_a_human_placed_on_the_robot():
    radii = np.array([0.3, 0.3, 0.3])  # the robot, then two humans
    steps = 6
    t = np.arange(steps + 1)[:, None]
    robot = np.hstack([0 * t, 0.25 * t])  # up the y axis at 1 m/s, reaching y = 1.5
    ahead = np.hstack([0 * t + 0.0, 0 * t + 2.1])  # stands 0.6 m ahead of the robot's end
    far = np.hstack([0 * t + 5.0, 0 * t + 5.0])
    active = np.ones((steps + 1, 3), dtype=bool)
    rushed = contact(np.stack([robot, ahead, far], axis=1), active, radii, 0, slice(1, None), 0.25)
    assert rushed["robot_closing"] == pytest.approx(1.0) and rushed["human_closing"] == 0.0
    assert rushed["bearing"] == pytest.approx(0.0) and rushed["gap"] == pytest.approx(0.25)
    assert rushed["robot_speed"] == pytest.approx(1.0) and rushed["placed_ago"] == math.inf
    # a robot creeping on at 0.2 m/s, a human walking into it from behind at 1 m/s
    creep = np.hstack([0 * t, 0.05 * t])
    behind = np.hstack([0 * t, 0.25 * t - 1.3])
    hit = contact(np.stack([creep, behind, far], axis=1), active, radii, 0, slice(1, None), 0.25)
    assert hit["bearing"] == pytest.approx(180.0) and hit["human_closing"] == pytest.approx(1.0)
    assert hit["robot_closing"] == pytest.approx(-0.2)
    # the far human placed beside the robot at step 4 (a respawn), hitting it at step 5 -> 6
    placed = far.copy()
    placed[4:] = [[0.7, 1.25]]
    got = contact(
        np.stack([robot, far * 3, placed], axis=1), active, radii, 0, slice(1, None), 0.25
    )
    assert got["placed_ago"] == 1.0 and got["bearing"] == pytest.approx(90.0)
    # a human entering the scene counts as placed too; a human absent at the end is not hit
    absent = active.copy()
    absent[:3, 2] = False
    assert contact(np.stack([robot, far, placed], axis=1), absent, radii, 0, slice(1, None), 0.25)[
        "placed_ago"
    ] == 1.0  # fmt: skip
    # a human placed onto the robot (overlapping it) just before the collision step
    onto = far.copy()
    onto[5:] = [[0.1, 1.25]]
    on_robot = contact(
        np.stack([robot, far * 3, onto], axis=1), active, radii, 0, slice(1, None), 0.25
    )
    assert on_robot["placed_ago"] == 0.0 and on_robot["gap"] < 0
    stats = contact_statistics([rushed, hit, got])
    assert stats["contacts"] == 3 and stats["placed"] == pytest.approx(1 / 3)
    assert stats["on_robot"] == 0.0  # placed beside the robot, a step before, is not onto it
    both = contact_statistics([rushed, got, on_robot, on_robot])
    assert both["placed"] == pytest.approx(3 / 4) and both["on_robot"] == pytest.approx(1 / 2)
    assert stats["robot_driven"] == 0.5 and stats["behind"] == 0.5 and stats["ahead"] == 0.5
    assert stats["robot_slow"] == 0.5 and stats["robot_speed"] == pytest.approx(0.6)
    none = contact_statistics([])
    assert none["contacts"] == 0 and math.isnan(none["placed"]) and math.isnan(none["on_robot"])
    assert math.isnan(none["behind"])
    with pytest.raises(ValueError, match="at least one step"):
        contact(np.zeros((1, 3, 2)), active[:1], radii, 0, slice(1, None), 0.25)


def test_the_ceiling_counts_only_the_humans_placed_onto_the_robot():
    records = [{"seed": 0, "episode": k} for k in range(4)]
    records += [{"seed": 1, "episode": k} for k in range(4)]
    onto = {"placed_ago": 0.0, "gap": -0.2}  # placed overlapping the robot: unavoidable
    beside = {"placed_ago": 0.0, "gap": 0.1}  # placed a step away: the robot could have turned
    walked = {"placed_ago": math.inf, "gap": -0.1}
    pairs = [(records[0], onto), (records[1], beside), (records[4], walked)]
    top = score_ceiling(records, pairs, tau_S=0.25)
    # seed 0: one collision in 4, F_saf 1 / (1 + 1) whatever beta, F_suc 0.75, the rest 1
    seed0 = 0.40 * 0.5 + 0.25 * 0.75 + 0.15 + 0.12 + 0.08
    assert top["seeds"] == 2 and top["on_robot"] == pytest.approx(1 / 8)
    assert top["F"] == pytest.approx((seed0 + 1.0) / 2) and top["F_saf"] == pytest.approx(0.75)
    # a repeated line (a resumed run) counts once, as on a board
    assert score_ceiling([*records, records[0]], [*pairs, pairs[0]], tau_S=0.25) == top
    with pytest.raises(ValueError, match="no episodes"):
        score_ceiling([], [], tau_S=0.25)


@pytest.fixture(scope="module")
def straight_line(tmp_path_factory) -> Path:
    """Six high-density episodes of the straight line, which collides in most of them."""
    out = tmp_path_factory.mktemp("contacts")
    run_suite(
        resolve_scenario("high_density"), ["linear"], out, seeds=1, episodes=6, workers=1,
        progress=False,
    )  # fmt: skip
    return out


def test_collision_contacts_replay_every_collision_with_a_human(straight_line):
    rows = read_results(straight_line / RESULTS_NAME)
    hits = [
        r for r in rows
        if r["outcome"] == "collision" and r["distances"][-1] is not None
        and r["distances"][-1] < 0
    ]  # fmt: skip
    assert hits, "the straight line should hit someone in six high-density episodes"
    contacts, differed = collision_contacts([straight_line])
    assert differed == 0 and len(contacts) == len(hits)
    for c, r in zip(contacts, hits, strict=True):
        path = np.asarray(r["positions"])
        speed = np.hypot(*(path[-1] - path[-2])) / 0.25
        assert c["robot_speed"] == pytest.approx(speed, abs=1e-4)
        # the straight line heads for its goal, at most v_max into the gap
        assert c["robot_closing"] <= c["robot_speed"] + 1e-9 and 0 <= c["bearing"] <= 180
        assert c["gap"] <= 0.5 + 1e-6  # each walked at most 1 m/s x 0.25 s toward the other
    line = describe(contact_statistics(contacts))
    assert line.startswith(f"{len(contacts)} collisions with humans")


def test_the_command_says_it_per_planner_and_refuses_what_is_not_there(straight_line, capsys):
    assert main(["collisions", str(straight_line)]) == 0
    out = capsys.readouterr().out.splitlines()
    contacts, _ = collision_contacts([straight_line])
    assert out == [
        f"high_density linear: 6 episodes, {len(contacts) / 6:.1%} ended in a collision with a "
        f"human: {describe(contact_statistics(contacts))}"
    ]
    assert main(["collisions", str(straight_line), "--ceiling"]) == 0
    first, ceiling = capsys.readouterr().out.splitlines()
    assert first == out[0]
    records, manifest = collect([straight_line])
    pairs, _ = record_contacts(records, manifest)
    top = score_ceiling(records, pairs, tau_S=0.1)  # high_density's tau_S
    assert ceiling.startswith(f"  ceiling: {top['on_robot']:.2%} of the episodes")
    numbers = f"F at most {top['F']:.3f} (F_saf {top['F_saf']:.3f}, tau_S 0.1; mean over 1 seed)"
    assert ceiling.endswith(numbers)
    assert main(["collisions", str(straight_line), "--planner", "orca"]) == 2
    assert "--planner orca: not in the results" in capsys.readouterr().err
    assert main(["collisions", str(straight_line / "nothing.jsonl")]) == 2
    assert "no such results file" in capsys.readouterr().err


def test_the_ceiling_needs_the_suites_tau_s(straight_line, tmp_path, capsys):
    for name in (RESULTS_NAME, "scenarios.json"):
        shutil.copy(straight_line / name, tmp_path / name)
    manifest = json.loads((tmp_path / "scenarios.json").read_text())
    for entry in manifest.values():
        del entry["definition"]["scoring"]["tau_S"]
    (tmp_path / "scenarios.json").write_text(json.dumps(manifest))
    assert main(["collisions", str(tmp_path), "--ceiling"]) == 2
    assert "has no scoring.tau_S" in capsys.readouterr().err


def test_a_line_written_twice_counts_once(straight_line, tmp_path, capsys):
    shutil.copy(straight_line / "scenarios.json", tmp_path / "scenarios.json")
    lines = (straight_line / RESULTS_NAME).read_text().splitlines(keepends=True)
    collided = next(i for i, line in enumerate(lines) if '"collision"' in line)
    (tmp_path / RESULTS_NAME).write_text("".join([*lines, lines[collided]]))  # a resumed run's
    assert main(["collisions", str(straight_line), "--ceiling"]) == 0
    once = capsys.readouterr().out
    assert main(["collisions", str(tmp_path), "--ceiling"]) == 0
    assert capsys.readouterr().out == once
    # and so does collision_contacts, which bench/placement.py and evaluate_snapshots.py call
    # (the line read last is the one kept, so its contact comes last)
    twice, once = collision_contacts([tmp_path])[0], collision_contacts([straight_line])[0]
    assert len(twice) == len(once)
    assert sorted(twice, key=lambda c: c["gap"]) == sorted(once, key=lambda c: c["gap"])
