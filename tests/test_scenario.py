"""Suite YAML validation and episode generation (docs/definitions.md §2)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from crowdbench.config import ConfigError
from crowdbench.layouts import CircleCrossing, Crowd
from crowdbench.scenario import RandomEnds, load, resolve_scenario, shipped_suites

GOOD = """\
name: t
layout: {type: circle_crossing, radius: 4.0}
humans: {count: 5, planner: linear}
"""

# (file text, the fragments the one-line error must contain)
BAD = {
    "unknown_top_key": (GOOD + "speed: 3\n", ["speed", "unknown key", "allowed:"]),
    "negative_radius": (
        GOOD.replace("{count: 5, planner: linear}", "{count: 5, radius: -0.3}"),
        ["humans[0].radius", "must be > 0.0"],
    ),
    "wrong_type": (GOOD.replace("count: 5", "count: five"), ["humans[0].count", "integer"]),
    "too_many_humans": (GOOD.replace("count: 5", "count: 60"), ["humans", "do not fit"]),
    "overlapping_robots": (
        GOOD + "robots: [{start: [0, -4]}, {start: [0.1, -4]}]\n",
        ["robots[1].start", "overlaps"],
    ),
    "missing_layout_type": (GOOD.replace("type: circle_crossing, ", ""), ["layout.type"]),
    "unknown_layout": (
        GOOD.replace("circle_crossing", "spiral"),
        ["layout.type", "circle_crossing", "spiral"],
    ),
    "bad_syntax": (GOOD + "world: {dt: [0.25\n", ["line", "invalid YAML"]),
    "key_twice": (GOOD + "humans: {count: 6}\n", ["line 4", "duplicate key 'humans'"]),
    "nested_key_twice": (GOOD + "world: {dt: 0.1, dt: 0.2}\n", ["line 4", "duplicate key 'dt'"]),
    "top_is_list": ("- name: t\n", ["<top>", "mapping"]),
    "nan_value": (GOOD + "world: {dt: .nan}\n", ["world.dt", "finite"]),
    "nested_unknown": (GOOD + "world: {dtt: 0.1}\n", ["world.dtt", "allowed: collision_check, dt"]),
    "start_is_goal": (GOOD + "robots: [{start: [0, 4], goal: [0, 4]}]\n", ["robots[0]", "goal"]),
    "negative_time_limit": (GOOD + "world: {time_limit: -5}\n", ["world.time_limit", "> 0.0"]),
    "huge_count": (GOOD.replace("count: 5", "count: 100000000"), ["humans[0].count", "<= 1000"]),
    "missing_name": (GOOD.replace("name: t\n", ""), ["name", "missing required key"]),
    "bad_bool": (GOOD + "robot_visible: maybe\n", ["robot_visible", "true or false"]),
    "respawn_without_circle": (
        GOOD.replace("circle_crossing, radius: 4.0", "square_crossing")
        + "flow: {on_arrival: respawn}\n",
        ["flow.on_arrival", "square_crossing", "circle_crossing"],
    ),
    "random_ends_too_far": (
        GOOD + "robots: [{random_ends: {half_width: 2, min_distance: 6}}]\n",
        ["robots[0].random_ends", "min_distance"],
    ),
    "tiny_dt": (GOOD + "world: {dt: 1.0e-300}\n", ["world.dt", ">= 0.001"]),
    "huge_switch_period": (GOOD + "flow: {switch_period: 1.0e308}\n", ["flow.switch_period"]),
    "million_setting_sweep": (
        GOOD
        + "planners: [{name: orca, sweep: {time_horizon: "
        + str([float(i + 1) for i in range(1000)])
        + ", neighbor_dist: "
        + str([float(i + 1) for i in range(1000)])
        + "}}]\n",
        ["planners[0]", "1000000 settings", "10000"],
    ),
    # a planner's parameters beside its name instead of under params: the mapping's own error
    "planner_params_flat": (
        GOOD.replace("{count: 5, planner: linear}", "{count: 5, planner: {name: orca, x: 2}}"),
        ["humans[0].planner.x", "unknown key (allowed: name, params)"],
    ),
    "planner_under_test_params_flat": (
        GOOD + "planners: [{name: linear, fraction: 0.3}]\n",
        ["planners[0].fraction", "unknown key (allowed: name, params, sweep)"],
    ),
    "start_noise_reversed": (
        GOOD.replace("radius: 4.0", "radius: 4.0, start_noise: [1, 0]"),
        ["layout", "start_noise"],
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_yaml_gives_one_clear_line(tmp_path, case):
    text, fragments = BAD[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load(path)
    message = str(info.value)
    assert message.startswith(str(path)), message
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_non_utf8_and_missing_file(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(GOOD.encode() + b"description: caf\xe9\n")
    with pytest.raises(ConfigError, match="not UTF-8"):
        load(path)
    with pytest.raises(ConfigError, match="no such suite file"):
        load(tmp_path / "absent.yaml")


@pytest.mark.parametrize("name", sorted(shipped_suites()))
def test_shipped_suites_load_and_generate(name):
    spec = resolve_scenario(name)
    ep = spec.episode(0, 0)
    assert ep.positions.shape == (spec.n_robots + spec.n_humans, 2)
    # no two discs overlap at the start
    d = np.hypot(*(ep.positions[:, None] - ep.positions[None]).transpose(2, 0, 1))
    np.fill_diagonal(d, np.inf)
    assert (d >= ep.radii[:, None] + ep.radii[None]).all()


def _point_segment_distance(p: np.ndarray, seg: np.ndarray) -> float:
    a, b = seg[:2], seg[2:]
    e = b - a
    t = np.clip(np.dot(p - a, e) / max(np.dot(e, e), 1e-12), 0.0, 1.0)
    return float(np.hypot(*(p - (a + t * e))))


@pytest.mark.parametrize("name", ["high_density", "corridor", "bottleneck", "obstacle_field"])
def test_humans_start_and_goal_keep_the_layout_gap(name):
    """Every human start (and goal) keeps ``gap`` from the others, the robots' ends and walls.

    A circle crossing tests the start against every other human's start and goal and the
    robots' ends (CrowdSim's rule): goals are antipodes, so goals keep the gap between
    themselves too, but not from the robots' ends.
    """
    spec = resolve_scenario(name)
    gap, n_r = spec.layout.gap, spec.n_robots
    circle = isinstance(spec.layout, CircleCrossing)
    for k in range(15):
        ep = spec.episode(2, k)
        fixed = np.concatenate([ep.positions[:n_r], ep.goals[:n_r]])
        fixed_r = np.concatenate([ep.radii[:n_r], ep.radii[:n_r]])
        radii = ep.radii[n_r:]
        starts, goals = ep.positions[n_r:], ep.goals[n_r:]
        checks = [(starts, starts), (goals, goals)]
        if circle:
            checks.append((starts, goals))
        for pts, placed in checks:
            with_fixed = pts is starts or not circle
            others = np.concatenate([placed, fixed]) if with_fixed else placed
            others_r = np.concatenate([radii, fixed_r]) if with_fixed else radii
            d = np.hypot(*(pts[:, None] - others[None]).transpose(2, 0, 1))
            d[np.arange(len(pts)), np.arange(len(pts))] = np.inf
            assert (d >= radii[:, None] + others_r[None] + gap).all(), (name, k)
            for p, r in zip(pts, radii, strict=True):
                for seg in ep.segments:
                    assert _point_segment_distance(p, seg) >= r + gap, (name, k)


def test_published_suites_match_spec():
    low, high = resolve_scenario("low_density"), resolve_scenario("high_density")
    for spec, n, radius, tau in ((low, 5, 4.0, 0.05), (high, 20, 6.0, 0.1)):
        assert spec.n_humans == n
        assert isinstance(spec.layout, CircleCrossing) and spec.layout.radius == radius
        # CrowdSim's crowd: offset 2 (u1, u2), 0.25 m rejection, respawn on arrival
        assert spec.layout.start_noise == (0.0, 2.0) and spec.layout.gap == 0.25
        assert spec.layout.goal_noise == 1.0 and spec.flow.on_arrival == "respawn"
        assert (spec.flow.switch_period, spec.flow.switch_prob) == (5.0, 0.5)
        assert spec.scoring.tau_S == tau
        # CrowdSim's holonomic robot ends: uniform in [-6, 6]^2, at least 8 m apart
        assert spec.robots[0].random_ends == RandomEnds(half_width=6.0, min_distance=8.0)
        assert spec.robots[0].radius == 0.3 and spec.humans[0].radius == 0.3
        assert spec.world.dt == 0.25 and spec.world.time_limit == 50.0
        assert (spec.protocol.seeds, spec.protocol.episodes) == (10, 500)
        assert spec.robots[0].sensing_range == 5.0 and not spec.robot_visible
        assert spec.humans[0].planner.name == "orca" and not spec.humans[0].planner.params


def test_random_robot_ends_follow_crowdsims_rule():
    spec = resolve_scenario("high_density")
    starts, goals = [], []
    for k in range(200):
        ep = spec.episode(0, k)
        starts.append(ep.positions[0])
        goals.append(ep.goals[0])
    starts, goals = np.array(starts), np.array(goals)
    assert (np.abs(starts) <= 6.0).all() and (np.abs(goals) <= 6.0).all()
    assert (np.hypot(*(starts - goals).T) >= 8.0).all()
    assert len({tuple(p) for p in starts.round(6)}) == 200  # drawn anew for every episode
    # a fixed start draws nothing: the same crowd as before the option existed
    fixed = spec.replace(robots=[{"start": [0.0, -4.0], "goal": [0.0, 4.0]}])
    ep = fixed.episode(0, 3)
    np.testing.assert_array_equal(ep.positions[0], [0.0, -4.0])


def test_an_option_added_at_its_old_behaviour_leaves_the_digest_alone():
    # flow.clear_of came after the suites' results and trained policies; at "ends" (the rule
    # before it existed) a suite hashes as it did, at "robots" it is another scene
    import hashlib
    import json

    from crowdbench.scenario import UNHASHED_AT

    spec = resolve_scenario("high_density")
    assert spec.flow.clear_of == UNHASHED_AT[("flow", "clear_of")] == "ends"
    scene = {k: v for k, v in spec.to_dict().items() if k not in ("planners", "reward")}
    del scene["flow"]["clear_of"]  # the definition as it was written before the key existed
    before = hashlib.sha256(json.dumps(scene, sort_keys=True, default=str).encode()).hexdigest()
    assert spec.digest() == before[:16]
    robots = spec.replace(flow={**dataclasses.asdict(spec.flow), "clear_of": "robots"})
    assert robots.digest() != spec.digest()


def test_episode_is_a_pure_function_of_seed_and_index():
    spec = resolve_scenario("high_density")
    a, b = spec.episode(3, 17), spec.episode(3, 17)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.goals, b.goals)
    spec.episode(3, 16)  # drawing another episode first changes nothing
    np.testing.assert_array_equal(spec.episode(3, 17).positions, a.positions)
    assert not np.array_equal(spec.episode(4, 17).positions, a.positions)
    assert not np.array_equal(spec.episode(3, 18).positions, a.positions)


def test_circle_crossing_goals_are_antipodal():
    ep = resolve_scenario("low_density").episode(0, 5)
    np.testing.assert_allclose(ep.goals[1:], -ep.positions[1:])
    r = np.hypot(*ep.positions[1:].T)
    assert np.all(np.abs(r - 4.0) <= math.sqrt(2) * 2.0 + 1e-9)  # offset in [0, 2)^2


def test_randomised_humans_stay_in_range():
    spec = resolve_scenario("high_density").replace(
        humans=[{"count": 12, "radius_range": [0.3, 0.5], "v_pref_range": [0.5, 1.5]}]
    )
    ep = spec.episode(1, 2)
    assert ((ep.radii[1:] >= 0.3) & (ep.radii[1:] <= 0.5)).all()
    assert ((ep.v_max[1:] >= 0.5) & (ep.v_max[1:] <= 1.5)).all()
    assert len(set(ep.radii[1:].round(6))) > 1


def test_scenario_replace_validates():
    with pytest.raises(ConfigError, match="world.dt"):
        resolve_scenario("low_density").replace(world={"dt": -1.0})


def test_obstacle_field_draws_boxes_per_episode_clear_of_the_robot():
    spec = resolve_scenario("obstacle_field")
    a, b = spec.episode(0, 0), spec.episode(0, 1)
    assert len(a.segments) == 4 * spec.layout.n_obstacles
    assert not np.array_equal(a.segments, b.segments)
    np.testing.assert_array_equal(a.segments, spec.episode(0, 0).segments)
    for end in (spec.robots[0].start, spec.robots[0].goal):
        x, y = end
        for x1, y1, x2, y2 in a.segments:  # no box edge within the clearance of a robot end
            assert max(abs(x1 - x), abs(y1 - y)) >= spec.layout.clearance - 1e-9 or (
                max(abs(x2 - x), abs(y2 - y)) >= spec.layout.clearance - 1e-9
            )


def test_multi_robot_suite_has_three_robots_on_the_planner_under_test():
    spec = resolve_scenario("multi_robot")
    assert spec.n_robots == 3 and all(r.planner is None for r in spec.robots)


@pytest.mark.parametrize("name", ["corridor", "bottleneck", "obstacle_field", "square_crossing"])
def test_layouts_generate_many_episodes(name):
    spec = resolve_scenario(name)
    for k in range(60):
        spec.episode(3, k)


def _crowdsim_placement(rng, radius, lo, hi, radii, fixed, fixed_r, gap, walls):
    """CrowdSim's ``generate_circle_crossing_human``, human after human, in plain numpy."""
    starts, goals = np.zeros((len(radii), 2)), np.zeros((len(radii), 2))
    for i, r in enumerate(radii):
        while True:
            a = rng.uniform(0.0, 2 * math.pi)
            p = radius * np.array([math.cos(a), math.sin(a)])
            p = p + np.array([rng.uniform(lo, hi), rng.uniform(lo, hi)])
            others = [(q, radii[j]) for j in range(i) for q in (starts[j], goals[j])]
            others += list(zip(fixed, fixed_r, strict=True))
            near = any(np.hypot(*(p - q)) < r + rq + gap for q, rq in others)
            near_wall = any(
                _point_segment_distance(x, seg) < r + gap for x in (p, -p) for seg in walls
            )
            if not near and not near_wall:
                break
        starts[i], goals[i] = p, -p
    return starts, goals


def test_compiled_circle_placement_draws_what_numpy_draws():
    """``place_on_circle`` is CrowdSim's placement, number for number."""
    from crowdbench.placement import place_on_circle

    radius, lo, hi, gap = 6.0, 0.0, 2.0, 0.25
    fixed = np.array([[0.0, -4.0], [0.0, 4.0]])
    fixed_r = np.full(2, 0.3)
    walls = np.array([[-1.0, 0.5, 1.0, 0.5]])
    for k in range(20):
        radii = np.random.default_rng(k).uniform(0.2, 0.4, 20)
        want_rng = np.random.default_rng([7, k])
        want = _crowdsim_placement(want_rng, radius, lo, hi, radii, fixed, fixed_r, gap, walls)
        got_rng = np.random.default_rng([7, k])
        starts, goals, failed = place_on_circle(
            got_rng, radius, lo, hi, radii, fixed, fixed_r, gap, walls, 2000
        )
        assert failed == -1
        np.testing.assert_array_equal(starts, want[0])
        np.testing.assert_array_equal(goals, want[1])
        assert got_rng.random() == want_rng.random()  # the generator moved on as far


def _crowd(n: int, seed: int) -> Crowd:
    ep = resolve_scenario("high_density").episode(seed, 0)
    return Crowd(
        positions=ep.positions[1:].copy(),
        goals=ep.goals[1:].copy(),
        radii=ep.radii[1:].copy(),
        v_pref=np.linspace(0.5, 1.5, n),
        fixed=np.concatenate([ep.positions[:1], ep.goals[:1]]),
        fixed_r=np.full(2, 0.3),
        walls=np.zeros((0, 4)),
    )


def test_switched_goals_and_respawns_keep_clear_of_the_others():
    layout = resolve_scenario("high_density").layout
    assert isinstance(layout, CircleCrossing)
    rng = np.random.default_rng(0)
    for seed in range(10):
        crowd = _crowd(20, seed)
        for i in range(20):
            goal = layout.new_goal(rng, crowd, i)
            others = [j for j in range(20) if j != i]
            pts = np.concatenate([crowd.positions[others], crowd.goals[others], crowd.fixed])
            rs = np.concatenate([crowd.radii[others], crowd.radii[others], crowd.fixed_r])
            assert (np.hypot(*(pts - goal).T) >= crowd.radii[i] + rs + layout.gap).all()
            # the noise is CrowdSim's: U[-0.5, 0.5) v_pref per axis around the circle
            assert abs(np.hypot(*goal) - layout.radius) <= math.sqrt(2) * 0.5 * crowd.v_pref[i]
            placed = layout.respawn(rng, crowd, i)
            assert placed is not None
            start, end = placed
            np.testing.assert_array_equal(end, -start)
            pts = np.concatenate([crowd.positions, crowd.goals, crowd.fixed])
            rs = np.concatenate([crowd.radii, crowd.radii, crowd.fixed_r])
            assert (np.hypot(*(pts - start).T) >= crowd.radii[i] + rs + layout.gap).all()


def test_a_circle_too_small_for_its_crowd_is_a_config_error():
    layout = CircleCrossing(radius=0.5, start_noise=(0.0, 0.01))
    with pytest.raises(ConfigError, match="could not place human"):
        layout.place(
            np.random.default_rng(0), np.full(5, 0.3), np.zeros((0, 2)), np.zeros(0),
            np.zeros((0, 4)),
        )  # fmt: skip


@pytest.mark.parametrize("suite", ["high_density", "square_crossing", "corridor", "bottleneck"])
def test_new_goals_draw_in_turn_as_new_goal_with_the_goals_written_back(suite):
    """A whole switch time's goals in one call (compiled for the circle) are the goals, and
    the random stream, that calling ``new_goal`` human after human gives."""
    layout = resolve_scenario(suite).layout
    for seed in range(5):
        crowd = _crowd(20, seed)
        humans = np.array([0, 3, 4, 9, 10, 11, 17, 19])
        one_by_one, rng_a = dataclasses.replace(crowd, goals=crowd.goals.copy()), rng_of(seed)
        for j in humans:
            one_by_one.goals[j] = layout.new_goal(rng_a, one_by_one, int(j))
        before = crowd.goals.copy()
        rng_b = rng_of(seed)
        got = layout.new_goals(rng_b, crowd, humans)
        assert got.tobytes() == one_by_one.goals[humans].tobytes()
        np.testing.assert_array_equal(crowd.goals, before)  # the crowd's own are not written
        assert rng_a.random() == rng_b.random()  # the stream went on alike


def rng_of(seed: int) -> np.random.Generator:
    return np.random.default_rng(100 + seed)


def test_a_suite_that_extends_another_holds_only_what_differs(tmp_path):
    variant = tmp_path / "low_crowdsim.yaml"
    variant.write_text(
        "extends: low_density\nname: low_crowdsim\nflow: {clear_of: robots}\nhumans: {count: 6}\n"
    )
    got, want = load(variant).to_dict(), resolve_scenario("low_density").to_dict()
    # mappings merged key by key: the flow and the crowd keep every key they did not change
    want["name"], want["flow"]["clear_of"], want["humans"][0]["count"] = "low_crowdsim", "robots", 6
    assert got == want
    # a chain through a relative path; a list given again replaces the other's whole
    (tmp_path / "again.yaml").write_text(
        "extends: low_crowdsim.yaml\nname: again\nplanners: [orca]\n"
    )
    again = load(tmp_path / "again.yaml")
    assert again.name == "again" and again.flow.clear_of == "robots" and again.planners == ("orca",)
    # the same suite written out whole has the same digest: results compare across the two
    assert again.digest() == resolve_scenario(again.to_dict()).digest()


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("extends: low_density\nflow: {clear_of: robots}\n", ["name:", "a name of its own"]),
        ("extends: nowhere\nname: x\n", ["extends: nowhere", "no such file or shipped suite"]),
        ("extends: [low_density]\nname: x\n", ["extends:", "expected a suite's name"]),
        ("extends: self.yaml\nname: x\n", ["extends: a cycle", "self.yaml -> self.yaml"]),
        ("extends: low_density\nname: x\nflow: {clear_of: nobody}\n", ["flow.clear_of"]),
    ],
)
def test_a_bad_extends_is_one_clear_line(tmp_path, text, fragments):
    path = tmp_path / "self.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    for fragment in fragments:
        assert fragment in message
