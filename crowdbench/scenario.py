"""Scenario suites: YAML validated into a frozen spec, and episodes generated from ``(seed, k)``.

A suite file describes one scene family (its layout, robots and crowd), the world's stepping,
the robot's reward, the scorer's suite parameters and the evaluation protocol. Every key is
declared once here, with its type, unit, default and meaning; ``crowdbench scenarios --help``
and the README's table are generated from these declarations.

Episode ``k`` of seed ``s`` is a pure function of ``(s, k)``: the layout draws starts, goals and
obstacles from ``numpy.random.default_rng(SeedSequence([s, k]))`` and the crowd's runtime
randomness (goal switches) from the independent stream ``SeedSequence([s, k, 1])``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar, Literal

import numba as nb
import numpy as np
import yaml

from crowdbench.config import ConfigError, build, param, to_dict
from crowdbench.resources import shipped_suites  # the suites, found through importlib.resources

ScenarioError = ConfigError
MAX_AGENTS = 1000  # a suite with more agents than this is refused as a likely typo
MAX_COORD = 1000.0  # m: coordinates beyond this are refused (float32 observations stay exact)
ZONE_MARGIN = 0.5  # m: start zones keep a 0.3 m human clear of walls and ends, with a gap
MAX_SWEEP_SETTINGS = 10_000  # planner settings a suite's sweeps may expand to


@dataclasses.dataclass(frozen=True)
class PlannerRef:
    """A planner by name with parameters: ``{name: orca, params: {time_horizon: 2.0}}``."""

    name: str = param(doc="registered planner name or 'package.module:Class'")
    params: dict[str, Any] = param(factory=dict, doc="keyword parameters of the planner")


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
    """The learning robot's reward (docs/definitions.md §5)."""

    collision: float = param(-0.25, doc="reward on collision")
    goal: float = param(1.0, doc="reward on reaching the goal")
    discomfort_distance: float = param(0.2, unit="m", ge=0.0, doc="d below which it is penalised")
    discomfort_offset: float = param(-0.1, doc="penalty at d = 0")
    discomfort_slope: float = param(0.5, unit="1/m", doc="penalty slope: offset + slope * d")
    progress: float = param(
        1.0,
        unit="1/m",
        doc="(choice) c of the progress term c (dist_{t-1} - dist_t): 8 over the 8 m run. It "
        "must outweigh the curvature term that PPO's exploration noise alone triggers "
        "(measured: -0.08 a step at std 0.9 m/s, -4 an episode): with c = 0.1, _Traj "
        "learned to end every episode by colliding",
    )
    w_smooth: float = param(0.0, ge=0.0, doc="weight of the curvature term (0.2 for _Traj)")
    curvature_threshold: float = param(0.5, ge=0.0, le=1.0, doc="tau_c on p = 1 - exp(-|dk|)")
    curvature_scale: float = param(1.0, doc="lam_c")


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


@dataclasses.dataclass
class Crowd:
    """What a layout's flow rules see of one episode: its humans and its robots' ends.

    Arrays are the sim's own (humans only, in agent order); a rule reads them and returns
    new values, it does not write into them.
    """

    positions: np.ndarray  # (H, 2) m
    goals: np.ndarray  # (H, 2) m
    radii: np.ndarray  # (H,) m
    v_pref: np.ndarray  # (H,) m/s
    fixed: np.ndarray  # (P, 2) m: every robot's start and goal
    fixed_r: np.ndarray  # (P,) m: their robots' radii
    walls: np.ndarray  # (S, 4) m


@dataclasses.dataclass(frozen=True)
class Layout:
    """Base of the scene layouts; ``type`` in YAML picks the subclass."""

    kind: ClassVar[str] = ""
    can_respawn: ClassVar[bool] = False  # implements :meth:`respawn` (flow.on_arrival)

    def place(
        self,
        rng: np.random.Generator,
        radii: np.ndarray,
        fixed: np.ndarray,
        fixed_r: np.ndarray,
        walls: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Draw humans' starts and goals ``(n, 2)`` clear of ``fixed`` points (robot ends)."""
        raise NotImplementedError

    def walls(self) -> np.ndarray:
        """Static wall segments ``(S, 4)`` of the layout (m)."""
        return np.zeros((0, 4))

    def draw_walls(self, rng: np.random.Generator, keep_clear: np.ndarray) -> np.ndarray:
        """The walls of one episode ``(S, 4)``: the fixed ones, unless the layout draws them.

        ``keep_clear`` holds the robots' starts and goals ``(P, 2)``, which drawn walls avoid.
        """
        return self.walls()

    def new_goal(self, rng: np.random.Generator, crowd: Crowd, i: int) -> np.ndarray:
        """A fresh random goal ``(2,)`` (m) for human ``i`` of ``crowd`` (continuous flow)."""
        raise NotImplementedError

    def respawn(
        self, rng: np.random.Generator, crowd: Crowd, i: int
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """A fresh start and goal for human ``i``, replacing it; ``None``: no clear place."""
        raise NotImplementedError(f"layout {self.kind} cannot respawn humans")

    def extent(self) -> float:
        """Half-width of a square holding the whole scene (m)."""
        raise NotImplementedError


_TRIES = 2000  # draws per human before a layout is declared too crowded


@nb.njit(cache=True)
def _placement_clear(
    s, g, r, starts, goals, n_placed, radii, fixed, fixed_r, gap, walls
):  # pragma: no cover - compiled
    """Whether a human of radius ``r`` may start at ``s`` and head for ``g``.

    Each of ``s`` and ``g`` keeps ``gap`` (m) of free space from the first ``n_placed`` starts
    (goals) placed before, from every robot start and goal in ``fixed``, and from every wall
    segment. One compiled pass: a reset places a whole crowd this way, a few tries a human.
    """
    for p, placed in ((s, starts), (g, goals)):
        for j in range(n_placed):
            if not math.hypot(placed[j, 0] - p[0], placed[j, 1] - p[1]) >= radii[j] + r + gap:
                return False
        for j in range(fixed.shape[0]):
            if not math.hypot(fixed[j, 0] - p[0], fixed[j, 1] - p[1]) >= fixed_r[j] + r + gap:
                return False
        for j in range(walls.shape[0]):
            ax, ay = walls[j, 0], walls[j, 1]
            ex, ey = walls[j, 2] - ax, walls[j, 3] - ay
            t = ((p[0] - ax) * ex + (p[1] - ay) * ey) / max(ex * ex + ey * ey, 1e-12)
            t = min(max(t, 0.0), 1.0)
            if not math.hypot(p[0] - (ax + t * ex), p[1] - (ay + t * ey)) >= r + gap:
                return False
    return True


def _rejection(
    draw: Any,
    rng: np.random.Generator,
    radii: np.ndarray,
    fixed: np.ndarray,
    fixed_r: np.ndarray,
    gap: float,
    what: str,
    walls: np.ndarray,
    tries: int = _TRIES,
) -> tuple[np.ndarray, np.ndarray]:
    """Place humans one by one, redrawing any start or goal that comes too close.

    Too close: to a start or goal placed before, to a robot's start or goal, or to a wall.
    """
    n = len(radii)
    starts, goals = np.zeros((n, 2)), np.zeros((n, 2))
    radii = np.asarray(radii, dtype=float)
    fixed = np.ascontiguousarray(fixed, dtype=float).reshape(-1, 2)
    fixed_r = np.asarray(fixed_r, dtype=float)
    walls = np.ascontiguousarray(walls, dtype=float).reshape(-1, 4)
    for i in range(n):
        r = float(radii[i])
        for _ in range(tries):
            s, g = draw(rng, i)
            if _placement_clear(s, g, r, starts, goals, i, radii, fixed, fixed_r, gap, walls):
                starts[i], goals[i] = s, g
                break
        else:
            raise ConfigError(_crowded(what, i, n, tries))
    return starts, goals


def _crowded(what: str, i: int, n: int, tries: int = _TRIES) -> str:
    """The error for a crowd that does not fit: human ``i`` of ``n`` found no place."""
    return (
        f"layout {what}: could not place human {i} of {n} without overlap "
        f"after {tries} tries: too many humans for the space"
    )


@nb.njit(cache=True)
def _clear_of(p, r, pos, goals, radii, n, skip, fixed, fixed_r, gap):  # pragma: no cover
    """Whether point ``p`` keeps ``r + r_j + gap`` (m) from every agent's position and goal.

    The agents are the first ``n`` rows of ``pos``/``goals`` (all but row ``skip``; -1:
    none) and the robot ends ``fixed``, which are positions and goals both: CrowdSim's
    rejection test (``generate_circle_crossing_human``, ``update_human_goals_randomly``).
    """
    for j in range(n):
        if j == skip:
            continue
        d = r + radii[j] + gap
        if not math.hypot(pos[j, 0] - p[0], pos[j, 1] - p[1]) >= d:
            return False
        if not math.hypot(goals[j, 0] - p[0], goals[j, 1] - p[1]) >= d:
            return False
    for j in range(fixed.shape[0]):
        if not math.hypot(fixed[j, 0] - p[0], fixed[j, 1] - p[1]) >= fixed_r[j] + r + gap:
            return False
    return True


@nb.njit(cache=True)
def _clear_of_walls(p, r, gap, walls):  # pragma: no cover - compiled
    """Whether point ``p`` keeps ``r + gap`` (m) from every wall segment."""
    for j in range(walls.shape[0]):
        ax, ay = walls[j, 0], walls[j, 1]
        ex, ey = walls[j, 2] - ax, walls[j, 3] - ay
        t = ((p[0] - ax) * ex + (p[1] - ay) * ey) / max(ex * ex + ey * ey, 1e-12)
        t = min(max(t, 0.0), 1.0)
        if not math.hypot(p[0] - (ax + t * ex), p[1] - (ay + t * ey)) >= r + gap:
            return False
    return True


@nb.njit(cache=True)
def _draw_on_circle(
    rng, radius, lo, hi, r, pos, goals, radii, n, fixed, fixed_r, gap, walls, tries
):  # pragma: no cover - compiled
    """One circle-crossing human of radius ``r``: its start, and whether it found a place.

    A start is ``radius (cos a, sin a) + (u1, u2)``, ``a ~ U[0, 2 pi)``, ``u ~ U[lo, hi)``
    per axis, its goal the antipode; a start is drawn again while it lies too close to one
    of the first ``n`` humans' positions or goals or to a robot end (:func:`_clear_of`), or
    it or its goal to a wall. numba's ``Generator`` draws NumPy's numbers from the same state.
    """
    s = np.empty(2)
    g = np.empty(2)
    for _ in range(tries):
        a = rng.uniform(0.0, 2 * math.pi)
        s[0] = radius * math.cos(a)
        s[1] = radius * math.sin(a)
        s[0] += rng.uniform(lo, hi)
        s[1] += rng.uniform(lo, hi)
        g[0] = -s[0]
        g[1] = -s[1]
        if (
            _clear_of(s, r, pos, goals, radii, n, -1, fixed, fixed_r, gap)
            and _clear_of_walls(s, r, gap, walls)
            and _clear_of_walls(g, r, gap, walls)
        ):
            return s, True
    return s, False


@nb.njit(cache=True)
def _place_on_circle(
    rng, radius, lo, hi, radii, fixed, fixed_r, gap, walls, tries
):  # pragma: no cover - compiled
    """A whole crowd, human after human, by :func:`_draw_on_circle`.

    Returns the starts, the goals and the first human that found no clear place in
    ``tries`` draws (-1: none).
    """
    n = radii.shape[0]
    starts = np.zeros((n, 2))
    goals = np.zeros((n, 2))
    for i in range(n):
        s, ok = _draw_on_circle(
            rng, radius, lo, hi, radii[i], starts, goals, radii, i, fixed, fixed_r, gap, walls,
            tries,
        )  # fmt: skip
        if not ok:
            return starts, goals, i
        starts[i] = s
        goals[i, 0] = -s[0]
        goals[i, 1] = -s[1]
    return starts, goals, -1


@nb.njit(cache=True)
def _goal_on_circle(
    rng, radius, width, i, pos, goals, radii, fixed, fixed_r, gap, tries
):  # pragma: no cover - compiled
    """A new goal for human ``i`` (CrowdSim ``update_human_goals_randomly``).

    ``radius (cos a, sin a) + (u1 - 1/2, u2 - 1/2) width``, ``u ~ U[0, 1)``, drawn again while
    it lies too close to another human's position or goal or to a robot end. Returns the
    goal and whether it found a clear one in ``tries`` draws.
    """
    g = np.empty(2)
    for _ in range(tries):
        a = rng.random() * 2 * math.pi
        g[0] = radius * math.cos(a) + (rng.random() - 0.5) * width
        g[1] = radius * math.sin(a) + (rng.random() - 0.5) * width
        if _clear_of(g, radii[i], pos, goals, radii, pos.shape[0], i, fixed, fixed_r, gap):
            return g, True
    return g, False


@dataclasses.dataclass(frozen=True)
class CircleCrossing(Layout):
    """Humans start on a circle (with an offset) and head for the antipodal point.

    CrowdSim's holonomic circle crossing (``CrowdSimVarNum``): each start and each
    respawned human is placed by :func:`_draw_on_circle`; a goal switch draws a point of the
    circle with CrowdSim's goal noise, clear of the others (:func:`_goal_on_circle`).
    """

    kind: ClassVar[str] = "circle_crossing"
    can_respawn: ClassVar[bool] = True
    radius: float = param(4.0, unit="m", gt=0.0, le=500.0, doc="circle radius")
    start_noise: tuple[float, float] = param(
        (0.0, 2.0),
        unit="m",
        ge=-10.0,
        le=10.0,
        doc="a start is offset by u ~ U[lo, hi) per axis (CrowdSim: [0, 2), which leans toward "
        "+x, +y; CrowdNav's original: [-0.5, 0.5))",
    )
    goal_noise: float = param(
        1.0,
        unit="m",
        ge=0.0,
        le=10.0,
        doc="width of the per-axis uniform noise of a switched goal for a 1 m/s human, scaled "
        "by v_pref / (1 m/s) as CrowdSim scales it",
    )
    gap: float = param(
        0.25,
        unit="m",
        ge=0.0,
        le=10.0,
        doc="free space a placed start or new goal keeps from others' positions and goals "
        "(CrowdSim: its discomfort_dist 0.25)",
    )

    def __post_init__(self) -> None:
        lo, hi = self.start_noise
        if lo >= hi:
            raise ValueError(f"start_noise: low {lo} must be below high {hi}")

    def place(
        self,
        rng: np.random.Generator,
        radii: np.ndarray,
        fixed: np.ndarray,
        fixed_r: np.ndarray,
        walls: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Starts on the circle with CrowdSim's offset; goals antipodal.

        The draws and redraws in one compiled call (:func:`_place_on_circle`): the training
        env places a crowd at every reset.
        """
        n = len(radii)
        starts, goals, failed = _place_on_circle(
            rng,
            self.radius,
            *self.start_noise,
            np.asarray(radii, dtype=float),
            np.ascontiguousarray(fixed, dtype=float).reshape(-1, 2),
            np.asarray(fixed_r, dtype=float),
            self.gap,
            np.ascontiguousarray(walls, dtype=float).reshape(-1, 4),
            _TRIES,
        )
        if failed >= 0:
            raise ConfigError(_crowded(self.kind, failed, n))
        return starts, goals

    def new_goal(self, rng: np.random.Generator, crowd: Crowd, i: int) -> np.ndarray:
        """A point of the circle with CrowdSim's goal noise, clear of the others.

        A human for whom no clear goal turns up in ``_TRIES`` draws keeps its goal.
        """
        goal, ok = _goal_on_circle(
            rng,
            self.radius,
            self.goal_noise * float(crowd.v_pref[i]),
            i,
            crowd.positions,
            crowd.goals,
            crowd.radii,
            crowd.fixed,
            crowd.fixed_r,
            self.gap,
            _TRIES,
        )
        return goal if ok else crowd.goals[i].copy()

    def respawn(
        self, rng: np.random.Generator, crowd: Crowd, i: int
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """A freshly placed human in place of human ``i`` (CrowdSim's rule on arrival).

        Placed as at the start of an episode, clear of every human (the one it replaces
        included, as in CrowdSim) and of the robots' starts and goals.
        """
        start, ok = _draw_on_circle(
            rng,
            self.radius,
            *self.start_noise,
            float(crowd.radii[i]),
            crowd.positions,
            crowd.goals,
            crowd.radii,
            crowd.positions.shape[0],
            crowd.fixed,
            crowd.fixed_r,
            self.gap,
            crowd.walls,
            _TRIES,
        )
        return (start, -start) if ok else None

    def extent(self) -> float:
        """Circle radius plus the largest offset and a margin."""
        return self.radius + max(abs(v) for v in self.start_noise) + 6.0

    def capacity(self, max_radius: float) -> int:
        """How many discs of ``max_radius`` fit around the circle with ``gap`` between them."""
        return int(2 * math.pi * self.radius // (2 * max_radius + self.gap))


@dataclasses.dataclass(frozen=True)
class SquareCrossing(Layout):
    """Humans start on one side of a square and cross to a random point on the other."""

    kind: ClassVar[str] = "square_crossing"
    width: float = param(10.0, unit="m", gt=0.0, le=500.0, doc="side of the square")
    gap: float = param(0.2, unit="m", ge=0.0, le=10.0, doc="minimum free space between starts")

    def _side_point(self, g: np.random.Generator, sign: float) -> np.ndarray:
        return np.array([sign * g.uniform(0.0, self.width / 2), g.uniform(-0.5, 0.5) * self.width])

    def place(
        self,
        rng: np.random.Generator,
        radii: np.ndarray,
        fixed: np.ndarray,
        fixed_r: np.ndarray,
        walls: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """CrowdNav's square crossing: start in one half, goal in the other."""

        def draw(g: np.random.Generator, i: int) -> tuple[np.ndarray, np.ndarray]:
            sign = 1.0 if g.random() > 0.5 else -1.0
            return self._side_point(g, sign), self._side_point(g, -sign)

        return _rejection(draw, rng, radii, fixed, fixed_r, self.gap, self.kind, walls)

    def new_goal(self, rng: np.random.Generator, crowd: Crowd, i: int) -> np.ndarray:
        """A random point in the half the human is not in."""
        return self._side_point(rng, -1.0 if crowd.positions[i, 0] > 0 else 1.0)

    def extent(self) -> float:
        """Half the square plus a margin."""
        return self.width / 2 + 6.0


class TwoZones(Layout):
    """A layout with a start zone above y = 0 and one below; humans cross between them.

    Subclasses give ``_zone_point(rng, side)``, a random point of the zone on ``side`` (+1
    above, -1 below), and a ``gap`` field.
    """

    gap: float

    def _zone_point(self, g: np.random.Generator, side: float) -> np.ndarray:
        raise NotImplementedError

    def place(
        self,
        rng: np.random.Generator,
        radii: np.ndarray,
        fixed: np.ndarray,
        fixed_r: np.ndarray,
        walls: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Half the crowd starts in each zone (even humans above) and heads for the other."""

        def draw(g: np.random.Generator, i: int) -> tuple[np.ndarray, np.ndarray]:
            side = 1.0 if i % 2 == 0 else -1.0
            return self._zone_point(g, side), self._zone_point(g, -side)

        return _rejection(draw, rng, radii, fixed, fixed_r, self.gap, self.kind, walls)

    def new_goal(self, rng: np.random.Generator, crowd: Crowd, i: int) -> np.ndarray:
        """A point in the other zone."""
        return self._zone_point(rng, -1.0 if crowd.positions[i, 1] > 0 else 1.0)


@dataclasses.dataclass(frozen=True)
class Corridor(TwoZones):
    """A corridor along y between two walls, with a bidirectional flow of humans."""

    kind: ClassVar[str] = "corridor"
    length: float = param(14.0, unit="m", gt=0.0, le=500.0, doc="length of the walls (along y)")
    width: float = param(3.0, unit="m", gt=0.0, le=100.0, doc="free width between the walls")
    end_zone: float = param(3.0, unit="m", gt=0.0, doc="depth of the start/goal zones at each end")
    gap: float = param(0.1, unit="m", ge=0.0, le=10.0, doc="minimum free space between starts")

    def __post_init__(self) -> None:
        if 2 * self.end_zone >= self.length:
            raise ValueError("corridor end_zone must be less than half the length")

    def _zone_point(self, g: np.random.Generator, end: float) -> np.ndarray:
        half = self.length / 2
        margin = ZONE_MARGIN
        x = g.uniform(-self.width / 2 + margin, self.width / 2 - margin)
        y = end * g.uniform(half - self.end_zone, half - margin)
        return np.array([x, y])

    def walls(self) -> np.ndarray:
        """The two long walls."""
        w, h = self.width / 2, self.length / 2
        return np.array([[-w, -h, -w, h], [w, -h, w, h]])

    def extent(self) -> float:
        """Half the length plus a margin."""
        return max(self.length / 2, self.width / 2) + 6.0


@dataclasses.dataclass(frozen=True)
class Bottleneck(TwoZones):
    """A wall across the scene at y = 0 with a door; humans cross it both ways."""

    kind: ClassVar[str] = "bottleneck"
    door_width: float = param(1.2, unit="m", gt=0.0, le=100.0, doc="free width of the door")
    wall_length: float = param(12.0, unit="m", gt=0.0, le=500.0, doc="length of the wall")
    zone_width: float = param(6.0, unit="m", gt=0.0, le=500.0, doc="width of the start zones")
    zone_near: float = param(1.5, unit="m", gt=0.0, doc="distance of a start zone from the wall")
    zone_far: float = param(4.5, unit="m", gt=0.0, doc="far edge of a start zone")
    gap: float = param(0.1, unit="m", ge=0.0, le=10.0, doc="minimum free space between starts")

    def __post_init__(self) -> None:
        if self.door_width >= self.wall_length:
            raise ValueError("bottleneck door_width must be less than wall_length")
        if self.zone_near >= self.zone_far:
            raise ValueError("bottleneck zone_near must be less than zone_far")

    def _zone_point(self, g: np.random.Generator, side: float) -> np.ndarray:
        return np.array(
            [
                g.uniform(-self.zone_width / 2, self.zone_width / 2),
                side * g.uniform(self.zone_near, self.zone_far),
            ]
        )

    def walls(self) -> np.ndarray:
        """The wall in two pieces either side of the door."""
        d, w = self.door_width / 2, self.wall_length / 2
        return np.array([[-w, 0.0, -d, 0.0], [d, 0.0, w, 0.0]])

    def extent(self) -> float:
        """Half the wall plus a margin."""
        return max(self.wall_length / 2, self.zone_far) + 6.0


@dataclasses.dataclass(frozen=True)
class ObstacleField(SquareCrossing):
    """Square crossing among random axis-aligned boxes, drawn anew for every episode.

    Boxes keep ``clearance`` from the robots' starts and goals (so that a straight start is
    always possible) and from each other; humans' starts and goals keep ``gap`` from them.
    """

    kind: ClassVar[str] = "obstacle_field"
    n_obstacles: int = param(6, ge=0, le=200, doc="number of boxes")
    size_min: float = param(0.4, unit="m", gt=0.0, le=50.0, doc="smallest side of a box")
    size_max: float = param(1.2, unit="m", gt=0.0, le=50.0, doc="largest side of a box")
    clearance: float = param(1.0, unit="m", ge=0.0, le=50.0, doc="free space around robot ends")

    def __post_init__(self) -> None:
        if self.size_min > self.size_max:
            raise ValueError("obstacle_field size_min must not exceed size_max")

    def draw_walls(self, rng: np.random.Generator, keep_clear: np.ndarray) -> np.ndarray:
        """Boxes (4 segments each) placed by rejection inside the square."""
        boxes: list[tuple[float, float, float, float]] = []  # cx, cy, half w, half h
        ends = np.asarray(keep_clear, dtype=float).reshape(-1, 2)
        half = self.width / 2
        for _ in range(self.n_obstacles):
            for _ in range(500):
                hw, hh = rng.uniform(self.size_min, self.size_max, size=2) / 2
                cx, cy = rng.uniform(-half + hw, half - hw), rng.uniform(-half + hh, half - hh)
                near_end = np.any(
                    (np.abs(ends[:, 0] - cx) < hw + self.clearance)
                    & (np.abs(ends[:, 1] - cy) < hh + self.clearance)
                )
                overlap = any(
                    abs(cx - bx) < hw + bw + self.gap and abs(cy - by) < hh + bh + self.gap
                    for bx, by, bw, bh in boxes
                )
                if not near_end and not overlap:
                    boxes.append((cx, cy, hw, hh))
                    break
            else:
                raise ConfigError(
                    f"layout {self.kind}: could not place {self.n_obstacles} boxes in a "
                    f"{self.width} m square"
                )
        segs = []
        for cx, cy, hw, hh in boxes:
            x0, x1, y0, y1 = cx - hw, cx + hw, cy - hh, cy + hh
            segs += [[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]]
        return np.array(segs, dtype=float).reshape(-1, 4)


LAYOUTS: dict[str, type[Layout]] = {
    cls.kind: cls for cls in (CircleCrossing, SquareCrossing, Corridor, Bottleneck, ObstacleField)
}
Layout.variants = LAYOUTS  # type: ignore[attr-defined]  # config.build picks by ``type``


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A validated, frozen scenario suite (see the module docstring)."""

    name: str = param(doc="suite name, used in results and leaderboards")
    layout: Layout = param(doc="scene layout: {type: circle_crossing | square_crossing | ...}")
    humans: tuple[HumanGroup, ...] = param(doc="the crowd: one group or a list of groups")
    description: str = param("", doc="one paragraph for the README and the leaderboard")
    robots: tuple[RobotSpec, ...] = param((RobotSpec(),), doc="the robots (one by default)")
    obstacles: tuple[tuple[float, float, float, float], ...] = param(
        (), unit="m", ge=-MAX_COORD, le=MAX_COORD, doc="extra wall segments [x1, y1, x2, y2]"
    )
    robot_visible: bool = param(
        False, doc="humans perceive robots (docs/definitions.md §1: invisible by default)"
    )
    world: WorldSpec = param(factory=WorldSpec, doc="stepping of the world")
    flow: FlowSpec = param(factory=FlowSpec, doc="continuous flow of the crowd")
    reward: RewardSpec = param(factory=RewardSpec, doc="the learning robot's reward")
    scoring: ScoringSpec = param(factory=ScoringSpec, doc="scorer suite parameters")
    protocol: ProtocolSpec = param(factory=ProtocolSpec, doc="seeds and episodes of a full run")
    planners: tuple[str | PlannerSweep, ...] = param(
        (), doc="planners `crowdbench run` tests when given no --planner (sweeps expand)"
    )

    @property
    def n_robots(self) -> int:
        """Number of robots."""
        return len(self.robots)

    @property
    def n_humans(self) -> int:
        """Number of humans over all groups."""
        return sum(g.count for g in self.humans)

    @property
    def agent_names(self) -> list[str]:
        """``robot_0 .. robot_{R-1}, human_0 .. human_{H-1}``: the world's index order."""
        return [f"robot_{i}" for i in range(self.n_robots)] + [
            f"human_{i}" for i in range(self.n_humans)
        ]

    def segments(self) -> np.ndarray:
        """The fixed wall segments ``(S, 4)``: the layout's and the extra ones (m).

        A layout that draws walls per episode (``obstacle_field``) adds its own to each
        :class:`Episode`.
        """
        extra = np.array(self.obstacles, dtype=float).reshape(-1, 4)
        return np.concatenate([self.layout.walls(), extra])

    def extent(self) -> float:
        """Half-width of the square that bounds every position of the suite (m)."""
        pts = [abs(v) for r in self.robots for v in (*r.start, *r.goal)]
        pts += [r.random_ends.half_width for r in self.robots if r.random_ends is not None]
        pts += [abs(v) for v in np.ravel(self.segments())]
        return float(max([self.layout.extent(), *[p + 6.0 for p in pts]]))

    def digest(self) -> str:
        """A hash of the scene's definition: results of different definitions never mix.

        The list of ``planners`` to test and the learning robot's ``reward`` are not part of
        the scene, and not of the hash: neither changes what a planner meets.
        """
        scene = {k: v for k, v in self.to_dict().items() if k not in ("planners", "reward")}
        blob = json.dumps(scene, sort_keys=True, default=str).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        """The definition as plain data (the layout's ``type`` included)."""
        d = to_dict(self)
        d["layout"] = {"type": self.layout.kind, **d["layout"]}
        return d

    def replace(self, **changes: Any) -> Scenario:
        """A copy with top-level fields replaced (validated again)."""
        data = self.to_dict()
        data.update(changes)
        return from_dict(data, f"{self.name} (overridden)")

    def episode(self, seed: int, k: int) -> Episode:
        """Episode ``k`` of ``seed``: starts, goals, bodies and walls, from ``(seed, k)`` alone."""
        return generate_episode(self, seed, k)


@dataclasses.dataclass(frozen=True)
class Episode:
    """The initial state of one episode; agents in ``Scenario.agent_names`` order."""

    seed: int
    index: int
    positions: np.ndarray  # (A, 2) m
    goals: np.ndarray  # (A, 2) m
    radii: np.ndarray  # (A,) m
    v_max: np.ndarray  # (A,) m/s
    segments: np.ndarray  # (S, 4) m
    flow_seed: np.random.SeedSequence

    def optimal_time(self, r: int) -> float:
        """``T*`` of robot ``r``: its straight start-goal distance over its ``v_max`` (s)."""
        return math.dist(self.positions[r].tolist(), self.goals[r].tolist()) / float(self.v_max[r])


def generate_episode(spec: Scenario, seed: int, k: int) -> Episode:
    """Draw episode ``k`` of ``seed`` (see :meth:`Scenario.episode`)."""
    if seed < 0 or k < 0:
        raise ValueError(f"seed and episode index must be >= 0, got ({seed}, {k})")
    rng = np.random.default_rng(np.random.SeedSequence([seed, k]))
    radii, vmax = [], []
    for group in spec.humans:
        if group.radius_range:
            radii.append(rng.uniform(*group.radius_range, size=group.count))
        else:
            radii.append(np.full(group.count, group.radius))
        if group.v_pref_range:
            vmax.append(rng.uniform(*group.v_pref_range, size=group.count))
        else:
            vmax.append(np.full(group.count, group.v_pref))
    h_radii = np.concatenate(radii) if radii else np.zeros(0)
    h_vmax = np.concatenate(vmax) if vmax else np.zeros(0)
    r_start, r_goal = robot_ends(spec, rng)
    r_radii = np.array([r.radius for r in spec.robots], dtype=float)
    fixed = np.concatenate([r_start, r_goal])
    fixed_r = np.concatenate([r_radii, r_radii])
    walls = np.concatenate(
        [spec.layout.draw_walls(rng, fixed), np.array(spec.obstacles, dtype=float).reshape(-1, 4)]
    )
    h_start, h_goal = spec.layout.place(rng, h_radii, fixed, fixed_r, walls)
    return Episode(
        seed=seed,
        index=k,
        positions=np.concatenate([r_start, h_start]),
        goals=np.concatenate([r_goal, h_goal]),
        radii=np.concatenate([r_radii, h_radii]),
        v_max=np.concatenate([np.array([r.v_max for r in spec.robots], dtype=float), h_vmax]),
        segments=walls,
        flow_seed=np.random.SeedSequence([seed, k, 1]),
    )


def robot_ends(spec: Scenario, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's start and goal ``(R, 2)`` (m) for one episode, drawn first from ``rng``.

    A robot with ``random_ends`` draws both (CrowdSim's holonomic rule, :class:`RandomEnds`)
    until they are far enough apart and its start does not overlap an earlier robot's start
    or goal; the others keep their fixed ends and draw nothing, so that a suite of fixed
    robots generates the same episodes as before the option existed.
    """
    starts = np.array([r.start for r in spec.robots], dtype=float).reshape(-1, 2)
    goals = np.array([r.goal for r in spec.robots], dtype=float).reshape(-1, 2)
    for i, robot in enumerate(spec.robots):
        ends = robot.random_ends
        if ends is None:
            continue
        for _ in range(_TRIES):
            px, py, gx, gy = rng.uniform(-ends.half_width, ends.half_width, 4)
            if math.hypot(px - gx, py - gy) < ends.min_distance:
                continue
            # no start or goal on an earlier robot's start or goal
            clear = all(
                math.hypot(x - q[0], y - q[1]) >= robot.radius + spec.robots[j].radius
                for j in range(i)
                for q in (starts[j], goals[j])
                for x, y in ((px, py), (gx, gy))
            )
            if clear:
                starts[i], goals[i] = (px, py), (gx, gy)
                break
        else:
            raise ConfigError(f"robots[{i}].random_ends: no clear start and goal in {_TRIES} draws")
    return starts, goals


def from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Scenario:
    """Validate a plain mapping into a :class:`Scenario`; never modifies ``data``."""
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"{source}: <top>: expected a mapping of suite keys, got {type(data).__name__}"
        )
    data = dict(data)
    for key in ("humans", "robots"):
        if isinstance(data.get(key), Mapping):
            data[key] = [data[key]]  # one group may be given without a list
    scenario = build(Scenario, data, source)
    _check(scenario, source)
    return scenario


def _check(spec: Scenario, source: str) -> None:
    """Cross-field checks: counts, capacity, overlapping robot starts."""
    if spec.n_robots < 1:
        raise ConfigError(f"{source}: robots: at least one robot is needed")
    if spec.n_robots + spec.n_humans > MAX_AGENTS:
        raise ConfigError(
            f"{source}: humans: {spec.n_humans} humans and {spec.n_robots} robots exceed the "
            f"limit of {MAX_AGENTS} agents"
        )
    if isinstance(spec.layout, CircleCrossing) and spec.n_humans:
        biggest = max(g.max_radius for g in spec.humans)
        cap = spec.layout.capacity(biggest)
        if spec.n_humans > cap:
            raise ConfigError(
                f"{source}: humans: {spec.n_humans} humans of radius {biggest} m do not fit on a "
                f"{spec.layout.radius} m circle with gap {spec.layout.gap} m (at most {cap})"
            )
    for i, a in enumerate(spec.robots):
        for j, b in enumerate(spec.robots[:i]):
            fixed = a.random_ends is None and b.random_ends is None
            if fixed and math.dist(a.start, b.start) < a.radius + b.radius:
                raise ConfigError(f"{source}: robots[{i}].start: overlaps robots[{j}].start")
    if spec.flow.enabled and spec.flow.on_arrival == "respawn" and not spec.layout.can_respawn:
        respawning = [k for k, cls in LAYOUTS.items() if cls.can_respawn]
        raise ConfigError(
            f"{source}: flow.on_arrival: layout {spec.layout.kind} cannot respawn humans "
            f"(layouts that can: {', '.join(respawning)})"
        )
    if spec.world.dt * 1e-3 > spec.world.time_limit:
        raise ConfigError(f"{source}: world.time_limit: shorter than one step")
    _check_planners(spec, source)
    try:
        spec.episode(spec.protocol.first_seed, 0)
    except ConfigError as exc:
        raise ConfigError(f"{source}: humans: {exc}") from None


def _check_planners(spec: Scenario, source: str) -> None:
    """Every planner a suite names exists and its parameters are valid (none is built)."""
    from crowdbench.registry import UnknownPlannerError, resolve

    refs: list[tuple[str, str, dict[str, Any]]] = []
    for i, group in enumerate(spec.humans):
        assert isinstance(group.planner, PlannerRef)
        refs.append((f"humans[{i}].planner", group.planner.name, group.planner.params))
    for i, robot in enumerate(spec.robots):
        if isinstance(robot.planner, PlannerRef):
            refs.append((f"robots[{i}].planner", robot.planner.name, robot.planner.params))
    for i, entry in enumerate(spec.planners):
        if isinstance(entry, PlannerSweep):
            try:
                settings = entry.settings()
            except ValueError as exc:
                raise ConfigError(f"{source}: planners[{i}].{exc}") from None
            refs += [(f"planners[{i}]", entry.name, combo) for combo in settings]
        elif "=" not in entry:  # "name:key=value" strings are checked when the run parses them
            refs.append((f"planners[{i}]", entry, {}))
    for key, name, params in refs:
        try:
            cls = resolve(name)
        except UnknownPlannerError as exc:
            raise ConfigError(f"{source}: {key}: {exc}") from None
        build(cls.Params, params, source, f"{key}.params")


def load(path: str | Path) -> Scenario:
    """Read and validate a suite YAML file (``yaml.safe_load``: no code is ever executed)."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory, not a suite file") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "<parse>"
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{path}: {where}: invalid YAML: {problem}") from None
    return from_dict(data, str(path))


def resolve_scenario(scenario: str | Path | Scenario | Mapping[str, Any]) -> Scenario:
    """Accept a :class:`Scenario`, a mapping, a YAML path or a shipped suite's name."""
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, Mapping):
        return from_dict(scenario)
    path = Path(scenario)
    if not path.exists() and not path.suffix:
        shipped = shipped_suites()
        if str(scenario) in shipped:
            path = shipped[str(scenario)]
        else:
            raise ConfigError(
                f"{scenario}: no such file or shipped suite (shipped: {', '.join(shipped)})"
            )
    return load(path)
