"""observe() and observe_batch() against a plain reference implementation, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from crowdbench.observation import MAX_SPEED_BOUND, ObservationShape, observe, observe_batch

F32 = np.float32
KEYS = (
    "position",
    "velocity",
    "goal",
    "v_max",
    "heading",
    "radius",
    "neighbor_position",
    "neighbor_velocity",
    "neighbor_radius",
    "neighbor_mask",
    "obstacle_segments",
    "obstacle_mask",
)


def reference_observe(
    positions,
    velocities,
    goals,
    v_max,
    headings,
    radii,
    observers,
    sensing_range,
    max_neighbors,
    *,
    sees_robots=None,
    is_robot=None,
    active=None,
    segments=None,
    max_obstacles=0,
    extent=1e4,
):
    """The observation contract written out: float32 values, a full stable sort, np.clip."""
    n_agents, n = len(positions), len(observers)
    sees_robots = np.ones(n, bool) if sees_robots is None else np.asarray(sees_robots, bool)
    is_robot = np.zeros(n_agents, bool) if is_robot is None else np.asarray(is_robot, bool)
    active = np.ones(n_agents, bool) if active is None else np.asarray(active, bool)
    segments = np.zeros((0, 4)) if segments is None else np.asarray(segments).reshape(-1, 4)
    pos = np.asarray(positions).astype(F32)
    vel = np.asarray(velocities).astype(F32)
    rad = np.asarray(radii).astype(F32)
    seg = segments.astype(F32)
    k, m = max_neighbors, max_obstacles
    out = {
        "neighbor_position": np.zeros((n, k, 2), F32),
        "neighbor_velocity": np.zeros((n, k, 2), F32),
        "neighbor_radius": np.zeros((n, k), F32),
        "neighbor_mask": np.zeros((n, k), F32),
        "obstacle_segments": np.zeros((n, m, 4), F32),
        "obstacle_mask": np.zeros((n, m), F32),
    }
    for r, i in enumerate(observers):
        range_sq = F32(sensing_range[r]) * F32(sensing_range[r])
        found = []
        for j in range(n_agents):
            if j == i or not active[j] or (is_robot[j] and not sees_robots[r]):
                continue
            d = pos[j] - pos[i]
            dist_sq = d[0] * d[0] + d[1] * d[1]
            if dist_sq < range_sq:
                found.append((dist_sq, j))
        for row, (_, j) in enumerate(sorted(found)[:k]):  # nearest first, ties by index
            out["neighbor_position"][r, row] = pos[j] - pos[i]
            out["neighbor_velocity"][r, row] = vel[j]
            out["neighbor_radius"][r, row] = rad[j]
            out["neighbor_mask"][r, row] = 1.0
        walls = []
        for s in range(len(seg) if m else 0):
            a, b = seg[s, :2] - pos[i], seg[s, 2:] - pos[i]
            e = b - a
            len_sq = e[0] * e[0] + e[1] * e[1]
            t = F32(0.0)
            if len_sq > 0:
                t = -(a[0] * e[0] + a[1] * e[1]) / len_sq
                t = min(max(t, F32(0.0)), F32(1.0))
            c = a + t * e
            dist_sq = c[0] * c[0] + c[1] * c[1]
            if dist_sq < range_sq:
                walls.append((dist_sq, s))
        for row, (_, s) in enumerate(sorted(walls)[:m]):
            out["obstacle_segments"][r, row] = np.concatenate([seg[s, :2], seg[s, 2:]]) - np.tile(
                pos[i], 2
            )
            out["obstacle_mask"][r, row] = 1.0
    e = F32(extent)
    vb = F32(MAX_SPEED_BOUND)
    out["neighbor_position"] = np.clip(out["neighbor_position"], -2 * e, 2 * e)
    out["neighbor_velocity"] = np.clip(out["neighbor_velocity"], -vb, vb)
    out["obstacle_segments"] = np.clip(out["obstacle_segments"], -2 * e, 2 * e)
    out["position"] = np.clip(pos[observers], -e, e)
    out["velocity"] = np.clip(vel[observers], -vb, vb)
    out["goal"] = np.clip(np.asarray(goals).astype(F32)[observers], -e, e)
    out["v_max"] = np.asarray(v_max).astype(F32)[observers][:, None]
    out["heading"] = np.asarray(headings).astype(F32)[observers][:, None]
    out["radius"] = rad[observers][:, None]
    return out


def random_scene(rng: np.random.Generator, dtype=np.float64) -> tuple[tuple, dict]:
    """A crowd with robots, walls, blind observers, inactive agents, ties, out-of-range values."""
    n_agents = int(rng.integers(1, 25))
    n = int(rng.integers(0, n_agents + 1))
    pos = rng.uniform(-9.0, 9.0, (n_agents, 2))
    if n_agents > 2 and rng.random() < 0.5:
        pos[2] = pos[1]  # an exact distance tie
    args = (
        pos.astype(dtype),
        rng.uniform(-12.0, 12.0, (n_agents, 2)).astype(dtype),  # beyond the speed bound
        rng.uniform(-12.0, 12.0, (n_agents, 2)).astype(dtype),
        rng.uniform(0.5, 2.0, n_agents).astype(dtype),
        rng.uniform(-3.0, 3.0, n_agents).astype(dtype),
        rng.uniform(0.2, 0.4, n_agents).astype(dtype),
        rng.choice(n_agents, n, replace=False),
        rng.uniform(1.0, 12.0, n).astype(dtype),
        int(rng.integers(0, 25)),  # K both below and above the candidates
    )
    kwargs = {
        "sees_robots": rng.random(n) < 0.5,
        "is_robot": rng.random(n_agents) < 0.3,
        "active": rng.random(n_agents) < 0.8,
        "segments": rng.uniform(-10.0, 10.0, (int(rng.integers(0, 12)), 4)).astype(dtype),
        "max_obstacles": int(rng.integers(0, 12)),
        "extent": float(rng.uniform(3.0, 9.0)),  # positions beyond it are clipped
    }
    if rng.random() < 0.2:  # the defaults
        kwargs = {key: v for key, v in kwargs.items() if rng.random() < 0.5}
    return args, kwargs


def assert_identical(got: dict, want: dict) -> None:
    assert list(got) == list(KEYS)
    for key in KEYS:
        assert got[key].dtype == np.float32, key
        assert got[key].shape == want[key].shape, key
        assert got[key].tobytes() == want[key].tobytes(), key


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_observe_matches_the_reference_bit_for_bit(dtype):
    rng = np.random.default_rng(7)
    for _ in range(300):
        args, kwargs = random_scene(rng, dtype)
        assert_identical(observe(*args, **kwargs), reference_observe(*args, **kwargs))


def test_observe_keeps_nan_and_clips_as_np_clip():
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [np.nan, 0.0], [50.0, -50.0]])
    vel = np.array([[np.nan, 20.0], [-20.0, 0.5], [0.0, 0.0], [0.0, 0.0]])
    args = (pos, vel, pos, np.ones(4), np.zeros(4), np.full(4, 0.3), np.arange(4))
    args += (np.array([100.0, 100.0, 100.0, 5.0]), 3)  # agent 3 senses nobody
    kwargs = {"extent": 10.0}
    got = observe(*args, **kwargs)
    assert_identical(got, reference_observe(*args, **kwargs))
    assert np.isnan(got["velocity"][0, 0]) and got["velocity"][0, 1] == 10.0
    assert got["position"][3].tolist() == [10.0, -10.0]
    assert ObservationShape(3, 0, 10.0).space().contains({k: v[3] for k, v in got.items()})


def test_observe_rejects_an_observer_out_of_range():
    with pytest.raises(IndexError):
        observe(
            np.zeros((2, 2)),
            np.zeros((2, 2)),
            np.zeros((2, 2)),
            np.ones(2),
            np.zeros(2),
            np.ones(2),
            np.array([2]),
            np.ones(1),
            1,
        )


def test_observe_batch_is_observe_world_by_world():
    rng = np.random.default_rng(3)
    for _ in range(60):
        n_b, n_agents = int(rng.integers(1, 6)), int(rng.integers(1, 20))
        n = int(rng.integers(0, n_agents + 1))
        pos = rng.uniform(-8.0, 8.0, (n_b, n_agents, 2))
        vel = rng.uniform(-12.0, 12.0, (n_b, n_agents, 2))
        goals = rng.uniform(-12.0, 12.0, (n_b, n_agents, 2))
        v_max, headings, radii = (rng.uniform(0.2, 2.0, (n_b, n_agents)) for _ in range(3))
        observers = rng.choice(n_agents, n, replace=False)
        sensing = rng.uniform(1.0, 10.0, n)
        sees = rng.random(n) < 0.5
        is_robot = rng.random(n_agents) < 0.3
        active = rng.random((n_b, n_agents)) < 0.8
        n_seg = int(rng.integers(0, 8))
        shared = rng.random() < 0.5  # one wall set for all worlds, or padded per-world ones
        segs = rng.uniform(-10.0, 10.0, (n_seg, 4) if shared else (n_b, n_seg, 4))
        counts = np.full(n_b, n_seg) if shared else rng.integers(0, n_seg + 1, n_b)
        k, m = int(rng.integers(0, 12)), int(rng.integers(0, 8))
        got = observe_batch(
            pos, vel, goals, v_max, headings, radii, observers, sensing, k,
            sees_robots=sees, is_robot=is_robot, active=active, segments=segs,
            n_segments=None if shared else counts, max_obstacles=m, extent=7.0,
        )  # fmt: skip
        per_world = [
            reference_observe(
                pos[b],
                vel[b],
                goals[b],
                v_max[b],
                headings[b],
                radii[b],
                observers,
                sensing,
                k,
                sees_robots=sees,
                is_robot=is_robot,
                active=active[b],
                segments=segs if shared else segs[b, : counts[b]],
                max_obstacles=m,
                extent=7.0,
            )  # fmt: skip
            for b in range(n_b)
        ]
        assert_identical(got, {key: np.concatenate([o[key] for o in per_world]) for key in KEYS})


def test_observe_returns_fresh_arrays():
    args = (np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 2)), np.ones(3), np.zeros(3))
    args += (np.ones(3), np.arange(3), np.ones(3), 2)
    a, b = observe(*args), observe(*args)
    for key in KEYS:
        assert not np.shares_memory(a[key], b[key])
