"""Scenario suites: YAML validated into a frozen spec, and episodes generated from ``(seed, k)``.

A suite file describes one scene family (its layout, robots and crowd), the world's stepping,
the robot's reward, the scorer's suite parameters and the evaluation protocol. Every key is
declared once, with its type, unit, default and meaning (the top level here, the parts' in
:mod:`crowdbench.specs`, the layouts' in :mod:`crowdbench.layouts`); ``crowdbench scenarios
--help`` and the README's table are generated from these declarations.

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
from typing import Any

import numpy as np

from crowdbench.config import ConfigError, build, param, read_yaml, to_dict
from crowdbench.layouts import LAYOUTS, CircleCrossing, Layout
from crowdbench.placement import PLACEMENT_TRIES
from crowdbench.resources import shipped_suites  # the suites, found through importlib.resources
from crowdbench.specs import (
    MAX_AGENTS,
    MAX_COORD,
    MAX_SWEEP_SETTINGS,
    FlowSpec,
    HumanGroup,
    PlannerRef,
    PlannerSweep,
    ProtocolSpec,
    RandomEnds,
    RewardSpec,
    RobotSpec,
    ScoringSpec,
    WorldSpec,
)

UNHASHED_AT: dict[tuple[str, str], Any] = {("flow", "clear_of"): "ends"}
"""Keys added to a suite's definition after results were made with it, at the value that plays
the definition as it was before the key existed. :meth:`Scenario.digest` leaves such a key out
at that value, so that adding an option does not make every earlier result (and every trained
policy's record of its suite) look like another scene; at any other value it is hashed."""

__all__ = [  # the suite, and the specs of its parts, where the rest of crowdbench finds them
    "MAX_AGENTS",
    "MAX_COORD",
    "MAX_SWEEP_SETTINGS",
    "Episode",
    "FlowSpec",
    "HumanGroup",
    "PlannerRef",
    "PlannerSweep",
    "ProtocolSpec",
    "RandomEnds",
    "RewardSpec",
    "RobotSpec",
    "Scenario",
    "ScenarioError",
    "ScoringSpec",
    "WorldSpec",
    "from_dict",
    "generate_episode",
    "load",
    "resolve_scenario",
    "robot_ends",
    "shipped_suites",
]

ScenarioError = ConfigError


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
        the scene, and not of the hash: neither changes what a planner meets. Nor is a key of
        :data:`UNHASHED_AT` at its value there.
        """
        scene = {k: v for k, v in self.to_dict().items() if k not in ("planners", "reward")}
        for (section, key), value in UNHASHED_AT.items():
            if scene.get(section, {}).get(key) == value:
                scene[section] = {k: v for k, v in scene[section].items() if k != key}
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


MAX_EXTENDS = 8
"""How many suites a chain of ``extends:`` may pass through."""


def load(path: str | Path) -> Scenario:
    """Read and validate a suite YAML file (safe YAML: no code is ever executed; no key twice).

    A file whose ``extends:`` names another suite (a shipped suite's name, or a YAML path
    relative to this file) holds only what differs from it: its mappings are merged into the
    other suite's key by key, at every depth, and any other value (a list included) replaces
    the other's. It must give its own ``name``, so that its results never pass for the other
    suite's. See :func:`suite_data`.
    """
    path = Path(path)
    return from_dict(suite_data(path), str(path))


def suite_data(path: str | Path, _chain: tuple[Path, ...] = ()) -> Any:
    """A suite file's keys with its ``extends:`` chain merged in (:func:`load` validates them).

    What the file holds, as it is, when it is not a mapping with ``extends:``.
    """
    path = Path(path)
    data = read_yaml(path, "suite file")
    if not isinstance(data, Mapping) or "extends" not in data:
        return data  # from_dict names a non-mapping itself
    base = data["extends"]
    if not isinstance(base, str) or not base:
        raise ConfigError(f"{path}: extends: expected a suite's name or a YAML path, got {base!r}")
    if "name" not in data:
        raise ConfigError(f"{path}: name: a suite that extends {base} needs a name of its own")
    chain = (*_chain, path.resolve())
    if len(chain) > MAX_EXTENDS:
        raise ConfigError(f"{path}: extends: a chain of more than {MAX_EXTENDS} suites")
    target = path.parent / base
    if not target.exists() and not Path(base).suffix:
        shipped = shipped_suites()
        if base not in shipped:
            raise ConfigError(
                f"{path}: extends: {base}: no such file or shipped suite (shipped: "
                f"{', '.join(shipped)})"
            )
        target = shipped[base]
    if target.resolve() in chain:
        names = " -> ".join(p.name for p in (*chain, target.resolve()))
        raise ConfigError(f"{path}: extends: a cycle: {names}")
    return _merge(suite_data(target, chain), {k: v for k, v in data.items() if k != "extends"})


def _merge(base: Any, over: Any) -> Any:
    """``over`` on top of ``base``: mappings merged key by key, anything else replaced."""
    if not (isinstance(base, Mapping) and isinstance(over, Mapping)):
        return over
    out = dict(base)
    for key, value in over.items():
        out[key] = _merge(base[key], value) if key in base else value
    return out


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
