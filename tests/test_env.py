"""The PettingZoo env: API conformance, determinism, sensing, visibility, multi-robot."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from conftest import with_humans
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import crowdbench
from crowdbench.registry import make_planner
from crowdbench.scenario import resolve_scenario, shipped_suites
from crowdbench.sim import CrowdSim


@pytest.mark.parametrize("name", sorted(shipped_suites()))
def test_pettingzoo_conformance_on_every_shipped_suite(name):
    parallel_api_test(crowdbench.parallel_env(name), num_cycles=60)
    parallel_seed_test(lambda: crowdbench.parallel_env(name), num_cycles=20)
    api_test(crowdbench.env(name), num_cycles=30)


def test_conformance_with_every_agent_exposed():
    parallel_api_test(crowdbench.parallel_env("low_density", controlled="all"), num_cycles=60)


def _rollout(env, seed, steps=400):
    obs, _ = env.reset(seed=seed)
    trace = []
    rng = np.random.default_rng(0)
    for _ in range(steps):
        if not env.agents:
            break
        actions = {a: rng.uniform(-1, 1, 2) for a in env.agents}
        obs, rew, term, trunc, info = env.step(actions)
        trace.append(
            (
                {a: {k: v.copy() for k, v in o.items()} for a, o in obs.items()},
                dict(rew),
                dict(term),
                dict(trunc),
            )
        )
    return trace, env.sim.positions.copy()


def test_two_runs_with_one_seed_are_identical_over_a_whole_episode():
    a, pa = _rollout(crowdbench.parallel_env("high_density"), seed=7)
    b, pb = _rollout(crowdbench.parallel_env("high_density"), seed=7)
    assert len(a) == len(b) and len(a) > 10
    for (oa, ra, ta, ua), (ob, rb, tb, ub) in zip(a, b, strict=True):
        assert ra == rb and ta == tb and ua == ub
        for agent in oa:
            for key in oa[agent]:
                np.testing.assert_array_equal(oa[agent][key], ob[agent][key])
    np.testing.assert_array_equal(pa, pb)
    c, _ = _rollout(crowdbench.parallel_env("high_density"), seed=8)
    assert not np.array_equal(a[0][0]["robot_0"]["position"], c[0][0]["robot_0"]["position"]) or (
        not np.array_equal(
            a[0][0]["robot_0"]["neighbor_position"], c[0][0]["robot_0"]["neighbor_position"]
        )
    )


def test_reset_without_seed_plays_the_next_episode():
    env = crowdbench.parallel_env("low_density", seed=3)
    env.reset()
    assert (env._seed, env._episode) == (3, 0)
    env.reset()
    assert env._episode == 1
    env.reset(options={"episode": 9})
    first = env.sim.positions.copy()
    env.reset(seed=3, options={"episode": 9})
    np.testing.assert_array_equal(env.sim.positions, first)


def test_robot_senses_humans_within_five_metres_only():
    env = crowdbench.parallel_env("high_density")
    obs, _ = env.reset(seed=0)
    robot = env.sim.positions[0]
    humans = env.sim.positions[1:]
    d = np.linalg.norm(humans - robot, axis=1)
    o = obs["robot_0"]
    n_seen = int(o["neighbor_mask"].sum())
    assert n_seen == int((d < 5.0).sum())
    seen = o["neighbor_position"][:n_seen] + o["position"]
    np.testing.assert_allclose(
        np.sort(np.linalg.norm(seen - robot, axis=1)), np.sort(d[d < 5.0]), atol=1e-5
    )
    assert (o["neighbor_mask"][n_seen:] == 0).all()


def test_humans_do_not_sense_an_invisible_robot():
    for visible in (False, True):
        env = crowdbench.parallel_env("low_density", controlled="all", robot_visible=visible)
        obs, _ = env.reset(seed=0)
        robot = env.sim.positions[0]
        found = False
        for i in range(1, env.sim.n_agents):
            o = obs[f"human_{i - 1}"]
            rel = o["neighbor_position"][o["neighbor_mask"] > 0] + o["position"]
            found |= bool(np.any(np.linalg.norm(rel - robot, axis=1) < 1e-4))
        assert found == visible


def test_invisible_robot_does_not_change_the_crowd():
    # humans' paths are the same whatever the robot does (until it collides): the flow keeps
    # clear of the robot's ends alone (flow.clear_of: ends, the suites'; under robots, a draw
    # near where the robot is is drawn again: test_crowdsims_rule_places_no_human_on_a_robot)
    assert resolve_scenario("low_density").flow.clear_of == "ends"

    def humans_after(action):
        env = crowdbench.parallel_env("low_density", world={"time_limit": 3.0})
        env.reset(seed=2)
        while env.agents:
            env.step({a: np.array(action) for a in env.agents})
        return env.sim.positions[1:]

    np.testing.assert_array_equal(humans_after([0.0, 0.0]), humans_after([0.05, 0.0]))


def test_crowdsims_rule_places_no_human_on_a_robot():
    """Under CrowdSim's rule (flow.clear_of: robots) a respawned human is placed clear of
    where the robot is, by both radii and the layout's gap; the suites' rule (``ends``: the
    robot's start and goal alone) places one within that in these 30 ORCA episodes."""
    base = resolve_scenario("high_density")
    gap = base.layout.gap
    closest = {}
    for clear in ("ends", "robots"):
        spec = base.replace(flow={**dataclasses.asdict(base.flow), "clear_of": clear})
        sim = CrowdSim(spec, robot_planner=make_planner("orca"))
        gaps = []
        for k in range(30):
            sim.reset(0, k)
            before = sim.positions.copy()
            while not sim.done:
                sim.step(sim.planned(sim.observations()))
                now = sim.positions
                placed = np.flatnonzero(np.hypot(*(now[1:] - before[1:]).T) > 1.0) + 1
                gaps += list(np.hypot(*(now[placed] - now[0]).T) - sim.radii[placed] - sim.radii[0])
                before = now.copy()
        assert len(gaps) > 100  # respawns happen all the time at high density
        closest[clear] = min(gaps)
    assert closest["robots"] >= gap - 1e-9
    assert closest["ends"] < gap


def test_multi_robot_episode():
    spec = resolve_scenario("low_density").replace(
        robots=[
            {"start": [0.0, -4.0], "goal": [0.0, 4.0]},
            {"start": [-4.0, 0.5], "goal": [4.0, 0.5]},
            {"start": [4.0, -0.5], "goal": [-4.0, -0.5], "planner": "linear"},
        ]
    )
    env = crowdbench.parallel_env(spec)
    obs, _ = env.reset(seed=1)
    assert env.agents == ["robot_0", "robot_1"]  # robot_2 has its own planner
    outcomes = {}
    while env.agents:
        acts = {}
        for a in env.agents:
            o = obs[a]
            d = o["goal"] - o["position"]
            acts[a] = d / max(1.0, np.linalg.norm(d))
        obs, rew, term, trunc, info = env.step(acts)
        for a in term:
            if a.startswith("robot") and (term[a] or trunc[a]):
                outcomes[a] = info[a]["event"]
    assert set(outcomes) == {"robot_0", "robot_1"}
    assert all(v in ("success", "collision", "timeout") for v in outcomes.values())
    # robots sense each other
    env.reset(seed=1)
    o = env._observe(["robot_0"])["robot_0"]
    assert o["neighbor_mask"].sum() >= 1


def test_user_controls_one_human_while_the_crowd_runs_itself():
    env = crowdbench.parallel_env(
        "low_density", controlled=["human_2"], robot_planner=crowdbench.make_planner("linear")
    )
    obs, _ = env.reset(seed=0)
    assert env.agents == ["human_2"]
    start = env.sim.positions[3].copy()
    env.step({"human_2": np.array([0.0, 0.0])})
    np.testing.assert_allclose(env.sim.positions[3], start, atol=1e-9)


def test_swept_collision_through_the_env():
    # substeps=1: a human and the robot swap places within one step, never overlapping at ends
    spec = with_humans("low_density").replace(
        humans=[{"count": 0}],
        robots=[
            {"start": [0.0, -0.5], "goal": [0.0, 4.0], "v_max": 4.0},
            {"start": [0.0, 0.5], "goal": [0.0, -4.0], "v_max": 4.0, "planner": "linear"},
        ],
        world={"substeps": 1},
    )
    env = crowdbench.parallel_env(spec)
    env.reset(seed=0)
    _, _, term, _, info = env.step({"robot_0": np.array([0.0, 4.0])})
    assert term["robot_0"] and info["robot_0"]["event"] == "collision"
    assert info["robot_0"]["collision_with"] == ["robot"]


def test_rewards_follow_spec_section_5():
    env = crowdbench.parallel_env(with_humans("low_density"))
    obs, _ = env.reset(seed=0)
    to_goal = obs["robot_0"]["goal"] - obs["robot_0"]["position"]  # a random end, 8 m or more
    _, rew, _, _, info = env.step({"robot_0": to_goal / np.linalg.norm(to_goal)})
    terms = info["robot_0"]["reward_terms"]
    # 1 m/s to the goal for 0.25 s, c = 2 (the default, CrowdNav++'s scale)
    assert np.isclose(terms["progress"], 0.5, atol=1e-6)
    assert np.isclose(rew["robot_0"], terms["total"])


def test_render_rgb_array():
    env = crowdbench.parallel_env("low_density", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3


def test_unicycle_robot_turns_at_most_its_turn_rate():
    spec = with_humans("low_density").replace(
        humans=[{"count": 0}],
        robots=[
            {
                "start": [0.0, -4.0],
                "goal": [0.0, 4.0],
                "kinematics": "unicycle",
                "max_turn_rate": 1.0,
            }
        ],
    )
    env = crowdbench.parallel_env(spec)
    env.reset(seed=0)
    assert env.action_space("robot_0").low.tolist() == [0.0, -1.0]
    heading0 = env.sim.headings[0]  # faces its goal: +y
    assert np.isclose(heading0, np.pi / 2)
    env.step({"robot_0": np.array([1.0, 5.0])})  # asks 5 rad/s, gets 1
    assert np.isclose(env.sim.headings[0], np.pi / 2 + 0.25)
    moved = env.sim.positions[0] - np.array([0.0, -4.0])
    assert np.isclose(np.linalg.norm(moved), 0.25)
    assert np.isclose(np.arctan2(moved[1], moved[0]), np.pi / 2 + 0.25)
    parallel_api_test(crowdbench.parallel_env(spec), num_cycles=40)
    # a planner's velocity command: the robot turns toward it, never sideways at once
    sim = crowdbench.parallel_env(spec, controlled=[], robot_planner=_Sideways()).sim
    sim.reset(0, 0)
    sim.step(sim.planned(sim.observations()))
    assert np.isclose(sim.headings[0], np.pi / 2 - 0.25)  # asked for 0 rad (east)
    step = sim.positions[0] - np.array([0.0, -4.0])
    assert np.isclose(np.linalg.norm(step), 0.25 * np.cos(np.pi / 2 - 0.25))


class _Sideways(crowdbench.Planner):
    def act(self, obs):
        return np.tile([1.0, 0.0], (len(obs["position"]), 1))


@pytest.mark.parametrize("controlled", ["all", "robots"])  # the robot beside ORCA's crowd
def test_writing_into_an_observation_changes_nothing_else(controlled):
    """An agent's observation is its own: scribbling over it (every agent's, every step)
    leaves the episode, the other agents' observations and the next steps as they were."""

    def play(scribble: bool) -> list:
        env = crowdbench.parallel_env("high_density", controlled=controlled)
        obs, _ = env.reset(seed=5)
        rng, trace = np.random.default_rng(1), []
        for _ in range(40):
            if not env.agents:
                break
            actions = {a: rng.uniform(-1, 1, 2) for a in env.agents}
            kept = {a: {k: v.copy() for k, v in o.items()} for a, o in obs.items()}
            if scribble:
                for o in obs.values():
                    for v in o.values():
                        v[...] = 123.0
            obs, rew, *_ = env.step(actions)
            trace.append((kept, rew, env.sim.positions.copy()))
        return trace

    clean, dirty = play(False), play(True)
    assert len(clean) == len(dirty) > 10
    for (oa, ra, pa), (ob, rb, pb) in zip(clean, dirty, strict=True):
        assert ra == rb
        np.testing.assert_array_equal(pa, pb)
        for agent in oa:
            for key in oa[agent]:
                np.testing.assert_array_equal(oa[agent][key], ob[agent][key])


@pytest.mark.parametrize(
    ("controlled", "message"),
    [
        (None, "controlled must be 'robots', 'all' or a list of agent names, not None"),
        ("robot_0", "controlled must be 'robots', 'all' or a list of agent names"),
        (["robot_0", "human_99"], "unknown agents ['human_99']"),
    ],
)
def test_a_bad_controlled_argument_says_what_is_allowed(controlled, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        crowdbench.parallel_env("low_density", controlled=controlled)
