"""Per-episode records and the ``M_*`` metrics of docs/definitions.md §3.

Pure functions: :class:`EpisodeRecord` objects in, plain floats out, no simulator involved,
so every number can be checked against a hand computation.

Conventions fixed here (docs/definitions.md §3 leaves them open):

* ``distances`` holds one value per control step: the smallest robot-human surface distance
  *during* that step (m), the same ``d_t`` as the reward of docs/definitions.md §5. An episode of
  ``T`` steps has ``T + 1`` positions and ``T`` distances. ``+inf`` marks a step with no
  human sensed (none within the 5 m sensing range, or none in the scene).
* ``M_dr`` counts a step as discomfort when ``0 <= d < discomfort_distance``: a collision
  step (``d < 0``) is not a discomfort step, a ``+inf`` step is a comfortable one, and both
  count in the denominator (all steps of all episodes).
* ``M_md`` averages, over the non-collision episodes (every outcome but ``"collision"``,
  ``"planner_error"`` included), each episode's smallest ``d``; an episode whose smallest
  ``d`` is ``+inf`` (it never sensed a human, or has no step) has no minimum distance and is
  left out. ``nan`` when no episode is left.
* ``"planner_error"`` episodes (the planner raised or returned an invalid action) count in
  ``E``: they lower ``M_sr`` like any failure and are reported as ``M_per``, so
  ``M_sr + M_cr + M_tr + M_per = 1``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any, Literal, get_args

import numpy as np

from crowdbench.config import ConfigError, param

Outcome = Literal["success", "collision", "timeout", "planner_error"]
OUTCOMES: tuple[str, ...] = get_args(Outcome)

MERGE_DISTANCE = 1e-3
"""Consecutive positions closer than this (m) are merged before curvature is computed.

A robot that stands still has no defined curvature (docs/definitions.md §3, **(choice)**); merging
makes a stop invisible to the metric while the turn it makes when it moves on still counts.
The same distance decides when a path has come back to the point two steps earlier (a
U-turn onto itself), see :func:`curvature`.
"""


@dataclasses.dataclass(frozen=True)
class MetricParams:
    """Parameters of the metrics (docs/definitions.md §3)."""

    discomfort_distance: float = param(
        0.5, doc="surface distance below which a step counts as discomfort", unit="m", gt=0.0
    )
    tau_k: float = param(
        math.log(2.0),
        doc="curvature change at or above which a window is discontinuous",
        unit="1/m",
        gt=0.0,
    )


TAU_K: float = MetricParams().tau_k
"""Default discontinuity threshold ``tau_k = ln 2`` (1/m), docs/definitions.md §3."""
DISCOMFORT_DISTANCE: float = MetricParams().discomfort_distance
"""Default discomfort distance, 0.5 m of surface distance, docs/definitions.md §3."""

_RECORD_KEYS = ("positions", "distances", "outcome", "time", "optimal_time")


@dataclasses.dataclass(frozen=True, eq=False)
class EpisodeRecord:
    """What one episode leaves behind for the metrics.

    The arrays are copied to float64 and made read-only. Records compare equal when every
    field is equal (arrays elementwise).

    Attributes:
        positions: ``(T + 1, 2)`` robot centre at every step, start included (m).
        distances: ``(T,)`` smallest robot-human surface distance during each step (m);
            negative in a collision step, ``+inf`` when no human was sensed.
        outcome: ``"success"``, ``"collision"``, ``"timeout"`` or ``"planner_error"``.
        time: navigation time of the episode (s).
        optimal_time: straight start-goal distance / ``v_max`` (s), the episode's ``T*``.
    """

    positions: np.ndarray
    distances: np.ndarray
    outcome: Outcome
    time: float
    optimal_time: float

    def __post_init__(self) -> None:
        positions = np.array(self.positions, dtype=np.float64)
        distances = np.array(self.distances, dtype=np.float64)
        if positions.ndim != 2 or positions.shape[1] != 2 or positions.shape[0] < 1:
            raise ValueError(f"positions: expected shape (T+1, 2), got {positions.shape}")
        if not np.isfinite(positions).all():
            raise ValueError("positions: every value must be finite")
        if distances.shape != (positions.shape[0] - 1,):
            raise ValueError(
                f"distances: expected shape ({positions.shape[0] - 1},) (one per step, "
                f"positions has {positions.shape[0]} rows), got {distances.shape}"
            )
        if np.isnan(distances).any() or np.isneginf(distances).any():
            raise ValueError("distances: nan and -inf are not allowed (+inf means no human)")
        if self.outcome not in OUTCOMES:
            raise ValueError(
                f"outcome: expected one of {', '.join(OUTCOMES)}, got {self.outcome!r}"
            )
        for name in ("time", "optimal_time"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ValueError(f"{name}: expected a number, got {value!r}")
            value = float(value)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}: expected a finite number >= 0 s, got {value!r}")
            object.__setattr__(self, name, value)
        positions.flags.writeable = False
        distances.flags.writeable = False
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "distances", distances)

    @property
    def n_steps(self) -> int:
        """Number of control steps ``T`` of the episode."""
        return int(self.distances.shape[0])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, EpisodeRecord):
            return NotImplemented
        return (
            self.outcome == other.outcome
            and self.time == other.time
            and self.optimal_time == other.optimal_time
            and np.array_equal(self.positions, other.positions)
            and np.array_equal(self.distances, other.distances)
        )

    __hash__ = None  # type: ignore[assignment]

    def to_dict(self) -> dict[str, Any]:
        """Return the record as plain JSON-able values.

        Arrays become lists of floats; a ``+inf`` distance becomes ``None`` (JSON ``null``),
        since standard JSON has no infinity.
        """
        return {
            "positions": self.positions.tolist(),
            "distances": [None if math.isinf(d) else d for d in self.distances.tolist()],
            "outcome": self.outcome,
            "time": self.time,
            "optimal_time": self.optimal_time,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<record>") -> EpisodeRecord:
        """Build a record from :meth:`to_dict`'s output; ``None`` distances read as ``+inf``.

        Args:
            data: the mapping to read (not modified).
            source: where it came from (a file name), named in error messages.

        Raises:
            ConfigError: a key is missing or unknown, or a value is invalid.
        """
        unknown = [k for k in data if k not in _RECORD_KEYS]
        if unknown:
            raise ConfigError(
                f"{source}: {unknown[0]}: unknown key (allowed: {', '.join(_RECORD_KEYS)})"
            )
        missing = [k for k in _RECORD_KEYS if k not in data]
        if missing:
            raise ConfigError(f"{source}: {missing[0]}: missing required key")
        try:
            distances = [math.inf if d is None else float(d) for d in data["distances"]]
            positions = np.array(data["positions"], dtype=np.float64).reshape(-1, 2)
            return cls(
                positions=positions,
                distances=np.array(distances, dtype=np.float64),
                outcome=data["outcome"],
                time=data["time"],
                optimal_time=data["optimal_time"],
            )
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{source}: {exc}") from None


def _as_points(points: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.size == 0:
        return pts.reshape(0, 2)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points: expected shape (N, 2), got {pts.shape}")
    if not np.isfinite(pts).all():
        raise ValueError("points: every value must be finite")
    return pts


def merge_close_points(
    points: np.ndarray | Sequence[Sequence[float]], merge_distance: float = MERGE_DISTANCE
) -> np.ndarray:
    """Drop every point closer than ``merge_distance`` (m) to the last point kept.

    The first point of a cluster stands for it, and the distance is measured to the last
    *kept* point, not to the previous raw one, so a robot creeping a little each step still
    produces a kept point every ``merge_distance`` of travel.

    Args:
        points: ``(N, 2)`` positions (m).
        merge_distance: merge radius (m), > 0.
    """
    pts = _as_points(points)
    return pts[kept_points(pts, merge_distance)]


def kept_points(
    points: np.ndarray | Sequence[Sequence[float]], merge_distance: float = MERGE_DISTANCE
) -> np.ndarray:
    """Indices of the points :func:`merge_close_points` keeps, in order (``(M,)`` ints)."""
    if not merge_distance > 0.0:
        raise ValueError(f"merge_distance: must be > 0 m, got {merge_distance!r}")
    pts = _as_points(points)
    if len(pts) < 2:
        return np.arange(len(pts))
    steps = np.hypot(*np.diff(pts, axis=0).T)
    if (steps >= merge_distance).all():
        return np.arange(len(pts))
    keep = [0]
    last = pts[0]
    for i in range(1, len(pts)):
        if math.hypot(pts[i, 0] - last[0], pts[i, 1] - last[1]) >= merge_distance:
            keep.append(i)
            last = pts[i]
    return np.asarray(keep)


def curvature(
    points: np.ndarray | Sequence[Sequence[float]], merge_distance: float = MERGE_DISTANCE
) -> np.ndarray:
    """Discrete curvature of a path, one value per triple of consecutive points (1/m).

    The points are merged first (:func:`merge_close_points`), then for each triple
    ``k_i = 2 |cross| / (d_{i,i+1} d_{i+1,i+2} d_{i,i+2})`` (docs/definitions.md §3), the inverse
    radius of the circumscribed circle; collinear points give 0, including a collinear
    reversal that stops short of or passes the earlier point (the circle has infinite radius).

    After merging ``d_{i,i+1}`` and ``d_{i+1,i+2}`` are at least ``merge_distance``, so only
    ``d_{i,i+2}`` can vanish: the path went to ``P_{i+1}`` and came straight back to ``P_i``.
    Any circle through ``P_i`` and ``P_{i+1}`` then passes through all three; the value used
    is that of the smallest one, ``k_i = 2 / d_{i,i+1}``, the supremum of ``k_i`` as
    ``P_{i+2}`` approaches ``P_i`` (a reversal is the sharpest turn a path can make). The
    reversal is detected as ``d_{i,i+2} < merge_distance`` and ``k_i = 4 / (d_{i,i+1} +
    d_{i+1,i+2})`` (equal to ``2 / d_{i,i+1}`` when the return is exact).

    Args:
        points: ``(N, 2)`` positions (m).
        merge_distance: merge radius (m), see :data:`MERGE_DISTANCE`.

    Returns:
        ``(max(M - 2, 0),)`` curvatures, ``M`` the number of points after merging.
    """
    pts = merge_close_points(points, merge_distance)
    if len(pts) < 3:
        return np.zeros(0)
    p0, p1, p2 = pts[:-2], pts[1:-1], pts[2:]
    a = p1 - p0
    b = p2 - p0
    # (x_{i+1}-x_i)(y_{i+2}-y_i) - (y_{i+1}-y_i)(x_{i+2}-x_i)
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    d01 = np.hypot(a[:, 0], a[:, 1])
    d12 = np.hypot(*(p2 - p1).T)
    d02 = np.hypot(b[:, 0], b[:, 1])
    returned = d02 < merge_distance
    # k_i = 2 |cross| / (d01 d12 d02); a return onto P_i takes the smallest circle, 2 / d01
    circum = 2.0 * np.abs(cross) / (d01 * d12 * np.where(returned, 1.0, d02))
    return np.where(returned, 4.0 / (d01 + d12), circum)


def curvature_changes(
    points: np.ndarray | Sequence[Sequence[float]], merge_distance: float = MERGE_DISTANCE
) -> np.ndarray:
    """Curvature change ``dk_i = |k_{i+1} - k_i|`` of every window of four points (1/m).

    Args:
        points: ``(N, 2)`` positions (m), merged as in :func:`curvature`.
        merge_distance: merge radius (m).

    Returns:
        ``(max(M - 3, 0),)`` changes, ``M`` the number of points after merging.
    """
    return np.abs(np.diff(curvature(points, merge_distance)))


def curvature_discontinuity_ratio(
    points: np.ndarray | Sequence[Sequence[float]],
    tau_k: float = TAU_K,
    merge_distance: float = MERGE_DISTANCE,
) -> float:
    """Fraction of four-point windows whose curvature change is ``>= tau_k``.

    docs/definitions.md §3.

    Curvature is unsigned, so a regular zig-zag (the same turn alternately left and right)
    has a constant ``k`` and a ratio of 0; what the ratio sees is a change of sharpness.

    Args:
        points: ``(N, 2)`` positions of one episode (m).
        tau_k: discontinuity threshold (1/m).
        merge_distance: merge radius (m).

    Returns:
        The ratio in [0, 1], or ``nan`` when the path has no window (fewer than four points
        after merging, e.g. a robot that never moved), so callers can leave it out.
    """
    dk = curvature_changes(points, merge_distance)
    if dk.size == 0:
        return math.nan
    return float(np.count_nonzero(dk >= tau_k)) / dk.size


def compute_metrics(
    records: Sequence[EpisodeRecord],
    *,
    discomfort_distance: float = DISCOMFORT_DISTANCE,
    tau_k: float = TAU_K,
) -> dict[str, float]:
    """One seed's ``M_*`` metrics from its episodes (docs/definitions.md §3).

    Args:
        records: the seed's ``E`` episodes, ``E >= 1``.
        discomfort_distance: discomfort threshold on the surface distance (m).
        tau_k: curvature discontinuity threshold (1/m).

    Returns:
        ``M_sr``, ``M_cr``, ``M_tr``, ``M_per`` (fractions of ``E``), ``M_at`` (s, mean time
        of the successes, ``nan`` without success), ``M_dr`` (fraction of all steps, ``nan``
        when no episode has a step), ``M_md`` (m, ``nan`` when no non-collision episode has a
        finite minimum distance), ``M_cdr`` (``nan`` when no episode has a window),
        ``T_star`` (s, mean ``optimal_time`` of the successes, ``nan`` without success) and
        ``n_episodes`` (``E``).
    """
    if len(records) == 0:
        raise ValueError("compute_metrics: no episodes")
    if not discomfort_distance > 0.0:
        raise ValueError(f"discomfort_distance: must be > 0 m, got {discomfort_distance!r}")
    n = len(records)
    outcomes = [r.outcome for r in records]
    successes = [r for r in records if r.outcome == "success"]

    all_d = np.concatenate([r.distances for r in records])
    # discomfort step: 0 <= d < discomfort_distance; collision (d < 0) and +inf steps are not
    n_discomfort = int(np.count_nonzero((all_d >= 0.0) & (all_d < discomfort_distance)))
    m_dr = n_discomfort / all_d.size if all_d.size else math.nan

    # smallest d of each non-collision episode; +inf (no human sensed, no step) is left out
    minima = [
        float(r.distances.min()) if r.n_steps else math.inf
        for r in records
        if r.outcome != "collision"
    ]
    finite_minima = [m for m in minima if math.isfinite(m)]

    ratios = [curvature_discontinuity_ratio(r.positions, tau_k) for r in records]
    windowed = [x for x in ratios if not math.isnan(x)]

    return {
        "M_sr": outcomes.count("success") / n,
        "M_cr": outcomes.count("collision") / n,
        "M_tr": outcomes.count("timeout") / n,
        "M_per": outcomes.count("planner_error") / n,
        "M_at": _mean([r.time for r in successes]),
        "M_dr": m_dr,
        "M_md": _mean(finite_minima),
        "M_cdr": _mean(windowed),
        "T_star": _mean([r.optimal_time for r in successes]),
        "n_episodes": float(n),
    }


def _mean(values: Sequence[float]) -> float:
    return math.fsum(values) / len(values) if values else math.nan
