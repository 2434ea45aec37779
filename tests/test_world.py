"""The pymunk world: walls hold, contacts push, distances are swept over the whole step."""

from __future__ import annotations

import numpy as np

from crowdbench.scenario import WorldSpec
from crowdbench.world import World, swept_distances


def _crowd_against_wall(speed: float, substeps: int, n: int = 40, steps: int = 40):
    """``n`` discs in a block driven at ``speed`` into a wall at y = 0 for ``steps`` steps."""
    spec = WorldSpec(substeps=substeps)
    world = World(spec, n, np.zeros(n, dtype=bool))
    rows = 5
    xs = np.linspace(-3.0, 3.0, n // rows)
    pos = np.array([(x, -0.5 - 0.7 * r) for r in range(rows) for x in xs])
    world.reset(pos, np.full(n, 0.3), np.array([[-10.0, 0.0, 10.0, 0.0]]))
    worst = -np.inf
    for _ in range(steps):
        world.step(np.tile([0.0, speed], (n, 1)))
        worst = max(worst, float(world.positions[:, 1].max()))
    return world, worst


def test_dense_crowd_pushed_against_wall_never_crosses_it():
    # 40 discs in 5 rows push north into the wall at y = 0 (half thickness 0.05) for 10 s.
    # Velocity control is an unbounded force, so a deep crowd squeezes its front row into the
    # wall a little (measured: 5 cm at 1 m/s, 10 cm at 2 m/s with 5 substeps); no centre may
    # ever come near the wall, let alone cross it.
    for speed, overlap in ((1.0, 0.07), (2.0, 0.13)):
        world, worst = _crowd_against_wall(speed, substeps=5)
        assert worst <= -(0.3 + 0.05) + overlap, (speed, worst)
        assert np.all(world.positions[:, 1] < -0.05 - 0.15)


def test_single_fast_disc_does_not_tunnel():
    spec = WorldSpec(substeps=5)
    world = World(spec, 1, np.zeros(1, dtype=bool))
    world.reset(np.array([[0.0, -1.0]]), np.array([0.3]), np.array([[-5.0, 0.0, 5.0, 0.0]]))
    for _ in range(20):
        world.step(np.array([[0.0, 2.0]]))
        assert world.positions[0, 1] < -0.3


def test_humans_push_each_other_apart():
    spec = WorldSpec()
    world = World(spec, 2, np.zeros(2, dtype=bool))
    world.reset(np.array([[-1.0, 0.0], [1.0, 0.0]]), np.array([0.3, 0.3]), np.zeros((0, 4)))
    for _ in range(12):
        world.step(np.array([[1.0, 0.0], [-1.0, 0.0]]))
        gap = np.linalg.norm(world.positions[0] - world.positions[1])
        assert gap >= 0.6 - 0.01


def test_swept_distance_catches_a_pass_that_step_ends_miss():
    # robot goes (0,-0.5) -> (0,0.5), human (0,0.5) -> (0,-0.5): at both ends they are 1 m apart
    traj = np.array([[[0.0, -0.5], [0.0, 0.5]], [[0.0, 0.5], [0.0, -0.5]]])
    d_h, d_w, d_r, d_g = swept_distances(
        traj,
        np.array([0.3, 0.3]),
        np.array([0]),
        np.array([True, False]),
        np.array([True, True]),
        np.zeros((0, 4)),
        0.05,
        np.array([[0.0, 4.0], [0.0, -4.0]]),
    )
    end = np.linalg.norm(traj[-1, 0] - traj[-1, 1]) - 0.6
    assert end > 0  # a step-end check sees no collision
    assert d_h[0] == -0.6  # the discs passed through each other mid-step
    assert np.isinf(d_w[0]) and np.isinf(d_r[0])
    assert np.isclose(d_g[0], 3.5)


def test_swept_wall_distance_of_a_path_crossing_a_wall():
    traj = np.array([[[0.0, -1.0]], [[0.0, 1.0]]])
    _, d_w, _, _ = swept_distances(
        traj,
        np.array([0.3]),
        np.array([0]),
        np.array([True]),
        np.array([True]),
        np.array([[-1.0, 0.0, 1.0, 0.0]]),
        0.05,
        np.array([[0.0, 4.0]]),
    )
    assert np.isclose(d_w[0], -0.35)


def test_deactivated_agent_stops_and_is_passed_through():
    spec = WorldSpec()
    world = World(spec, 2, np.array([True, False]))
    world.reset(np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([0.3, 0.3]), np.zeros((0, 4)))
    world.deactivate(0)
    for _ in range(12):
        world.step(np.array([[1.0, 0.0], [-1.0, 0.0]]))
    np.testing.assert_array_equal(world.positions[0], [0.0, 0.0])
    assert world.positions[1, 0] < -0.5  # the human walked through the inactive robot
