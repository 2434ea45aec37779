"""CrowdBatch and CrowdSim: a batch of worlds steps exactly as each world alone."""

from __future__ import annotations

import numpy as np
import pytest

from crowdbench.kinematics import TINY32, clip_speed_kernel
from crowdbench.registry import make_planner
from crowdbench.scenario import resolve_scenario
from crowdbench.sim import (
    CrowdBatch,
    CrowdSim,
    join,
    observe_many,
    planned_many,
    step_many,
    worlds_of,
)


def make_sims(name: str, n: int, controlled=(), **changes) -> list[CrowdSim]:
    spec = resolve_scenario(name)
    if changes:
        spec = spec.replace(**changes)
    sims = [
        CrowdSim(spec, robot_planner=make_planner("orca"), controlled=controlled) for _ in range(n)
    ]
    for b, sim in enumerate(sims):
        sim.reset(b, 0)
    return sims


def state(sim: CrowdSim) -> tuple:
    return (
        sim.positions.tobytes(),
        sim.velocities.tobytes(),
        sim.goals.tobytes(),
        sim.headings.tobytes(),
        tuple(sim.robot_outcome),
        sim.t_step,
    )


@pytest.mark.parametrize(
    ("name", "controlled", "changes"),
    [
        ("high_density", (), {}),
        ("bottleneck", (0, 4), {}),
        # the curvature term: worlds restart at different steps, so some lack four positions
        ("high_density", (0,), {"reward": {"w_smooth": 0.2}}),
    ],
)
def test_step_many_steps_each_world_as_it_would_alone(name, controlled, changes):
    batch = make_sims(name, 3, controlled, **changes)
    alone = make_sims(name, 3, controlled, **changes)
    rng = np.random.default_rng(0)
    for t in range(40):
        actions = rng.uniform(-1.5, 1.5, (3, len(controlled), 2)) if controlled else None
        got = step_many(batch, actions)
        for b, sim in enumerate(alone):
            desired = sim.planned(sim.observations())
            if controlled:
                desired[sim.controlled] = actions[b]
            want = sim.step(desired)
            assert state(batch[b]) == state(sim)
            for field in ("rewards", "d_human", "d_wall", "collision", "success", "terminated"):
                assert getattr(got[b], field).tobytes() == getattr(want, field).tobytes(), field
            assert got[b].truncated == want.truncated
            for key, value in want.reward_terms.items():
                assert got[b].reward_terms[key].tobytes() == value.tobytes(), key
        for b, (x, y) in enumerate(zip(batch, alone, strict=True)):
            if x.done:  # restart both on the next episode
                x.reset(b, t + 1)
                y.reset(b, t + 1)


def test_observe_many_and_planned_many_stack_each_world():
    sims = make_sims("bottleneck", 3)
    for _ in range(5):
        step_many(sims)
    rows = np.array([0, 3, 4])
    got = observe_many(sims, rows, max_neighbors=4, max_obstacles=2)
    per_world = [sim.rows_of(sim.observations(), rows, 4, 2) for sim in sims]
    for key, value in got.items():
        np.testing.assert_array_equal(value, np.concatenate([o[key] for o in per_world]))
    desired = planned_many(sims)
    for b, sim in enumerate(sims):
        np.testing.assert_array_equal(desired[b], sim.planned(sim.observations()))


def test_a_batch_owns_its_worlds_and_planners():
    spec = resolve_scenario("bottleneck")
    batch = CrowdBatch(spec, 3, robot_planner=make_planner("orca"))
    sims = worlds_of(batch)
    for b in range(3):
        batch.reset(b, b, 0)
    alone = make_sims("bottleneck", 3)
    for t in range(30):
        got = batch.step(batch.planned())
        for b, sim in enumerate(alone):
            want = sim.step(sim.planned(sim.observations()))
            assert state(sims[b]) == state(sim)
            assert got.world(b).rewards.tobytes() == want.rewards.tobytes()
            assert got.world(b).d_wall.tobytes() == want.d_wall.tobytes()
        for b, (x, y) in enumerate(zip(sims, alone, strict=True)):
            if x.done:
                x.reset(b, t + 1)
                y.reset(b, t + 1)
    assert join(sims) is batch
    assert all(sim.groups is batch.scene.groups for sim in sims)


def test_one_world_of_a_batch_steps_alone_as_it_would_in_its_own_batch():
    batch, alone = make_sims("high_density", 3), make_sims("high_density", 3)
    step_many(batch)  # the sims join one batch
    step_many(alone[1:2])
    for _ in range(10):
        sim, other = batch[1], alone[1]
        sim.step(sim.planned(sim.observations()))
        other.step(other.planned(other.observations()))
        assert state(sim) == state(other)
    assert batch[0].t_step == batch[2].t_step == 1  # its neighbours did not move
    assert len(batch[1].robot_history) == 12


def test_a_world_of_a_batch_joins_no_other():
    sims = make_sims("high_density", 3)
    step_many(sims)
    with pytest.raises(ValueError, match="world of a batch of 3"):
        step_many(sims[:2])
    with pytest.raises(ValueError, match="only one world"):
        step_many([sims[0], sims[0]])


def test_a_batch_must_share_one_layout():
    low = CrowdSim(resolve_scenario("low_density"), robot_planner=make_planner("orca"))
    high = CrowdSim(resolve_scenario("high_density"), robot_planner=make_planner("orca"))
    with pytest.raises(ValueError, match="does not share"):
        step_many([low, high])
    with pytest.raises(ValueError, match="actions"):
        step_many(make_sims("high_density", 2, (0,)), np.zeros((2, 2, 2)))


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_speed_clip_is_the_vectorised_expression(dtype):
    rng = np.random.default_rng(1)
    desired = rng.normal(0.0, 2.0, (3, 50, 2)) * 10.0 ** rng.integers(-14, 1, (3, 50, 1))
    desired = desired.astype(dtype)
    v_max = rng.uniform(0.5, 1.5, (3, 50))
    out = np.empty((3, 50, 2))
    assert clip_speed_kernel(desired, v_max, TINY32 if dtype == np.float32 else 1e-12, out)
    for b in range(3):
        speed = np.linalg.norm(desired[b], axis=1)
        scale = np.minimum(1.0, v_max[b] / np.maximum(speed, 1e-12))
        assert out[b].tobytes() == (desired[b] * scale[:, None]).tobytes()
    desired[1, 7, 0] = np.inf
    assert not clip_speed_kernel(desired, v_max, 1e-12, out)


def test_step_checks_the_desired_velocities():
    sim = make_sims("high_density", 1)[0]
    with pytest.raises(ValueError, match="finite"):
        sim.step(np.full((sim.n_agents, 2), np.nan))
    with pytest.raises(ValueError, match="per world"):
        sim.step(np.zeros((sim.n_agents, 3)))
    assert sim.t_step == 0  # nothing moved


def test_worlds_with_different_walls_batch_together():
    batch, alone = make_sims("bottleneck", 3), make_sims("bottleneck", 3)
    for sims in (batch, alone):  # world 1 keeps two of its walls, world 2 none
        for b, keep in ((1, 2), (2, 0)):
            world = sims[b].world
            world.reset(world.positions, sims[b].radii, world.segments[:keep])
    for _ in range(10):
        got = observe_many(batch)
        want = [sim.observations() for sim in alone]
        for key, value in got.items():
            np.testing.assert_array_equal(value, np.concatenate([o[key] for o in want]))
        results = step_many(batch)
        for b, sim in enumerate(alone):
            res = sim.step(sim.planned(want[b]))
            assert state(batch[b]) == state(sim)
            assert results[b].d_wall.tobytes() == res.d_wall.tobytes()


def test_an_arrived_human_is_replaced_by_a_freshly_placed_one():
    # one human, no goal switches: it crosses the circle, arrives and is placed anew
    spec = resolve_scenario("low_density").replace(
        humans=[{"count": 1}], flow={"switch_prob": 0.0, "on_arrival": "respawn"}
    )
    sim = CrowdSim(spec, robot_planner=make_planner("linear"))
    sim.reset(0, 0)
    layout = spec.layout
    respawns = 0
    while sim.t_step < 120:
        before = sim.positions[1].copy()
        goal_before = sim.goals[1].copy()
        sim.step(sim.planned(sim.observations()))
        if np.hypot(*(sim.positions[1] - before)) > 0.5:  # moved farther than it can walk
            respawns += 1
            assert np.hypot(*(before - goal_before)) <= 0.5  # it had walked to its goal
            np.testing.assert_array_equal(sim.goals[1], -sim.positions[1])
            np.testing.assert_array_equal(sim.velocities[1], [0.0, 0.0])
            # on the circle, with CrowdSim's offset in [0, 2)^2
            assert abs(np.hypot(*sim.positions[1]) - layout.radius) <= 2.0 * np.sqrt(2)
            # the next step moves it from where it was placed
            placed = sim.positions[1].copy()
            sim.step(sim.planned(sim.observations()))
            assert np.hypot(*(sim.positions[1] - placed)) <= 0.25 + 1e-6
    assert respawns >= 2


def test_the_crowd_is_the_same_whatever_drives_the_robot():
    # the robot is invisible and new goals and respawns avoid only its start and goal, so
    # episode (s, k) is one crowd for every planner, until a robot's collision pushes someone
    spec = resolve_scenario("high_density")
    for k in range(3):
        sims = [CrowdSim(spec, robot_planner=make_planner(p)) for p in ("linear", "orca")]
        for sim in sims:
            sim.reset(4, k)
        for _ in range(120):
            results = [sim.step(sim.planned(sim.observations())) for sim in sims]
            if any(r.collision.any() for r in results):
                break
            a, b = (sim.positions[1:].tobytes() for sim in sims)
            assert a == b
            assert sims[0].goals[1:].tobytes() == sims[1].goals[1:].tobytes()


def test_step_end_check_misses_a_pass_that_the_swept_check_sees():
    # one physics substep, so nothing touches at its ends: the robot passes 0.5 m from a
    # standing human's centre (0.1 m of overlap halfway) and is 0.107 m clear at both ends
    spec = resolve_scenario("low_density").replace(humans=[{"count": 1, "planner": "linear"}])
    results = {}
    for check in ("swept", "step_end"):
        world = {**spec.to_dict()["world"], "collision_check": check, "substeps": 1}
        sim = CrowdSim(spec.replace(world=world), controlled=(0, 1))
        sim.reset(0, 0)
        sim.world.place(0, np.array([-0.5, 0.0]))
        sim.world.place(1, np.array([0.0, 0.5]))
        sim.v_max[:] = 4.0
        results[check] = sim.step(np.array([[4.0, 0.0], [0.0, 0.0]]))
    assert results["swept"].collision[0]
    assert results["swept"].d_human[0] == pytest.approx(-0.1)
    assert not results["step_end"].collision[0]
    assert results["step_end"].d_human[0] == pytest.approx(np.sqrt(0.5) - 0.6)


def test_an_episode_longer_than_the_history_room_keeps_every_position():
    from crowdbench.batch_state import HISTORY_STEPS

    # a robot that stands still until a time limit past the history's first allocation
    steps = HISTORY_STEPS + 40
    world = {**resolve_scenario("low_density").to_dict()["world"], "time_limit": steps * 0.25}
    batch = make_sims("low_density", 2, (0,), world=world)
    step_many(batch)  # the sims join one batch; world 1 restarts later than world 0
    batch[1].reset(1, 1)
    seen = [batch[0].robot_history, [batch[1].positions[:1].copy()]]
    while not batch[0].done:
        step_many(batch, np.zeros((2, 1, 2)))
        for b in range(2):
            seen[b].append(batch[b].positions[:1].copy())
    assert batch[0].t_step == steps
    assert batch[0].robot_outcome == ["timeout"]
    for b in range(2):
        np.testing.assert_array_equal(np.stack(batch[b].robot_history), np.stack(seen[b]))
    alone = make_sims("low_density", 1, (0,), world=world)[0]
    while not alone.done:  # one world, stepped alone past the room too
        alone.step(np.zeros((alone.n_agents, 2)))
    assert len(alone.robot_history) == steps + 1
