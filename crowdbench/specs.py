"""The parts of a scenario suite: robots, crowd, flow, world, reward, scorer and protocol.

Each is a frozen dataclass whose fields are declared once, with type, unit, default, bounds
and meaning (:func:`crowdbench.config.param`): the YAML keys of a suite file below its top
level (``robots[]``, ``humans[]``, ``flow``, ``world``, ``reward``, ``scoring``, ``protocol``,
``planners``), validated by :func:`crowdbench.config.build`. The whole suite, its layout,
its loading and its episodes are :mod:`crowdbench.scenario`'s; this module reads no YAML and
compiles nothing.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any, Literal

from crowdbench.config import param

MAX_AGENTS = 1000  # a suite with more agents than this is refused as a likely typo
MAX_COORD = 1000.0  # m: coordinates beyond this are refused (float32 observations stay exact)
MAX_SWEEP_SETTINGS = 10_000  # planner settings a suite's sweeps may expand to


@dataclasses.dataclass(frozen=True)
class PlannerRef:
    """A planner by name with parameters: ``{name: orca, params: {time_horizon: 2.0}}``.

    The one "name + parameters" of crowdbench: a suite's agents and planners under test, the
    command line's ``--planner orca:time_horizon=2`` (:func:`crowdbench.planner_choice.
    parse_planner`) and the sim's planner groups all use it.
    """

    name: str = param(doc="registered planner name or 'package.module:Class'")
    params: dict[str, Any] = param(factory=dict, doc="keyword parameters of the planner")

    @property
    def label(self) -> str:
        """Row name in results and leaderboards: the name, plus any parameters given."""
        if not self.params:
            return self.name
        inner = ",".join(f"{k}={v}" for k, v in sorted(self.params.items()))
        return f"{self.name}({inner})"

    @property
    def key(self) -> str:
        """An exact identity: agents whose refs share it share one planner instance in a sim.

        Values are compared by ``repr``, so ``2``, ``2.0`` and ``"2"`` are three planners.
        """
        params = ",".join(f"{k}={v!r}" for k, v in sorted(self.params.items()))
        return f"{self.name}({params})"

    def build(self) -> Any:
        """A fresh :class:`crowdbench.planner.Planner` through the registry."""
        from crowdbench.registry import make_planner

        return make_planner(self.name, **self.params)


def _planner_ref(value: str | PlannerRef | None) -> PlannerRef | None:
    if value is None or isinstance(value, PlannerRef):
        return value
    return PlannerRef(name=value)


@dataclasses.dataclass(frozen=True)
class PlannerSweep:
    """A planner under test, with fixed parameters and a grid to sweep.

    ``{name: orca_full, sweep: {time_horizon: [2, 5, 10]}}`` runs three planners, one per
    value; several swept keys run every combination. Each becomes a leaderboard row.
    """

    name: str = param(doc="registered planner name or 'package.module:Class'")
    params: dict[str, Any] = param(factory=dict, doc="parameters shared by every setting")
    sweep: dict[str, tuple[Any, ...]] = param(factory=dict, doc="parameter -> values to try")

    def settings(self) -> list[dict[str, Any]]:
        """Every parameter combination, in grid order (at most :data:`MAX_SWEEP_SETTINGS`)."""
        n = math.prod(len(values) for values in self.sweep.values())
        if n > MAX_SWEEP_SETTINGS:
            # refused before the grid is built: a 10^6-setting grid would take minutes
            raise ValueError(f"sweep: {n} settings, more than {MAX_SWEEP_SETTINGS}")
        combos: list[dict[str, Any]] = [dict(self.params)]
        for key, values in self.sweep.items():
            if not values:
                raise ValueError(f"sweep.{key}: give at least one value")
            combos = [{**c, key: v} for c in combos for v in values]
        return combos


@dataclasses.dataclass(frozen=True)
class RandomEnds:
    """A robot start and goal drawn for every episode (CrowdSim's holonomic rule).

    Both are uniform in the square ``[-half_width, half_width]^2``, drawn together again
    until they are at least ``min_distance`` apart (CrowdSim ``generate_robot_humans``:
    ``px, py, gx, gy = uniform(-arena_size, arena_size, 4)`` while ``|p - g| < 8``).
    """

    half_width: float = param(
        6.0, unit="m", gt=0.0, le=MAX_COORD, doc="half-side of the square (CrowdSim: arena_size 6)"
    )
    min_distance: float = param(
        8.0, unit="m", ge=0.0, le=2 * MAX_COORD, doc="smallest start-goal distance (CrowdSim: 8)"
    )

    def __post_init__(self) -> None:
        # the square's diagonal bounds the distance; leave room for a draw to succeed often
        if self.min_distance >= 2 * math.sqrt(2) * self.half_width * 0.95:
            raise ValueError(
                f"min_distance {self.min_distance} m leaves (almost) no start-goal pair in a "
                f"square of half-width {self.half_width} m"
            )


@dataclasses.dataclass(frozen=True)
class RobotSpec:
    """One robot: start, goal, body and sensing (docs/definitions.md sections 1-2)."""

    start: tuple[float, float] = param(
        (0.0, -4.0), unit="m", ge=-MAX_COORD, le=MAX_COORD, doc="start position"
    )
    goal: tuple[float, float] = param(
        (0.0, 4.0), unit="m", ge=-MAX_COORD, le=MAX_COORD, doc="goal position"
    )
    random_ends: RandomEnds | None = param(
        None,
        doc="if set, start and goal are drawn for every episode instead (CrowdSim: "
        "{half_width: 6, min_distance: 8}), and start/goal are ignored",
    )
    radius: float = param(0.3, unit="m", gt=0.0, le=5.0, doc="disc radius")
    v_max: float = param(1.0, unit="m/s", gt=0.0, le=5.0, doc="speed limit")
    sensing_range: float = param(5.0, unit="m", ge=0.0, le=100.0, doc="humans beyond are masked")
    max_neighbors: int = param(20, ge=0, le=MAX_AGENTS, doc="sensed humans given, nearest first")
    max_obstacles: int = param(16, ge=0, le=1000, doc="wall segments given, nearest first")
    planner: str | PlannerRef | None = param(
        None, doc="planner that drives it; null: the planner under test / the user"
    )
    kinematics: Literal["holonomic", "unicycle"] = param(
        "holonomic",
        doc="holonomic: any velocity at once (the default, docs/definitions.md §1); unicycle: "
        "moves along its heading, which turns at most max_turn_rate",
    )
    max_turn_rate: float = param(
        math.pi, unit="rad/s", gt=0.0, le=100.0, doc="unicycle: largest turn rate"
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "planner", _planner_ref(self.planner))
        if math.dist(self.start, self.goal) <= self.radius:
            raise ValueError("robot start and goal are within one radius of each other")


@dataclasses.dataclass(frozen=True)
class HumanGroup:
    """A group of humans sharing a planner and a body (docs/definitions.md §2)."""

    count: int = param(5, ge=0, le=MAX_AGENTS, doc="number of humans")
    radius: float = param(0.3, unit="m", gt=0.0, le=5.0, doc="disc radius")
    v_pref: float = param(1.0, unit="m/s", gt=0.0, le=5.0, doc="preferred speed, also v_max")
    radius_range: tuple[float, float] | None = param(
        None, unit="m", gt=0.0, le=5.0, doc="if set, radius drawn uniformly in [lo, hi]"
    )
    v_pref_range: tuple[float, float] | None = param(
        None, unit="m/s", gt=0.0, le=5.0, doc="if set, v_pref drawn uniformly in [lo, hi]"
    )
    planner: str | PlannerRef = param("orca", doc="planner that drives the group")
    sensing_range: float | None = param(
        None, unit="m", ge=0.0, le=100.0, doc="null: the planner's own (ORCA: neighbor_dist)"
    )
    max_neighbors: int | None = param(None, ge=0, le=MAX_AGENTS, doc="null: the planner's own")
    max_obstacles: int | None = param(None, ge=0, le=1000, doc="null: the planner's own")

    def __post_init__(self) -> None:
        object.__setattr__(self, "planner", _planner_ref(self.planner))
        for name in ("radius_range", "v_pref_range"):
            rng = getattr(self, name)
            if rng is not None and rng[0] > rng[1]:
                raise ValueError(f"{name}: low {rng[0]} is above high {rng[1]}")

    @property
    def max_radius(self) -> float:
        """The largest radius a human of this group can have (m)."""
        return self.radius_range[1] if self.radius_range else self.radius


@dataclasses.dataclass(frozen=True)
class FlowSpec:
    """Continuous flow of the crowd (docs/definitions.md §2, CrowdNav++'s setting)."""

    enabled: bool = param(True, doc="humans get new goals instead of stopping")
    switch_period: float = param(5.0, unit="s", gt=0.0, le=3600.0, doc="how often goals may switch")
    switch_prob: float = param(0.5, ge=0.0, le=1.0, doc="chance each human switches then")
    on_arrival: Literal["new_goal", "respawn"] = param(
        "new_goal",
        doc="a human that reaches its goal gets a new goal where it stands (new_goal), or is "
        "replaced by a freshly placed human (respawn: CrowdSim's holonomic rule; "
        "circle_crossing only)",
    )
    clear_of: Literal["ends", "robots"] = param(
        "ends",
        doc="what new goals and freshly placed humans keep clear of besides the other humans "
        "(by both radii and the layout's gap): the robots' starts and goals (ends: the crowd "
        "is the same whatever a robot does, but a human may be placed on one), or those and "
        "where the robots are at that step (robots: CrowdSim's rule; the crowd then depends "
        "on the robot's path)",
    )


@dataclasses.dataclass(frozen=True)
class WorldSpec:
    """Stepping of the pymunk world (docs/definitions.md §1)."""

    dt: float = param(0.25, unit="s", ge=1e-3, le=5.0, doc="control step")
    substeps: int = param(
        5, ge=1, le=100, doc="physics substeps per control step (wall tunnelling, swept contact)"
    )
    time_limit: float = param(50.0, unit="s", gt=0.0, le=3600.0, doc="episode time limit")
    collision_check: Literal["swept", "step_end"] = param(
        "swept",
        doc="swept: contacts and goal arrival over the whole step, every substep's motion "
        "(crowdbench's rule); step_end: at the end of each step only, as CrowdSim checks "
        "(for measuring that departure)",
    )
    wall_thickness: float = param(0.1, unit="m", gt=0.0, le=10.0, doc="thickness of walls")
    human_mass: float = param(80.0, unit="kg", gt=0.0, doc="mass of a human body")
    robot_mass: float = param(80.0, unit="kg", gt=0.0, doc="mass of a robot body")


@dataclasses.dataclass(frozen=True)
class RewardSpec:
    """The learning robot's reward (docs/definitions.md §5).

    The defaults are CrowdNav++'s reward scale, which the sweep of probe runs chose for the
    learned baselines over the published terms (planners/checkpoints/README.md, "Reward
    sweep"); :data:`PUBLISHED_REWARD` holds the published terms.
    """

    collision: float = param(-20.0, doc="reward on collision")
    goal: float = param(10.0, doc="reward on reaching the goal")
    discomfort_distance: float = param(0.25, unit="m", ge=0.0, doc="d below which it is penalised")
    discomfort_offset: float = param(-0.625, doc="penalty at d = 0")
    discomfort_slope: float = param(2.5, unit="1/m", doc="penalty slope: offset + slope * d")
    progress: float = param(
        2.0,
        unit="1/m",
        doc="(choice) c of the progress term c (dist_{t-1} - dist_t): CrowdNav++'s 2 per "
        "metre, 16 over an 8 m run against a collision's -20",
    )
    w_smooth: float = param(0.0, ge=0.0, doc="weight of the curvature term (0.2 for _Traj)")
    curvature_threshold: float = param(0.5, ge=0.0, le=1.0, doc="tau_c on p = 1 - exp(-|dk|)")
    curvature_scale: float = param(1.0, doc="lam_c")
    time_cost: float = param(
        0.0,
        unit="per step",
        ge=0.0,
        doc="a cost charged every control step of the episode (0.25 s), its last one included: "
        "not a published term, for probing a faster robot (0: none, the term is left out)",
    )

    @functools.cached_property
    def scalars(self) -> tuple[float, float, float, float, float, float]:
        """``(collision, goal, discomfort_distance, offset, slope, progress)`` as floats.

        Made once: the reward is computed every step.
        """
        return (
            float(self.collision),
            float(self.goal),
            float(self.discomfort_distance),
            float(self.discomfort_offset),
            float(self.discomfort_slope),
            float(self.progress),
        )


PUBLISHED_REWARD = RewardSpec(
    collision=-0.25,
    goal=1.0,
    discomfort_distance=0.2,
    discomfort_offset=-0.1,
    discomfort_slope=0.5,
    progress=0.1,
)
"""The published method's terms (collision -0.25, discomfort within 0.2 m, goal +1), with the
sweep's best progress coefficient among them, ``c`` = 0.1 (docs/definitions.md §5)."""


@dataclasses.dataclass(frozen=True)
class ScoringSpec:
    """Suite parameters of the scorer (docs/definitions.md §4)."""

    tau_S: float = param(0.05, gt=0.0, le=1.0, doc="collision-rate scale of F_saf (fraction)")


@dataclasses.dataclass(frozen=True)
class ProtocolSpec:
    """How many seeds and episodes a full run of the suite takes (docs/definitions.md §2)."""

    seeds: int = param(10, ge=1, le=100_000, doc="number of seeds S")
    episodes: int = param(500, ge=1, le=10_000_000, doc="episodes per seed E")
    first_seed: int = param(0, ge=0, doc="seeds are first_seed .. first_seed + S - 1")
