"""ORCA against RVO2 (pyrvo), bit for bit, and its behaviour on hand-built scenes."""

from __future__ import annotations

import numpy as np
import pytest

from crowdbench.config import ConfigError
from crowdbench.observation import observe
from crowdbench.planner import preferred_velocity
from crowdbench_planners.orca import CROWDSIM_INFLATION, ORCA, RVO2_PLAIN, ORCAFull

DT = 0.25
F32 = np.float32


def circle_scene(n: int, seed: int) -> tuple[np.ndarray, ...]:
    """Jittered circle crossing: positions, goals (m), radii (m), speed limits (m/s), float32."""
    rng = np.random.default_rng(seed)
    ring = max(4.0, 0.15 * n)
    angle = np.arange(n) * 2.0 * np.pi / n
    pos = ring * np.stack([np.cos(angle), np.sin(angle)], axis=1) + rng.uniform(-0.1, 0.1, (n, 2))
    goal = -pos + rng.uniform(-0.1, 0.1, (n, 2))
    radius = rng.uniform(0.25, 0.35, n)
    v_max = rng.uniform(0.9, 1.3, n)
    return tuple(a.astype(F32) for a in (pos, goal, radius, v_max))


def observe_all(planner, pos, vel, goal, v_max, radius, segments=None):
    sensing = planner.sensing()
    n = pos.shape[0]
    return observe(
        pos,
        vel,
        goal,
        v_max,
        np.zeros(n, F32),
        radius,
        np.arange(n),
        np.full(n, sensing.range, F32),
        n - 1 if sensing.max_neighbors is None else sensing.max_neighbors,  # None: all
        segments=segments,
        max_obstacles=sensing.max_obstacles,
    )


def simulate(planner, pos, goal, radius, v_max, steps, segments=None):
    """Run ``planner`` on every agent, integrating ``p += v * dt`` in float32 as RVO2 does."""
    planner.reset(pos.shape[0], DT)
    p, v = pos.copy(), np.zeros_like(pos)
    traj, vels = [], []
    for _ in range(steps):
        v = planner.act(observe_all(planner, p, v, goal, v_max, radius, segments))
        p = p + v * F32(DT)
        traj.append(p)
        vels.append(v)
    return np.array(traj), np.array(vels)


def simulate_rvo2(planner, pos, goal, radius, v_max, steps, segments=None):
    """The same scene in RVO2, each segment a 2-vertex obstacle, same preferred velocities.

    Radii are inflated as CrowdSim inflates them before it hands them to RVO2 (in float32, as
    RVO2 stores them), and ``max_neighbors`` None is every agent, as CrowdSim sets it.
    """
    pyrvo = pytest.importorskip("pyrvo")
    p = planner.params
    sim = pyrvo.RVOSimulator()
    sim.set_time_step(DT)
    n = pos.shape[0]
    for i in range(n):
        sim.add_agent(
            pos[i].tolist(),
            p.neighbor_dist,
            n if p.max_neighbors is None else p.max_neighbors,
            p.time_horizon,
            p.time_horizon_obst,
            float(F32(radius[i]) + F32(p.radius_inflation)),
            float(v_max[i]),
            (0.0, 0.0),
        )
    for seg in [] if segments is None else segments:
        sim.add_obstacle([seg[:2].tolist(), seg[2:].tolist()])
    sim.process_obstacles()
    n = pos.shape[0]
    rp = pos.copy()
    traj, vels = [], []
    for _ in range(steps):
        pref = preferred_velocity({"goal": goal, "position": rp, "v_max": v_max[:, None]})
        for i in range(n):
            sim.set_agent_pref_velocity(i, pref[i].tolist())
        sim.do_step()
        rp = np.array([sim.get_agent_position(i).to_tuple() for i in range(n)], F32)
        traj.append(rp)
        vels.append(np.array([sim.get_agent_velocity(i).to_tuple() for i in range(n)], F32))
    return np.array(traj), np.array(vels)


def assert_bit_equal(ours, ref):
    (traj, vel), (ref_traj, ref_vel) = ours, ref
    differ = np.nonzero((traj != ref_traj).any(axis=(1, 2)) | (vel != ref_vel).any(axis=(1, 2)))[0]
    assert differ.size == 0, (
        f"diverges from RVO2 at step {differ[0]}: max |dp| {np.abs(traj - ref_traj).max()}"
    )


@pytest.mark.parametrize("params", [{}, RVO2_PLAIN], ids=["crowdsim", "rvo2_plain"])
@pytest.mark.parametrize(("n", "steps"), [(5, 200), (20, 200), (100, 100)])
def test_circle_scenes_match_rvo2_bit_for_bit(n, steps, params):
    pos, goal, radius, v_max = circle_scene(n, seed=n)
    planner = ORCA(**params)
    ours = simulate(planner, pos, goal, radius, v_max, steps)
    assert_bit_equal(ours, simulate_rvo2(planner, pos, goal, radius, v_max, steps))
    # the scene exercised avoidance: velocities left the straight-to-goal ones
    straight = simulate(ORCA(max_neighbors=0), pos, goal, radius, v_max, steps)
    assert np.abs(ours[0] - straight[0]).max() > 0.5


def test_overlapping_start_matches_rvo2_bit_for_bit():
    # agents dropped on top of each other take RVO2's collision branch (invTimeStep)
    rng = np.random.default_rng(3)
    n = 20
    pos = rng.uniform(-1.5, 1.5, (n, 2)).astype(F32)
    goal = rng.uniform(-6.0, 6.0, (n, 2)).astype(F32)
    dist = np.linalg.norm(pos[:, None] - pos[None], axis=2) + np.eye(n) * 9.0
    assert (dist < 0.6).any()
    radius, v_max = np.full(n, 0.3, F32), rng.uniform(0.9, 1.3, n).astype(F32)
    planner = ORCA()
    ours = simulate(planner, pos, goal, radius, v_max, 150)
    assert_bit_equal(ours, simulate_rvo2(planner, pos, goal, radius, v_max, 150))


def test_agent_slides_along_wall_without_crossing_it_as_rvo2():
    wall = np.array([[-5.0, 0.0, 5.0, 0.0]], F32)
    pos, goal = np.array([[0.3, -3.0]], F32), np.array([[2.0, 3.0]], F32)
    radius, v_max = np.array([0.3], F32), np.array([1.0], F32)
    planner = ORCA()
    ours = simulate(planner, pos, goal, radius, v_max, 120, wall)
    assert_bit_equal(ours, simulate_rvo2(planner, pos, goal, radius, v_max, 120, wall))
    traj = ours[0][:, 0]
    assert traj[:, 1].max() <= -0.3 + 1e-3  # the disc stays on its side of the wall
    assert traj[-1, 0] == pytest.approx(2.0, abs=1e-3)  # slid along it below the goal


def test_agent_stops_at_wall_in_front_of_goal():
    wall = np.array([[-5.0, 0.0, 5.0, 0.0]], F32)
    pos, goal = np.array([[0.0, -3.0]], F32), np.array([[0.0, 3.0]], F32)
    radius, v_max = np.array([0.3], F32), np.array([1.0], F32)
    traj, vel = simulate(ORCA(), pos, goal, radius, v_max, 100, wall)
    assert traj[:, 0, 1].max() <= -0.3 + 1e-3
    assert np.abs(vel[-1]).max() < 1e-2  # creeping to a halt: ORCA allows |v| ~ gap / horizon


@pytest.mark.parametrize("params", [{}, RVO2_PLAIN], ids=["crowdsim", "rvo2_plain"])
def test_walls_and_crowd_match_rvo2_bit_for_bit(params):
    rng = np.random.default_rng(1)
    corridor = np.array([[-10.0, -2.0, 10.0, -2.0], [10.0, 2.0, -10.0, 2.0]], F32)
    n = 16
    start_x = np.concatenate([rng.uniform(-9, -6, n // 2), rng.uniform(6, 9, n // 2)])
    pos = np.stack([start_x, rng.uniform(-1.5, 1.5, n)], axis=1).astype(F32)
    goal = pos * np.array([-1.0, 1.0], F32)
    radius, v_max = rng.uniform(0.25, 0.35, n).astype(F32), rng.uniform(0.9, 1.3, n).astype(F32)
    planner = ORCA(**params)
    ours = simulate(planner, pos, goal, radius, v_max, 200, corridor)
    assert_bit_equal(ours, simulate_rvo2(planner, pos, goal, radius, v_max, 200, corridor))
    if params:
        # RVO2's own agents stay inside; inflated ones, packed tighter, press into the walls
        # in RVO2 as here (in crowdbench's world the walls are solid: nobody passes them)
        assert (np.abs(ours[0][..., 1]) + radius <= 2.0 + 1e-3).all()


def test_oblique_wall_close_to_rvo2():
    # RVO2 takes b - a in the world frame, we from the relative end points: ulp-level drift
    wall = np.array([[-4.0, -1.0, 4.0, 1.5]], F32)
    pos = np.array([[0.2, -4.0], [1.0, -3.5], [-1.5, -3.0]], F32)
    goal = np.array([[1.0, 4.0], [3.0, 4.0], [-3.0, 4.0]], F32)
    radius, v_max = np.array([0.3, 0.3, 0.25], F32), np.array([1.0, 1.2, 0.9], F32)
    planner = ORCA()
    traj, vel = simulate(planner, pos, goal, radius, v_max, 200, wall)
    ref_traj, ref_vel = simulate_rvo2(planner, pos, goal, radius, v_max, 200, wall)
    assert np.abs(traj - ref_traj).max() < 1e-4
    assert np.abs(vel - ref_vel).max() < 1e-4


def head_on(planners, offset=0.0, speed=1.0, steps=80):
    """Two agents swapping places along x, each driven by its own planner; returns gaps (m)."""
    pos = np.array([[-4.0, 0.0], [4.0, offset]], F32)
    goal = np.array([[4.0, 0.0], [-4.0, offset]], F32)
    radius, v_max = np.full(2, 0.3, F32), np.array([1.0, speed], F32)
    for planner in planners:
        planner.reset(1, DT)
    p, v = pos.copy(), np.zeros_like(pos)
    gaps = []
    for _ in range(steps):
        obs = observe_all(planners[0], p, v, goal, v_max, radius)
        v = np.concatenate(
            [pl.act({k: a[i : i + 1] for k, a in obs.items()}) for i, pl in enumerate(planners)]
        )
        p = p + v * F32(DT)
        gaps.append(np.linalg.norm(p[0] - p[1]) - 0.6)
    return p, np.array(gaps)


@pytest.mark.parametrize("offset", [0.0, 0.05])
def test_head_on_pair_passes_without_overlap(offset):
    pos = np.array([[-4.0, 0.0], [4.0, offset]], F32)
    goal = np.array([[4.0, 0.0], [-4.0, offset]], F32)
    radius, v_max = np.full(2, 0.3, F32), np.full(2, 1.0, F32)
    planner = ORCA()
    ours = simulate(planner, pos, goal, radius, v_max, 80)
    assert_bit_equal(ours, simulate_rvo2(planner, pos, goal, radius, v_max, 80))
    traj = ours[0]
    assert (np.linalg.norm(traj[:, 0] - traj[:, 1], axis=1) >= 0.6).all()
    if offset:
        np.testing.assert_allclose(traj[-1], goal, atol=1e-3)
    else:
        # exactly symmetric: they slow down face to face, as in RVO2 (ORCA's known deadlock)
        assert traj[-1, 0, 0] < traj[-1, 1, 0]
        assert np.abs(ours[1][-1]).max() < 0.05


def test_velocity_change_is_responsibility_times_u():
    # both move at their preferred velocity on a collision course: the ORCA line passes
    # through v + responsibility * u and u is normal to it, so the change scales with the share
    pos = np.array([[-2.0, 0.0], [2.0, 0.1]], F32)
    vel = np.array([[1.0, 0.0], [-1.0, 0.0]], F32)
    goal = np.array([[8.0, 0.0], [-8.0, 0.1]], F32)
    radius, v_max = np.full(2, 0.3, F32), np.full(2, 1.0, F32)
    changes = []
    for share in (0.5, 1.0):
        planner = ORCA(responsibility=share)
        planner.reset(2, DT)
        obs = observe_all(planner, pos, vel, goal, v_max, radius)
        changes.append(planner.act(obs)[0] - vel[0])
    assert np.linalg.norm(changes[0]) > 0.01
    np.testing.assert_allclose(changes[1], 2.0 * changes[0], rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize(("offset", "speed"), [(0.0, 1.0), (0.1, 1.5), (0.3, 1.0)])
def test_full_responsibility_avoids_an_agent_that_does_not_react(offset, speed):
    blind = ORCA(max_neighbors=0)  # walks straight on, as a human blind to the robot
    _, gaps = head_on([ORCA(responsibility=1.0), blind], offset, speed)
    assert gaps.min() > -1e-4


def test_responsibility_changes_the_velocity():
    pos, goal, radius, v_max = circle_scene(6, seed=0)
    half, full = ORCA(), ORCA(responsibility=1.0)
    for planner in (half, full):
        planner.reset(6, DT)
    obs = observe_all(half, pos * F32(0.3), np.zeros_like(pos), goal, v_max, radius)
    assert not np.array_equal(half.act(obs), full.act(obs))


def test_batch_rows_are_independent():
    planner = ORCA(max_neighbors=4)  # one observation width for both worlds
    planner.reset(25, DT)
    worlds = [circle_scene(n, seed=n) for n in (5, 20)]
    obs = [
        observe_all(planner, pos * F32(0.5), -pos * F32(0.1), goal, v_max, radius)
        for pos, goal, radius, v_max in worlds
    ]
    stacked = {k: np.concatenate([o[k] for o in obs]) for k in obs[0]}
    np.testing.assert_array_equal(
        planner.act(stacked), np.concatenate([planner.act(o) for o in obs])
    )


def test_output_is_float32_within_speed_limit():
    pos, goal, radius, v_max = circle_scene(20, seed=2)
    planner = ORCA()
    planner.reset(20, DT)
    out = planner.act(observe_all(planner, pos * F32(0.4), np.zeros_like(pos), goal, v_max, radius))
    assert out.dtype == np.float32 and out.shape == (20, 2)
    # on the speed circle up to float32 rounding (RVO2's linearProgram1 rounds the same way)
    assert (np.linalg.norm(out, axis=1) <= v_max * (1 + 1e-5)).all()


def test_params_sensing_and_variants():
    orca, full = ORCA(), ORCAFull()
    # CrowdSim's ORCA: reciprocal, 0.01 + 0.15 m inflation, every neighbour within 10 m
    assert orca.params.responsibility == 0.5 and orca.params.safety_margin == 0.0
    assert orca.params.radius_inflation == CROWDSIM_INFLATION == 0.16
    assert full.params.responsibility == 1.0
    assert (orca.params.neighbor_dist, orca.params.max_neighbors) == (10.0, None)
    assert orca.sensing().max_neighbors is None
    assert ORCA(**RVO2_PLAIN).params.radius_inflation == 0.0
    assert (orca.params.time_horizon, orca.params.time_horizon_obst) == (5.0, 5.0)
    s = ORCA(neighbor_dist=4.0, max_neighbors=6).sensing()
    assert (s.range, s.max_neighbors, s.max_obstacles) == (4.0, 6, 16)
    rows = {r["name"]: r for r in ORCA.describe_params()}
    assert rows["time_horizon"]["unit"] == "s" and rows["safety_margin"]["unit"] == "m"
    assert all(r["doc"] for r in rows.values())
    with pytest.raises(ConfigError, match="time_horizn"):
        ORCA(time_horizn=2.0)
    with pytest.raises(ConfigError, match="responsibility"):
        ORCA(responsibility=0.0)


def test_safety_margin_keeps_a_larger_gap():
    blind = ORCA(max_neighbors=0)
    plain = {**RVO2_PLAIN, "responsibility": 1.0}
    _, gaps = head_on([ORCA(**plain, safety_margin=0.05), blind], offset=0.1)
    _, gaps_no_margin = head_on([ORCA(**plain), blind], offset=0.1)
    assert gaps.min() > 0.05 - 1e-3
    assert gaps.min() > gaps_no_margin.min()


def test_inflation_counts_for_both_agents():
    # CrowdSim inflates this agent's radius and the other's: 0.32 m of clearance per pair
    blind = ORCA(max_neighbors=0)
    _, gaps = head_on([ORCA(responsibility=1.0), blind], offset=0.1)
    _, plain = head_on([ORCA(**RVO2_PLAIN, responsibility=1.0), blind], offset=0.1)
    assert gaps.min() > 2 * CROWDSIM_INFLATION - 1e-3
    assert plain.min() < 0.05
