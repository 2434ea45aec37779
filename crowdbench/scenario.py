"""Scenario suites: YAML validated into a frozen spec, and episodes generated from ``(seed, k)``.

A suite file describes one scene family (its layout, robots and crowd), the world's stepping,
the robot's reward, the scorer's suite parameters and the evaluation protocol. Every key is
declared once, with its type, unit, default and meaning (here, and the layouts' in
:mod:`crowdbench.layouts`); ``crowdbench scenarios --help`` and the README's table are generated
from these declarations.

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
from typing import Any, Literal

import numpy as np
import yaml

from crowdbench.config import ConfigError, build, param, to_dict
from crowdbench.layouts import LAYOUTS, PLACEMENT_TRIES, CircleCrossing, Layout
from crowdbench.resources import shipped_suites  # the suites, found through importlib.resources

ScenarioError = ConfigError
MAX_AGENTS = 1000  # a suite with more agents than this is refused as a likely typo
MAX_COORD = 1000.0  # m: coordinates beyond this are refused (float32 observations stay exact)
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
        for _ in range(PLACEMENT_TRIES):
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
            raise ConfigError(
                f"robots[{i}].random_ends: no clear start and goal in {PLACEMENT_TRIES} draws"
            )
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
