"""Scene layouts: where a suite's humans start and go, its walls, and its crowd's flow rules.

A layout is the ``layout:`` mapping of a suite file, picked by its ``type`` (the class's
``kind``). The shipped ones are :class:`CircleCrossing` (CrowdSim's, with its respawn rule),
:class:`SquareCrossing`, :class:`Corridor`, :class:`Bottleneck` and :class:`ObstacleField`;
a third-party package adds one by declaring it under the ``crowdbench.layouts`` entry points
(``my_layout = "my_pkg.layouts:MyLayout"``), read when a suite first names a type that is not
shipped. Placement by rejection runs in the compiled kernels of :mod:`crowdbench.placement`:
the training env places a crowd at every reset.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import math
from collections.abc import Iterator, Mapping
from typing import ClassVar

import numpy as np

from crowdbench.config import ConfigError, param
from crowdbench.placement import (
    PLACEMENT_TRIES,
    crowded_message,
    draw_on_circle,
    goals_on_circle,
    place_by_rejection,
    place_on_circle,
)

ZONE_MARGIN = 0.5  # m: start zones keep a 0.3 m human clear of walls and ends, with a gap
LAYOUT_ENTRY_POINTS = "crowdbench.layouts"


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
    fixed: np.ndarray  # (P, 2) m: robots' starts and goals, and where they are (clear_of: robots)
    fixed_r: np.ndarray  # (P,) m: their robots' radii
    walls: np.ndarray  # (S, 4) m


@dataclasses.dataclass(frozen=True)
class Layout:
    """Base of the scene layouts; ``type`` in YAML picks the subclass."""

    kind: ClassVar[str] = ""
    can_respawn: ClassVar[bool] = False  # implements :meth:`respawn` (flow.on_arrival)
    # the kinds a suite's layout.type picks from (config.build reads it from this class's own
    # attributes): the registry at the end of this module, which plugins extend
    variants: ClassVar[Mapping[str, type[Layout]]]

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

    def new_goals(self, rng: np.random.Generator, crowd: Crowd, humans: np.ndarray) -> np.ndarray:
        """Fresh goals ``(len(humans), 2)`` (m) for ``humans``, drawn one after the other.

        Each human's draw sees the new goals of those before it, as :meth:`new_goal` called in
        turn with every goal written back would. A layout may compile the loop (one call for a
        whole switch time); the default calls :meth:`new_goal`.
        """
        goals = crowd.goals.copy()
        drawing = dataclasses.replace(crowd, goals=goals)
        for j in humans.tolist():
            goals[j] = self.new_goal(rng, drawing, j)
        return goals[humans]

    def respawn(
        self, rng: np.random.Generator, crowd: Crowd, i: int
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """A fresh start and goal for human ``i``, replacing it; ``None``: no clear place."""
        raise NotImplementedError(f"layout {self.kind} cannot respawn humans")

    def extent(self) -> float:
        """Half-width of a square holding the whole scene (m)."""
        raise NotImplementedError


@dataclasses.dataclass(frozen=True)
class CircleCrossing(Layout):
    """Humans start on a circle (with an offset) and head for the antipodal point.

    CrowdSim's holonomic circle crossing (``CrowdSimVarNum``): each start and each
    respawned human is placed by :func:`draw_on_circle`; a goal switch draws a point of the
    circle with CrowdSim's goal noise, clear of the others (:func:`goals_on_circle`).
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

        The draws and redraws in one compiled call (:func:`place_on_circle`): the training
        env places a crowd at every reset.
        """
        n = len(radii)
        starts, goals, failed = place_on_circle(
            rng,
            self.radius,
            *self.start_noise,
            np.asarray(radii, dtype=float),
            np.ascontiguousarray(fixed, dtype=float).reshape(-1, 2),
            np.asarray(fixed_r, dtype=float),
            self.gap,
            np.ascontiguousarray(walls, dtype=float).reshape(-1, 4),
            PLACEMENT_TRIES,
        )
        if failed >= 0:
            raise ConfigError(crowded_message(self.kind, failed, n))
        return starts, goals

    def new_goal(self, rng: np.random.Generator, crowd: Crowd, i: int) -> np.ndarray:
        """A point of the circle with CrowdSim's goal noise, clear of the others.

        A human for whom no clear goal turns up in ``PLACEMENT_TRIES`` draws keeps its goal.
        """
        return self.new_goals(rng, crowd, np.array([i]))[0]

    def new_goals(self, rng: np.random.Generator, crowd: Crowd, humans: np.ndarray) -> np.ndarray:
        """:meth:`new_goal` of each of ``humans`` in turn, in one compiled call."""
        return goals_on_circle(
            rng,
            self.radius,
            self.goal_noise * crowd.v_pref[humans].astype(float),
            humans.astype(np.int64),
            crowd.positions,
            crowd.goals,
            crowd.radii,
            crowd.fixed,
            crowd.fixed_r,
            self.gap,
            PLACEMENT_TRIES,
        )

    def respawn(
        self, rng: np.random.Generator, crowd: Crowd, i: int
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """A freshly placed human in place of human ``i`` (CrowdSim's rule on arrival).

        Placed as at the start of an episode, clear of every human (the one it replaces
        included, as in CrowdSim) and of the robots' starts and goals.
        """
        start, ok = draw_on_circle(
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
            PLACEMENT_TRIES,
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

        return place_by_rejection(draw, rng, radii, fixed, fixed_r, self.gap, self.kind, walls)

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

        return place_by_rejection(draw, rng, radii, fixed, fixed_r, self.gap, self.kind, walls)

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


SHIPPED_LAYOUTS: tuple[type[Layout], ...] = (
    CircleCrossing,
    SquareCrossing,
    Corridor,
    Bottleneck,
    ObstacleField,
)


class LayoutRegistry(Mapping[str, type[Layout]]):
    """Layout classes by ``kind``: the shipped ones, then the ``crowdbench.layouts`` entry points.

    The entry points are loaded the first time a kind is asked for that is not shipped (or the
    whole mapping is listed), so that reading a suite of shipped layouts imports no plugin.
    """

    def __init__(self, shipped: tuple[type[Layout], ...]) -> None:
        self._kinds: dict[str, type[Layout]] = {cls.kind: cls for cls in shipped}
        self._plugins_loaded = False

    def _load_plugins(self) -> None:
        if self._plugins_loaded:
            return
        self._plugins_loaded = True
        for ep in importlib.metadata.entry_points(group=LAYOUT_ENTRY_POINTS):
            if ep.name in self._kinds:
                continue  # a shipped layout keeps its name
            try:
                cls = ep.load()
            except Exception as exc:  # noqa: BLE001 - a broken plugin must not hide the others
                raise ConfigError(
                    f"layout {ep.name!r}: cannot load {ep.value!r}: {type(exc).__name__}: "
                    f"{str(exc)[:200]}"
                ) from None
            if not (isinstance(cls, type) and issubclass(cls, Layout)):
                raise ConfigError(f"layout {ep.name!r}: {ep.value!r} is not a Layout subclass")
            if cls.kind != ep.name:
                raise ConfigError(
                    f"layout {ep.name!r}: {ep.value!r} has kind {cls.kind!r}; they must match"
                )
            self._kinds[ep.name] = cls

    def __getitem__(self, kind: str) -> type[Layout]:
        if kind not in self._kinds:
            self._load_plugins()
        return self._kinds[kind]

    def __contains__(self, kind: object) -> bool:
        if not isinstance(kind, str):
            return False
        if kind not in self._kinds:
            self._load_plugins()
        return kind in self._kinds

    def __iter__(self) -> Iterator[str]:
        self._load_plugins()
        return iter(self._kinds)

    def __len__(self) -> int:
        self._load_plugins()
        return len(self._kinds)


LAYOUTS = LayoutRegistry(SHIPPED_LAYOUTS)
Layout.variants = LAYOUTS
