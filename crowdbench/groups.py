"""Planner groups: which agents each planner drives, what they sense, and the checked call.

A scene's agents are split into groups, one per planner and its parameters (robots and humans
apart), plus the agents the caller controls (no planner). A group's planner is called once per
step with the stacked observations of every agent it drives, across every world of a batch
(docs/definitions.md §1 for the robots' sensing, §2 for the humans').
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numba as nb
import numpy as np

from crowdbench.planner import Observation, Planner, Sensing
from crowdbench.registry import make_planner
from crowdbench.scenario import PlannerRef, Scenario

DEFAULT_HUMAN_RANGE = 5.0  # m: a human's sensing range when neither group nor planner says
DEFAULT_MAX_OBSTACLES = 16


class PlannerError(RuntimeError):
    """A planner raised, or returned velocities of the wrong shape or not finite."""


@dataclasses.dataclass
class Group:
    """Agents that one planner drives, and what they sense.

    Attributes:
        key: a stable identifier of the planner and its parameters.
        planner: the planner instance (``None`` for agents the user controls).
        rows: agent indices, in the order the planner sees them.
        sensing_range: ``(len(rows),)`` sensing ranges (m).
        max_neighbors, max_obstacles: observation sizes ``K`` and ``M``.
    """

    key: str
    planner: Planner | None
    rows: np.ndarray
    sensing_range: np.ndarray
    max_neighbors: int
    max_obstacles: int

    @property
    def selector(self) -> slice | np.ndarray:
        """:attr:`rows` as a slice when they are consecutive (always, in practice), else as is."""
        rows = self.rows
        if len(rows) and np.array_equal(rows, np.arange(rows[0], rows[0] + len(rows))):
            return slice(int(rows[0]), int(rows[0]) + len(rows))
        return rows


def make_groups(
    spec: Scenario, robot_planner: Planner | None, controlled: Sequence[int]
) -> list[Group]:
    """One group per planner (robots and humans apart), plus the user's agents.

    Args:
        spec: the scenario.
        robot_planner: drives every robot whose scenario entry names no planner.
        controlled: indices of the agents the caller drives.
    """
    n_agents = spec.n_robots + spec.n_humans
    user = set(controlled)
    # (group key, planner or ref, agent index, (range, K, M) asked by the scenario, robot?)
    entries: list[tuple[str, PlannerRef | Planner | None, int, tuple, bool]] = []
    sense: tuple
    for i, robot in enumerate(spec.robots):
        sense = (robot.sensing_range, robot.max_neighbors, robot.max_obstacles)
        if i in user:
            entries.append(("user:robot", None, i, sense, True))
        elif isinstance(robot.planner, PlannerRef):
            key = "robot:" + robot.planner.key
            entries.append((key, robot.planner, i, sense, True))
        elif robot_planner is not None:
            entries.append(("robot:under_test", robot_planner, i, sense, True))
        else:
            raise ValueError(
                f"robot_{i} has no planner: give one in the scenario, pass robot_planner, "
                "or control it"
            )
    index = spec.n_robots
    for group in spec.humans:
        assert isinstance(group.planner, PlannerRef)
        sense = (group.sensing_range, group.max_neighbors, group.max_obstacles)
        for _ in range(group.count):
            if index in user:
                entries.append(("user:human", None, index, sense, False))
            else:
                key = "human:" + group.planner.key
                entries.append((key, group.planner, index, sense, False))
            index += 1
    groups = []
    for key in dict.fromkeys(e[0] for e in entries):
        members = [e for e in entries if e[0] == key]
        ref = members[0][1]
        planner = make_planner(ref.name, **ref.params) if isinstance(ref, PlannerRef) else ref
        wants = planner.sensing() if planner is not None else Sensing()
        others = n_agents - 1
        senses = [_sensing(wants, sense, robot, others) for _, _, _, sense, robot in members]
        groups.append(
            Group(
                key=key,
                planner=planner,
                rows=np.array([e[2] for e in members], dtype=np.int64),
                sensing_range=np.array([r for r, _, _ in senses], dtype=np.float32),
                max_neighbors=int(max(k for _, k, _ in senses)),
                max_obstacles=int(max(m for _, _, m in senses)),
            )
        )
    return groups


def fused(groups: Sequence[Group]) -> list[Group]:
    """The groups a step calls: ``groups`` in order, where one call may drive several.

    Each run of neighbouring groups (consecutive rows, equal ``K`` and ``M``) whose planners
    are :attr:`crowdbench.planner.Planner.stateless`, of one class and of equal params, is
    joined. The joined group's planner is the first one's (the others are reset but not called), its
    key the keys joined by ``+``; every row gets the velocity its own planner gives it.
    """
    out: list[Group] = []
    for g in groups:
        last = out[-1] if out else None
        if (
            last is not None
            and g.planner is not None
            and last.planner is not None
            and type(g.planner).stateless
            and type(g.planner) is type(last.planner)
            and g.planner.params == last.planner.params
            and (g.max_neighbors, g.max_obstacles) == (last.max_neighbors, last.max_obstacles)
            and len(last.rows)
            and len(g.rows)
            and isinstance(last.selector, slice)
            and isinstance(g.selector, slice)
            and int(g.rows[0]) == int(last.rows[-1]) + 1
        ):
            out[-1] = dataclasses.replace(
                last,
                key=f"{last.key}+{g.key}",
                rows=np.concatenate([last.rows, g.rows]),
                sensing_range=np.concatenate([last.sensing_range, g.sensing_range]),
            )
        else:
            out.append(g)
    return out


def call_planner(planner: Planner, obs: Observation, key: str) -> np.ndarray:
    """Call ``planner.act`` and check its answer: ``(N, 2)`` finite velocities (m/s)."""
    n = obs["position"].shape[0]
    try:
        # the conversion too runs plugin code (an __array__, a ragged list, strings)
        out = np.asarray(planner.act(obs), dtype=float)
    except Exception as exc:  # noqa: BLE001 - any failure of a plugin is a planner error
        raise PlannerError(f"planner {key} raised {type(exc).__name__}: {exc}") from exc
    if out.shape != (n, 2):
        raise PlannerError(f"planner {key} returned shape {out.shape}, expected ({n}, 2)")
    if not _all_finite(out.reshape(-1)):
        raise PlannerError(f"planner {key} returned non-finite velocities")
    return out


@nb.njit(cache=True)
def _all_finite(values):  # pragma: no cover - compiled
    """``np.isfinite(values).all()`` of a 1-D float64 array, without its dispatch cost."""
    for v in values:
        if not np.isfinite(v):
            return False
    return True


def _sensing(wants: Sensing, asked: tuple, robot: bool, others: int) -> tuple[float, int, int]:
    """Range, K and M of one agent from what the scenario asks and its planner wants.

    A robot always senses within its own range (docs/definitions.md section 1: 5 m), taking
    K and M from its planner where the planner says; a human takes the scenario's values
    where given, else its planner's (ORCA: its neighbour distance), else the module
    defaults: 5 m, and every one of the ``others`` agents of the scene as a neighbour (as
    CrowdSim's humans observe the whole crowd).
    """
    rng, k, m = asked
    if robot:
        return (
            float(rng),
            int(_first(wants.max_neighbors, k)),
            int(_first(wants.max_obstacles, m)),
        )
    return (
        float(_first(rng, wants.range, DEFAULT_HUMAN_RANGE)),
        int(_first(k, wants.max_neighbors, others)),
        int(_first(m, wants.max_obstacles, DEFAULT_MAX_OBSTACLES)),
    )


def _first(*values: float | int | None) -> float | int:
    for v in values:
        if v is not None:
            return v
    raise ValueError("no value")
