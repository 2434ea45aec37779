"""Per-agent observations, built for all agents of a world in one compiled call.

An observation is a ``dict[str, np.ndarray]`` of float32 arrays (with a leading batch
dimension ``N`` when stacked for a planner):

====================== ========= =====================================================
key                    shape     meaning (unit)
====================== ========= =====================================================
``position``           (2,)      the agent's centre, world frame (m)
``velocity``           (2,)      its current velocity, world frame (m/s)
``goal``               (2,)      its goal, world frame (m)
``v_max``              (1,)      its speed limit, also its preferred speed (m/s)
``heading``            (1,)      direction of its last non-zero velocity (rad)
``radius``             (1,)      its disc radius (m)
``neighbor_position``  (K, 2)    sensed neighbours' centres relative to the agent (m)
``neighbor_velocity``  (K, 2)    their velocities, world frame (m/s)
``neighbor_radius``    (K,)      their radii (m)
``neighbor_mask``      (K,)      1 for a sensed neighbour, 0 for padding
``obstacle_segments``  (M, 4)    nearby wall segments ``(x1, y1, x2, y2)`` relative (m)
``obstacle_mask``      (M,)      1 for a segment, 0 for padding
====================== ========= =====================================================

Neighbours are the agents whose centres lie strictly within the observer's sensing range,
nearest first (ties by index), at most ``K``; padding rows are zero. Segments are those whose
nearest point lies within the range, nearest first, at most ``M``. Relative values are
computed in float32 from float32 positions, as RVO2 does. Values are clipped to the space's
finite bounds so that ``observation_space.contains(obs)`` always holds.

:func:`observe` fills all twelve arrays of a world in one compiled pass (the self-state rows,
the neighbour and segment searches, the clipping); :func:`observe_batch` does the same for a
batch of worlds of one layout, world-major, as a batched planner call takes them
(:func:`observe_worlds` is its core, for a caller that holds every argument at its full
per-world shape already). Each call allocates only its output arrays, which are the caller's
to keep. :func:`take` is the one way to cut some agents' rows, with fewer neighbour and
obstacle rows, out of an observation (:func:`rows_index` says which).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from gymnasium import spaces

from crowdbench.sensing import observe_batch_kernel, observe_world_kernel

SELF_KEYS = ("position", "velocity", "goal", "v_max", "heading", "radius")
NEIGHBOR_KEYS = ("neighbor_position", "neighbor_velocity", "neighbor_radius", "neighbor_mask")
OBSTACLE_KEYS = ("obstacle_segments", "obstacle_mask")
KEYS = SELF_KEYS + NEIGHBOR_KEYS + OBSTACLE_KEYS  # an observation's keys, in its order
Rows = int | slice | np.ndarray  # one agent, consecutive agents, or agents by index
Bound = float | np.floating  # a Box bound: a float, or a float32 scalar
MAX_SPEED_BOUND = 10.0  # m/s: the observation space's velocity bound, far above any v_max


@dataclasses.dataclass(frozen=True)
class ObservationShape:
    """Sizes and bounds of one agent's observation space.

    Attributes:
        max_neighbors: ``K``, rows of neighbour data.
        max_obstacles: ``M``, rows of obstacle segments.
        extent: half-width of the square that bounds every position (m).
    """

    max_neighbors: int
    max_obstacles: int
    extent: float

    def space(self) -> spaces.Dict:
        """The gymnasium ``Dict`` space of this observation."""
        k, m, e = self.max_neighbors, self.max_obstacles, np.float32(self.extent)
        v = np.float32(MAX_SPEED_BOUND)

        def box(lo: Bound, hi: Bound, shape: tuple[int, ...]) -> spaces.Box:
            return spaces.Box(np.float32(lo), np.float32(hi), shape=shape, dtype=np.float32)

        return spaces.Dict(
            {
                "position": box(-e, e, (2,)),
                "velocity": box(-v, v, (2,)),
                "goal": box(-e, e, (2,)),
                "v_max": box(0.0, v, (1,)),
                "heading": box(-np.pi, np.pi, (1,)),
                "radius": box(0.0, e, (1,)),
                "neighbor_position": box(-2 * e, 2 * e, (k, 2)),
                "neighbor_velocity": box(-v, v, (k, 2)),
                "neighbor_radius": box(0.0, e, (k,)),
                "neighbor_mask": box(0.0, 1.0, (k,)),
                "obstacle_segments": box(-2 * e, 2 * e, (m, 4)),
                "obstacle_mask": box(0.0, 1.0, (m,)),
            }
        )


def observe(
    positions: np.ndarray,
    velocities: np.ndarray,
    goals: np.ndarray,
    v_max: np.ndarray,
    headings: np.ndarray,
    radii: np.ndarray,
    observers: np.ndarray,
    sensing_range: np.ndarray,
    max_neighbors: int,
    *,
    sees_robots: np.ndarray | None = None,
    is_robot: np.ndarray | None = None,
    active: np.ndarray | None = None,
    segments: np.ndarray | None = None,
    max_obstacles: int = 0,
    extent: float = 1e4,
) -> dict[str, np.ndarray]:
    """Build the stacked observations of ``observers`` from raw state arrays.

    This is the function the environment uses; it is public so that a planner can be fed
    from plain arrays (the ORCA oracle test does). Inputs of any float dtype are rounded to
    float32 inside the compiled pass, as ``astype(np.float32)`` would round them.

    Args:
        positions, velocities, goals: ``(A, 2)`` for all ``A`` agents of the world (m, m/s).
        v_max, headings, radii: ``(A,)`` (m/s, rad, m).
        observers: ``(N,)`` indices of the agents to observe for.
        sensing_range: ``(N,)`` sensing range of each observer (m).
        max_neighbors: ``K``.
        sees_robots: ``(N,)`` whether each observer perceives robots (default: all do).
        is_robot: ``(A,)`` which agents are robots (default: none).
        active: ``(A,)`` which agents are in the world (default: all).
        segments: ``(S, 4)`` static wall segments, world frame (m).
        max_obstacles: ``M``.
        extent: half-width of the position bounds used for clipping (m).
    """
    positions = np.asarray(positions)
    n_agents = positions.shape[0]
    observers = np.asarray(observers, dtype=np.int64)
    n = observers.shape[0]
    sees_robots = _flags(sees_robots, n, True)
    is_robot = _flags(is_robot, n_agents, False)
    active = _flags(active, n_agents, True)
    segments = _NO_SEGMENTS if segments is None else np.asarray(segments).reshape(-1, 4)
    out = _empty_outputs(n, max_neighbors, max_obstacles)
    e = np.float32(extent)
    observe_world_kernel(
        positions,
        np.asarray(velocities),
        np.asarray(goals),
        np.asarray(v_max),
        np.asarray(headings),
        np.asarray(radii),
        observers,
        np.asarray(sensing_range),
        sees_robots,
        is_robot,
        active,
        segments,
        e,
        2 * e,
        _V_BOUND,
        *out.values(),
    )
    return out


def observe_batch(
    positions: np.ndarray,
    velocities: np.ndarray,
    goals: np.ndarray,
    v_max: np.ndarray,
    headings: np.ndarray,
    radii: np.ndarray,
    observers: np.ndarray,
    sensing_range: np.ndarray,
    max_neighbors: int,
    *,
    sees_robots: np.ndarray | None = None,
    is_robot: np.ndarray | None = None,
    active: np.ndarray | None = None,
    segments: np.ndarray | None = None,
    n_segments: np.ndarray | None = None,
    max_obstacles: int = 0,
    extent: float = 1e4,
) -> dict[str, np.ndarray]:
    """:func:`observe` for ``B`` worlds of ``A`` agents at once, in one compiled call.

    The result is what concatenating ``observe`` over the worlds gives: ``(B * N, ...)``
    arrays, world-major (row ``b * N + r`` is observer ``r`` of world ``b``), ready for one
    batched planner call.

    Args:
        positions, velocities, goals: ``(B, A, 2)`` (m, m/s).
        v_max, headings, radii: ``(B, A)`` (m/s, rad, m).
        observers: ``(N,)`` indices of the agents to observe for, the same in every world.
        sensing_range: ``(N,)`` or ``(B, N)`` sensing ranges (m).
        max_neighbors: ``K``.
        sees_robots: ``(N,)`` or ``(B, N)`` whether each observer perceives robots (default:
            all do).
        is_robot: ``(A,)`` or ``(B, A)`` which agents are robots (default: none).
        active: ``(B, A)`` or ``(A,)`` which agents are in the world (default: all).
        segments: ``(S, 4)`` walls shared by every world, or ``(B, S, 4)`` per world (m).
        n_segments: ``(B,)`` how many of the ``S`` rows of each world's segments are walls
            (default: all; the rest is padding).
        max_obstacles: ``M``.
        extent: half-width of the position bounds used for clipping (m).
    """
    positions = np.asarray(positions)
    b, n_agents = positions.shape[:2]
    observers = np.asarray(observers, dtype=np.int64)
    n = observers.shape[0]

    def per_world(a: np.ndarray | None, size: int, default: bool) -> np.ndarray:
        return np.broadcast_to(_flags(a, size, default), (b, size))

    if segments is None:
        segments = _NO_SEGMENTS
    segments = np.asarray(segments)
    segments = np.broadcast_to(segments, (b, *segments.shape[-2:]))
    if n_segments is None:
        n_segments = np.full(b, segments.shape[1], dtype=np.int64)
    return observe_worlds(
        positions,
        np.asarray(velocities),
        np.asarray(goals),
        np.asarray(v_max),
        np.asarray(headings),
        np.asarray(radii),
        observers,
        np.broadcast_to(np.asarray(sensing_range), (b, n)),
        per_world(sees_robots, n, True),
        per_world(is_robot, n_agents, False),
        per_world(active, n_agents, True),
        segments,
        np.asarray(n_segments, dtype=np.int64),
        max_neighbors,
        max_obstacles,
        extent,
    )


def observe_worlds(
    positions: np.ndarray,
    velocities: np.ndarray,
    goals: np.ndarray,
    v_max: np.ndarray,
    headings: np.ndarray,
    radii: np.ndarray,
    observers: np.ndarray,
    sensing_range: np.ndarray,
    sees_robots: np.ndarray,
    is_robot: np.ndarray,
    active: np.ndarray,
    segments: np.ndarray,
    n_segments: np.ndarray,
    max_neighbors: int,
    max_obstacles: int,
    extent: float,
) -> dict[str, np.ndarray]:
    """:func:`observe_batch` with every argument at its full shape: no defaults, no broadcast.

    Args:
        positions, velocities, goals: ``(B, A, 2)`` (m, m/s).
        v_max, headings, radii: ``(B, A)`` (m/s, rad, m).
        observers: ``(N,)`` int64 agent indices.
        sensing_range: ``(B, N)`` (m).
        sees_robots: ``(B, N)`` bool.
        is_robot, active: ``(B, A)`` bool.
        segments: ``(B, S, 4)`` (m), of which world ``b`` has ``n_segments[b]`` rows.
        n_segments: ``(B,)`` int64.
        max_neighbors, max_obstacles: ``K`` and ``M``.
        extent: half-width of the position bounds used for clipping (m).
    """
    out = _empty_outputs(positions.shape[0] * observers.shape[0], max_neighbors, max_obstacles)
    e = np.float32(extent)
    observe_batch_kernel(
        positions,
        velocities,
        goals,
        v_max,
        headings,
        radii,
        observers,
        sensing_range,
        sees_robots,
        is_robot,
        active,
        segments,
        n_segments,
        e,
        2 * e,
        _V_BOUND,
        *out.values(),
    )
    return out


def rows_index(
    rows: Rows, max_neighbors: int | None, max_obstacles: int | None
) -> dict[str, tuple]:
    """Where ``rows`` of an observation lie, with ``K`` neighbour and ``M`` obstacle rows.

    ``take(obs, rows_index(rows, K, M))`` is those agents' observation: views of ``obs`` when
    ``rows`` is an int or a slice, copies when it is an index array. ``None`` keeps every
    neighbour (obstacle) row. Made once per group and kept, it costs a step nothing but the
    indexing.
    """
    k = (rows,) if max_neighbors is None else (rows, slice(None, max_neighbors))
    m = (rows,) if max_obstacles is None else (rows, slice(None, max_obstacles))
    out: dict[str, tuple] = {key: (rows,) for key in SELF_KEYS}
    out.update({key: k for key in NEIGHBOR_KEYS})
    out.update({key: m for key in OBSTACLE_KEYS})
    return out


def take(obs: dict[str, np.ndarray], index: dict[str, tuple]) -> dict[str, np.ndarray]:
    """The rows of ``obs`` that ``index`` (from :func:`rows_index`) names, key by key."""
    return {key: obs[key][where] for key, where in index.items()}


_V_BOUND = np.float32(MAX_SPEED_BOUND)
_NO_SEGMENTS = np.zeros((0, 4), dtype=np.float32)
_NO_SEGMENTS.flags.writeable = False


def _flags(values: np.ndarray | None, size: int, default: bool) -> np.ndarray:
    if values is None:
        return np.full(size, default, dtype=np.bool_)
    return np.asarray(values, dtype=np.bool_)


def _empty_outputs(n: int, k: int, m: int) -> dict[str, np.ndarray]:
    """Zeroed output arrays, in :func:`crowdbench.sensing.fill_world`'s order (all but padding)."""
    f = np.float32
    zeros = np.zeros
    return {
        "position": zeros((n, 2), f),
        "velocity": zeros((n, 2), f),
        "goal": zeros((n, 2), f),
        "v_max": zeros((n, 1), f),
        "heading": zeros((n, 1), f),
        "radius": zeros((n, 1), f),
        "neighbor_position": zeros((n, k, 2), f),
        "neighbor_velocity": zeros((n, k, 2), f),
        "neighbor_radius": zeros((n, k), f),
        "neighbor_mask": zeros((n, k), f),
        "obstacle_segments": zeros((n, m, 4), f),
        "obstacle_mask": zeros((n, m), f),
    }
