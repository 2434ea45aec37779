"""The pymunk world: walls hold, contacts push, distances are swept over the whole step."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pymunk
import pytest
from pymunk._chipmunk import ffi, lib

from crowdbench.scenario import WorldSpec
from crowdbench.swept import swept_distances
from crowdbench.world import COLLISION_SLOP, World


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


def test_bulk_transfers_match_pymunk_batch():
    import pymunk.batch as pb
    from pymunk.batch import BodyFields

    from crowdbench.native import BulkBodies

    world = World(WorldSpec(), 3, np.array([True, False, False]))
    world.reset(np.array([[0.0, 0.0], [1.0, 0.5], [-2.0, 1.0]]), np.full(3, 0.3), np.zeros((0, 4)))
    world.step(np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 0.5]]))
    fields = BodyFields.POSITION | BodyFields.VELOCITY
    space = SimpleNamespace(_space=world._cp_space)  # what pymunk.batch reads of a Space
    want = pb.Buffer()
    pb.get_space_bodies(space, fields, want)
    n_native = world._read.records.shape[0]  # every body pymunk.batch visits
    read = BulkBodies(world._cp_space, fields, n_native, write=False)
    read()
    read()  # a second read refills the same storage
    np.testing.assert_array_equal(read.records.ravel(), np.frombuffer(want.float_buf()))
    write = BulkBodies(world._cp_space, BodyFields.VELOCITY, read.records.shape[0], write=True)
    write.records[:] = np.arange(write.records.size).reshape(write.records.shape)
    write()
    got = pb.Buffer()
    pb.get_space_bodies(space, BodyFields.VELOCITY, got)
    np.testing.assert_array_equal(np.frombuffer(got.float_buf()), write.records.ravel())


def test_swept_distances_batch_is_swept_distances_world_by_world():
    from crowdbench.swept import swept_distances_batch

    rng = np.random.default_rng(0)
    n_b, n_agents, n_sub = 4, 6, 5
    traj = np.cumsum(rng.normal(0.0, 0.3, (n_b, n_sub + 1, n_agents, 2)), axis=1)
    radii = rng.uniform(0.2, 0.4, (n_b, n_agents))
    is_robot = np.array([True, True, False, False, False, False])
    active = rng.random((n_b, n_agents)) < 0.8
    segments = rng.uniform(-2.0, 2.0, (n_b, 3, 4))
    counts = np.array([0, 1, 3, 2])
    goals = rng.uniform(-2.0, 2.0, (n_b, n_agents, 2))
    robots = np.array([0, 1])
    got = swept_distances_batch(
        traj, radii, robots, is_robot, active, segments, counts, 0.05, goals
    )
    assert got.shape == (4, n_b, 2)
    for b in range(n_b):
        want = swept_distances(
            traj[b], radii[b], robots, is_robot, active[b], segments[b, : counts[b]], 0.05,
            goals[b],
        )  # fmt: skip
        np.testing.assert_array_equal(got[:, b], np.stack(want))


def test_contacts_are_frictionless_and_inelastic():
    """The world relies on pymunk's default friction and elasticity of zero for every shape."""
    world = World(WorldSpec(), 2, np.array([True, False]))
    world.reset(np.array([[0.0, 0.0], [2.0, 0.0]]), np.full(2, 0.3), np.array([[0, 1, 2, 1.0]]))
    shapes = world._native.shapes + world._native.walls
    assert len(shapes) == 3
    assert all(lib.cpShapeGetFriction(s) == 0.0 for s in shapes)
    assert all(lib.cpShapeGetElasticity(s) == 0.0 for s in shapes)


def test_the_c_built_space_plays_as_one_built_with_pymunks_wrappers():
    """The world makes its space through pymunk's C API; pymunk's own objects play the same.

    Twelve discs pushed into each other and into two walls, stepped in a space built with
    ``pymunk.Space``, ``Body``, ``Circle`` and ``Segment`` (in the same order) and in the
    world's own, give the same trajectories bit for bit.
    """
    n = 12
    rng = np.random.default_rng(1)
    start = rng.uniform(-1.5, 1.5, (n, 2))
    radii = rng.uniform(0.25, 0.35, n)
    walls = np.array([[-3.0, -1.0, 3.0, -1.0], [-1.0, -3.0, -1.0, 3.0]])
    desired = rng.uniform(-1.5, 1.5, (25, n, 2))
    is_robot = np.arange(n) < 2

    own = World(WorldSpec(), n, is_robot)
    own.reset(start, radii, walls)
    want = np.array([own.step(d) for d in desired])

    wrapped = World(WorldSpec(), n, is_robot)
    wrapped.reset(start, radii, walls)
    space = pymunk.Space()
    space.collision_slop = COLLISION_SLOP
    space.iterations = 20
    static = space.static_body
    segments = [pymunk.Segment(static, (x1, y1), (x2, y2), 0.05) for x1, y1, x2, y2 in walls]
    bodies = [pymunk.Body(float(m), float("inf")) for m in wrapped.masses]
    for body, (x, y) in zip(bodies, start.tolist(), strict=True):
        body.position = (x, y)
    discs = [pymunk.Circle(b, float(r)) for b, r in zip(bodies, radii, strict=True)]
    space.add(*bodies, *discs, *segments)
    for i, body in enumerate(bodies):  # the ids the world maps agents by, for this test only
        lib.cpBodySetUserData(body._body, ffi.cast("void *", i + 1))
    try:
        wrapped._cp_space = space._space
        wrapped._map_native_order()
        got = np.array([wrapped.step(d) for d in desired])
    finally:
        for body in bodies:
            lib.cpBodySetUserData(body._body, body._data_handle)
    assert np.abs(np.diff(want, axis=0)).max() > 0.0  # they moved
    np.testing.assert_array_equal(got, want)


def test_an_episode_does_not_depend_on_the_episodes_before():
    """A reset world plays an episode exactly as a new one, after contacts and a deactivation.

    Discs are packed against a wall so the last episode ends mid-contact: a reused body would
    carry its bias velocity into the next episode (it did, in a version that reused them).
    """
    n = 12
    rng = np.random.default_rng(0)
    first, second = rng.uniform(-2, 2, (n, 2)), rng.uniform(-2, 2, (n, 2))
    desired = rng.uniform(-1, 1, (20, n, 2))
    wall = np.array([[-3.0, 0.0, 3.0, 0.0]])

    def play(world: World, start: np.ndarray) -> np.ndarray:
        world.reset(start, np.full(n, 0.3), wall)
        return np.array([world.step(d) for d in desired])

    fresh = play(World(WorldSpec(), n, np.zeros(n, dtype=bool)), second)
    reused = World(WorldSpec(), n, np.zeros(n, dtype=bool))
    play(reused, first)
    reused.deactivate(3)
    np.testing.assert_array_equal(play(reused, second), fresh)


def test_worlds_of_one_body_arrays_step_as_each_world_alone():
    """One compiled call for a batch steps every world as its own ``step`` would.

    The worlds differ in walls (so in pymunk's body count: a static body comes with walls),
    in their discs' places and in an inactive agent.
    """
    from crowdbench.world import BodyArrays, step_bodies

    n = 8
    rng = np.random.default_rng(3)
    starts = [rng.uniform(-1.5, 1.5, (n, 2)) for _ in range(3)]
    walls = [np.zeros((0, 4)), np.array([[-3.0, -1.0, 3.0, -1.0]]), np.zeros((0, 4))]
    desired = rng.uniform(-1.2, 1.2, (15, 3, n, 2))
    is_robot = np.arange(n) < 1

    def worlds(arrays: BodyArrays | None) -> list[World]:
        out = []
        for b, (start, wall) in enumerate(zip(starts, walls, strict=True)):
            world = World(WorldSpec(), n, is_robot, arrays, b if arrays else 0)
            world.reset(start, np.full(n, 0.3), wall)
            out.append(world)
        out[2].deactivate(4)
        return out

    alone = worlds(None)
    want = np.array([[w.step(d[b]) for b, w in enumerate(alone)] for d in desired])
    arrays = BodyArrays.zeros(3, n)
    batch = worlds(arrays)
    spec = WorldSpec()
    got = np.array(
        [step_bodies(arrays, d, spec.dt / spec.substeps, spec.substeps) for d in desired]
    )
    np.testing.assert_array_equal(got, want)
    for w, v in zip(batch, alone, strict=True):
        np.testing.assert_array_equal(w.positions, v.positions)
        np.testing.assert_array_equal(w.velocities, v.velocities)
        np.testing.assert_array_equal(w.segments, v.segments)
    with pytest.raises(ValueError, match=r"must be \(8, 2\)"):
        alone[0].step(desired[0, 0, :2])


def test_a_world_that_joins_a_batch_plays_on_as_it_would_alone():
    from crowdbench.world import BodyArrays

    rng = np.random.default_rng(4)
    start = rng.uniform(-1.5, 1.5, (5, 2))
    desired = rng.uniform(-1.2, 1.2, (12, 5, 2))
    a, b = World(WorldSpec(), 5, np.zeros(5, bool)), World(WorldSpec(), 5, np.zeros(5, bool))
    for w in (a, b):
        w.reset(start, np.full(5, 0.3), np.array([[-3.0, -1.0, 3.0, -1.0]]))
        w.step(desired[0])
    b.move_to(BodyArrays.zeros(2, 5), 1)
    for d in desired[1:]:
        np.testing.assert_array_equal(a.step(d), b.step(d))
    np.testing.assert_array_equal(a.segments, b.segments)


def test_a_world_says_it_cannot_be_copied():
    import copy
    import pickle

    world = World(WorldSpec(), 2, np.array([True, False]))
    for attempt in (copy.deepcopy, copy.copy, pickle.dumps):
        with pytest.raises(TypeError, match="cannot be pickled or copied"):
            attempt(world)
