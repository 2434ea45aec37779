"""The social force planner against hand-derived forces, and its qualitative behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crowdbench.config import ConfigError
from crowdbench.observation import observe
from crowdbench.registry import resolve
from crowdbench_planners.social_force import SocialForce

R = 0.3  # m: every disc of docs/definitions.md §1
DT = 0.25  # s: the control step of docs/definitions.md §1
V0, SIGMA, DT_S = 2.1, 0.3, 2.0  # agent potential: m^2/s^2, m, s
U0, R_WALL = 10.0, 0.2  # wall potential: m^2/s^2, m
TAU = 0.5  # s
COS_PHI = math.cos(math.radians(100.0))
BIAS = math.radians(5.0)


def scene(positions, velocities, goals, *, segments=None, observers=None, v_max=1.0):
    """Observations of ``observers`` (default all) from raw arrays, via the env's builder."""
    positions = np.asarray(positions, dtype=np.float64)
    n = positions.shape[0]
    observers = np.arange(n) if observers is None else np.asarray(observers)
    return observe(
        positions,
        np.asarray(velocities, dtype=np.float64),
        np.asarray(goals, dtype=np.float64),
        np.full(n, v_max),
        np.zeros(n),
        np.full(n, R),
        observers,
        np.full(observers.shape[0], 5.0),
        20,
        segments=None if segments is None else np.asarray(segments, dtype=np.float64),
        max_obstacles=8,
    )


def ellipse_force(r, y, rho):
    """Helbing & Molnar's f_ab written out: r = r_a - r_b, y = v_b dt_s, rho = r_a + r_b.

    2b = sqrt((|r| + |r - y|)^2 - |y|^2), V = V0 exp(-(b - rho) / sigma) and
    f_ab = -dV/db grad b = V0 / sigma exp(-(b - rho) / sigma) (d1 + d2) / (4 b) (r/d1 + (r-y)/d2).
    """
    d1 = math.hypot(r[0], r[1])
    d2 = math.hypot(r[0] - y[0], r[1] - y[1])
    s = math.hypot(y[0], y[1])
    b = 0.5 * math.sqrt((d1 + d2) ** 2 - s**2)
    k = V0 / SIGMA * math.exp(-(b - rho) / SIGMA) * (d1 + d2) / (4.0 * b)
    return (k * (r[0] / d1 + (r[0] - y[0]) / d2), k * (r[1] / d1 + (r[1] - y[1]) / d2))


def rotate(f, angle):
    """Turn f counter-clockwise by angle (rad): the keep-right bias."""
    c, s = math.cos(angle), math.sin(angle)
    return (c * f[0] - s * f[1], s * f[0] + c * f[1])


def test_two_agents_against_hand_values():
    # a at the origin walking +x at 0.5 m/s toward (4, 0); b at (2.5, 1) walking -x at 1 m/s
    obs = scene([[0, 0], [2.5, 1.0]], [[0.5, 0], [-1, 0]], [[4, 0], [-4, 1.0]])
    # r = r_a - r_b = (-2.5, -1); b's step y = v_b dt_s = (-2, 0); r - y = (-0.5, -1)
    d1 = math.sqrt(2.5**2 + 1.0**2)  # 2.692582
    d2 = math.sqrt(0.5**2 + 1.0**2)  # 1.118034
    s = 2.0
    b = 0.5 * math.sqrt((d1 + d2) ** 2 - s**2)  # 1.621789
    assert b == pytest.approx(1.621789, abs=1e-6)
    # surface: b - (0.3 + 0.3) = 1.021789; V0/sigma exp(-1.021789/0.3) = 7 * 0.033175 = 0.232224
    magnitude = V0 / SIGMA * math.exp(-(b - 2 * R) / SIGMA)
    assert magnitude == pytest.approx(0.232224, abs=1e-6)
    # grad b = (d1 + d2) / (4 b) (r/d1 + (r - y)/d2) = 0.587394 * (-1.375724, -1.265845)
    gx = (d1 + d2) / (4 * b) * (-2.5 / d1 - 0.5 / d2)
    gy = (d1 + d2) / (4 * b) * (-1.0 / d1 - 1.0 / d2)
    f_ab = (magnitude * gx, magnitude * gy)  # (-0.187659, -0.172671)
    assert f_ab == pytest.approx((-0.187659, -0.172671), abs=1e-6)
    assert f_ab == pytest.approx(ellipse_force((-2.5, -1.0), (-2.0, 0.0), 2 * R), rel=1e-12)
    # the source -f_ab = (0.19, 0.17) is ahead: e . (-f) = 0.187659 >= |f| cos(100 deg) -> w = 1
    assert 0.187659 >= math.hypot(*f_ab) * COS_PHI
    f_agents = rotate(f_ab, BIAS)
    # F0 = (v0 e - v) / tau = ((1, 0) - (0.5, 0)) / 0.5 = (2 * 0.5, 0)
    f_goal = (1.0, 0.0)

    planner = SocialForce()
    planner.reset(2, DT)
    forces = planner.forces(obs)
    np.testing.assert_allclose(forces.goal[0], f_goal, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(forces.agents[0], f_agents, rtol=1e-6)
    np.testing.assert_allclose(forces.obstacles[0], (0.0, 0.0), atol=0)
    # v_new = v + dt F = (0.5, 0) + 0.25 * F, under v_max = 1 so unclipped
    total = (f_goal[0] + f_agents[0], f_goal[1] + f_agents[1])
    expected = (0.5 + DT * total[0], DT * total[1])
    np.testing.assert_allclose(planner.act(obs)[0], expected, rtol=1e-6)


def test_three_agents_against_hand_values():
    # a at the origin walking +x at 1 m/s toward (4, 0); b1 standing ahead-left at (1.5, 0.5);
    # b2 behind at (-1.5, -0.5) walking +x at 0.5 m/s
    obs = scene(
        [[0, 0], [1.5, 0.5], [-1.5, -0.5]],
        [[1, 0], [0, 0], [0.5, 0]],
        [[4, 0], [1.5, 0.5], [4, -0.5]],
    )
    # b1: y = 0 so the ellipse is a circle, b = |r| = sqrt(1.5^2 + 0.5^2) = 1.581139 and
    # grad b = r / |r|: f = 7 exp(-(1.581139 - 0.6)/0.3) (-0.948683, -0.316228)
    b1 = math.sqrt(1.5**2 + 0.5**2)
    m1 = V0 / SIGMA * math.exp(-(b1 - 2 * R) / SIGMA)  # 0.265922
    f1 = (m1 * -1.5 / b1, m1 * -0.5 / b1)  # (-0.252276, -0.084092)
    assert f1 == pytest.approx((-0.252276, -0.084092), abs=1e-6)
    assert f1 == pytest.approx(ellipse_force((-1.5, -0.5), (0.0, 0.0), 2 * R), rel=1e-12)
    # b2: r = (1.5, 0.5), y = (0.5 * 2, 0) = (1, 0), r - y = (0.5, 0.5)
    d1, d2, s = math.sqrt(2.5), math.sqrt(0.5), 1.0
    b2 = 0.5 * math.sqrt((d1 + d2) ** 2 - s**2)  # 1.029086
    m2 = V0 / SIGMA * math.exp(-(b2 - 2 * R) / SIGMA)  # 1.674685
    k2 = (d1 + d2) / (4 * b2)
    f2 = (m2 * k2 * (1.5 / d1 + 0.5 / d2), m2 * k2 * (0.5 / d1 + 0.5 / d2))  # (1.541451, 0.952669)
    assert f2 == pytest.approx((1.541451, 0.952669), abs=1e-6)
    # b1's source is in view: e . (-f1) / |f1| = 0.948683 >= cos(100 deg) = -0.173648 -> w = 1
    # b2's source is behind: e . (-f2) / |f2| = -0.850651 < -0.173648 -> w = c = 0.5
    assert -f1[0] / math.hypot(*f1) >= COS_PHI
    assert -f2[0] / math.hypot(*f2) < COS_PHI
    f_sum = (f1[0] + 0.5 * f2[0], f1[1] + 0.5 * f2[1])
    f_agents = rotate(f_sum, BIAS)
    # F0 = ((1, 0) - (1, 0)) / tau = 0

    planner = SocialForce()
    forces = planner.forces(obs)
    np.testing.assert_allclose(forces.goal[0], (0.0, 0.0), atol=1e-7)
    np.testing.assert_allclose(forces.agents[0], f_agents, rtol=1e-6)
    # paper model (no keep-right turn): the same sum, unturned
    paper = SocialForce(side_bias=0.0).forces(obs)
    np.testing.assert_allclose(paper.agents[0], f_sum, rtol=1e-6)


def test_agent_near_a_wall_against_hand_values():
    # a standing at (0.5, 0.75), goal (0.5, 5); a wall along y = 0 from x = -1 to 2 and a
    # post from (1.5, 1) to (1.5, 3) whose nearest point is its end (1.5, 1)
    obs = scene(
        [[0.5, 0.75]],
        [[0, 0]],
        [[0.5, 5.0]],
        segments=[[-1, 0, 2, 0], [1.5, 1, 1.5, 3]],
    )
    # wall: nearest point (0.5, 0), r_aB = (0, 0.75), surface d = 0.75 - 0.3 = 0.45,
    # F = U0 / R exp(-d / R) r_aB/|r_aB| = 50 exp(-2.25) (0, 1) = (0, 5.269961)
    f_wall = (0.0, U0 / R_WALL * math.exp(-(0.75 - R) / R_WALL))
    assert f_wall[1] == pytest.approx(5.269961, abs=1e-6)
    # post: nearest point (1.5, 1), r_aB = (-1, -0.25), |r_aB| = 1.030776, d = 0.730776,
    # F = 50 exp(-3.653882) (-0.970143, -0.242536) = 1.294521 * (...) = (-1.255870, -0.313968)
    dist = math.hypot(1.0, 0.25)
    m = U0 / R_WALL * math.exp(-(dist - R) / R_WALL)
    f_post = (m * -1.0 / dist, m * -0.25 / dist)
    assert f_post == pytest.approx((-1.255870, -0.313968), abs=1e-6)
    # F0 = ((0, 1) - 0) / 0.5 = (0, 2)
    planner = SocialForce()
    forces = planner.forces(obs)
    np.testing.assert_allclose(forces.goal[0], (0.0, 2.0), rtol=1e-6)
    np.testing.assert_allclose(forces.agents[0], (0.0, 0.0), atol=0)
    expected = (f_wall[0] + f_post[0], f_wall[1] + f_post[1])
    np.testing.assert_allclose(forces.obstacles[0], expected, rtol=1e-6)
    # v + dt F = 0.25 * (-1.255870, 6.955993) is over 1 m/s: clipped to v_max along itself
    v = np.array([DT * expected[0], DT * (2.0 + expected[1])])
    np.testing.assert_allclose(planner.act(obs)[0], v / np.linalg.norm(v), rtol=1e-6)


def test_analytic_gradient_matches_central_differences():
    """The derived grad b against a numerical gradient of V at random configurations."""
    rng = np.random.default_rng(0)

    def potential(r, y):
        d1, d2, s = np.hypot(*r), np.hypot(*(r - y)), np.hypot(*y)
        b = 0.5 * np.sqrt((d1 + d2) ** 2 - s**2)
        return V0 * np.exp(-(b - 2 * R) / SIGMA)

    planner = SocialForce(side_bias=0.0, fov_c=1.0)
    h = 1e-6
    for _ in range(20):
        pb = rng.uniform(-3, 3, 2)
        vb = rng.uniform(-1, 1, 2)
        obs = scene([[0, 0], pb], [[0, 0], vb], [[0, 0], pb])
        # observed in float32: use the same r and y as the planner does
        r = -obs["neighbor_position"][0, 0].astype(np.float64)
        y = obs["neighbor_velocity"][0, 0].astype(np.float64) * DT_S
        if np.hypot(*r) < 2 * R:
            continue
        grad = [(potential(r + h * e, y) - potential(r - h * e, y)) / (2 * h) for e in np.eye(2)]
        np.testing.assert_allclose(planner.forces(obs).agents[0], -np.array(grad), rtol=1e-5)


def test_neighbour_behind_gets_weight_c():
    # the same standing neighbour 1 m ahead of a (walking +x) and 1 m behind it
    ahead = scene([[0, 0], [1, 0]], [[1, 0], [0, 0]], [[5, 0], [1, 0]])
    behind = scene([[0, 0], [-1, 0]], [[1, 0], [0, 0]], [[5, 0], [-1, 0]])
    planner = SocialForce(side_bias=0.0)
    f_ahead = planner.forces(ahead).agents[0]
    f_behind = planner.forces(behind).agents[0]
    # f = 7 exp(-(1 - 0.6) / 0.3) = 1.844795, pushing back (-x) or forward (+x)
    magnitude = V0 / SIGMA * math.exp(-(1.0 - 2 * R) / SIGMA)
    np.testing.assert_allclose(f_ahead, (-magnitude, 0.0), rtol=1e-6)
    np.testing.assert_allclose(f_behind, (0.5 * magnitude, 0.0), rtol=1e-6)
    # at the edge of the 200 deg field of view: standing neighbours 1 m away at 99 and 101 deg
    # from e = (1, 0); the source of each force is the neighbour, so w = 1, then w = c
    edge = []
    for angle in (99.0, 101.0):
        nb = (math.cos(math.radians(angle)), math.sin(math.radians(angle)))
        obs = scene([[0, 0], nb], [[1, 0], [0, 0]], [[5, 0], nb])
        edge.append(np.linalg.norm(planner.forces(obs).agents[0]))
    np.testing.assert_allclose(edge, [magnitude, 0.5 * magnitude], rtol=1e-5)


def _min_gap_over_step(p, v, dt):
    """Smallest surface gap between two discs moving linearly for dt from p with velocity v."""
    dp, dv = p[1] - p[0], v[1] - v[0]
    t = np.clip(-(dp @ dv) / max(dv @ dv, 1e-12), 0.0, dt)
    return np.linalg.norm(dp + t * dv) - 2 * R


def _walk(planner, pos, goal, steps, segments=None):
    """Integrate p += v dt under the planner; yields (positions, velocities) before each move."""
    pos = np.asarray(pos, dtype=np.float64)
    vel = np.zeros_like(pos)
    planner.reset(pos.shape[0], DT)
    for _ in range(steps):
        obs = scene(pos, vel, goal, segments=segments)
        vel = planner.act(obs).astype(np.float64)
        yield pos, vel
        pos = pos + vel * DT


@pytest.mark.parametrize("side_bias", [5.0, 0.5])
def test_head_on_pair_passes_without_contact_and_reaches_goals(side_bias):
    goal = np.array([[4.0, 0.0], [-4.0, 0.0]])
    gaps, lateral = [], []
    planner = SocialForce(side_bias=side_bias)
    for pos, vel in _walk(planner, [[-4, 0], [4, 0]], goal, steps=80):
        gaps.append(_min_gap_over_step(pos, vel, DT))
        if abs(pos[0, 0] - pos[1, 0]) < 1.0:
            lateral.append(pos[0, 1])
    final = pos + vel * DT
    assert min(gaps) > 0.0  # the discs never touch, over every step
    # docs/definitions.md §2: centre within a radius
    assert np.all(np.linalg.norm(final - goal, axis=1) < R)
    assert lateral and max(lateral) < 0.0  # a, walking +x, passed on its right (-y)


def test_head_on_pair_deadlocks_in_the_paper_model():
    """Why side_bias exists: exactly on one line, every force is on that line.

    Both walkers brake and then jostle face to face (about 1.1 m apart) for ever.
    """
    goal = np.array([[4.0, 0.0], [-4.0, 0.0]])
    for pos, _ in _walk(SocialForce(side_bias=0.0), [[-4, 0], [4, 0]], goal, steps=80):
        assert np.all(pos[:, 1] == 0.0) and pos[0, 0] < pos[1, 0] - 2 * R
    assert np.all(np.linalg.norm(pos - goal, axis=1) > 3.0)


def test_walking_into_a_wall_stops_before_it():
    wall = [[-3.0, 0.0, 3.0, 0.0]]
    gaps, speeds = [], []
    for pos, vel in _walk(SocialForce(), [[0.0, -3.0]], [[0.0, 3.0]], steps=120, segments=wall):
        # straight at the wall the gap is linear in time over a step: check both ends
        gaps += [-pos[0, 1] - R, -(pos[0, 1] + vel[0, 1] * DT) - R]
        speeds.append(np.linalg.norm(vel))
    assert min(gaps) > 0.0
    assert speeds[-1] < 1e-3
    # it rests where the wall's push equals the goal pull: U0/R exp(-d/R) = v0/tau,
    # d = R ln(U0 tau / (R v0)) = 0.2 ln 25 = 0.643775 m
    assert gaps[-1] == pytest.approx(R_WALL * math.log(U0 * TAU / (R_WALL * 1.0)), abs=1e-4)


def test_batched_equals_row_by_row():
    rng = np.random.default_rng(1)
    n = 12
    pos = rng.uniform(-3, 3, (n, 2))
    vel = rng.uniform(-1, 1, (n, 2))
    goal = rng.uniform(-5, 5, (n, 2))
    segments = [[-4, -4, 4, -4], [-4, 4, 4, 4], [3.5, -1, 3.5, 1]]
    obs = scene(pos, vel, goal, segments=segments)
    planner = SocialForce()
    planner.reset(n, DT)
    batched = planner.act(obs)
    assert batched.shape == (n, 2) and batched.dtype == np.float32
    assert np.all(np.linalg.norm(batched, axis=1) <= 1.0 + 1e-6)
    for i in range(n):
        row = planner.act({k: v[i : i + 1] for k, v in obs.items()})
        np.testing.assert_array_equal(row[0], batched[i])


def test_sensing_parameters_and_registry():
    planner = resolve("crowdbench_planners.social_force:SocialForce")(
        sensing_range=4.0, max_neighbors=6
    )
    sensing = planner.sensing()
    assert (sensing.range, sensing.max_neighbors, sensing.max_obstacles) == (4.0, 6, 8)
    assert {row["name"] for row in SocialForce.describe_params()} >= {"tau", "agent_v0", "fov_c"}
    with pytest.raises(ConfigError, match="unknown key"):
        SocialForce(sigma=0.3)
