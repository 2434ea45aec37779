"""The physical world: one pymunk ``Space`` with a disc body per agent and static walls.

The space is the single source of truth for positions and contacts. Agents are known by
integer index (the scenario's order: robots first, then humans); names are the env's business.

Control: every agent has a desired velocity, held for the control step ``dt``. The step is
split into ``substeps`` pymunk steps; before each one the world writes, in one bulk call
(``pymunk.batch``), what brings every body to its desired velocity, and pymunk's contact
solver then changes that velocity where discs touch each other or a wall. So:

* humans and robots are physical bodies (mass ``human_mass`` / ``robot_mass``, no friction,
  no restitution): two humans that the planners drive into each other push each other apart
  instead of overlapping, and nobody walks through a wall;
* chipmunk integrates positions *before* it solves contacts, so a velocity written before a
  step would be used raw, contacts ignored. So before every substep the world writes a force
  ``m (v_des - v) / h``, which brings the body to ``v_des`` inside the step *before* the
  contact solver corrects it, and the next position update respects every contact. A body
  that touched nothing in the last substep (its velocity is the one it was told) has its
  new desired velocity written directly before the first substep too: it is reached at once,
  as SPEC section 1 says. A contact that starts within that first substep is resolved one
  substep late (an overlap of at most the relative speed times ``dt / substeps``);
* a body moves at most ``v * dt / substeps`` between two solver passes (5 cm at 1 m/s with
  the defaults), far less than the disc radius plus half the wall thickness, so the contact
  normal never flips and nothing tunnels through a wall;
* velocity control is an unbounded force: a crowd several rows deep that all push toward a
  wall squeezes its front row into it by a few centimetres (measured, 5 substeps: 5 cm at
  1 m/s, 10 cm at 2 m/s; 10 substeps halve it), never by more than a fraction of a radius.

:meth:`World.step` returns the positions after every substep, from which
:func:`swept_distances` computes distances over the whole step (closest approach of linear
motion within each substep), not only at its end: a fast head-on pass that a step-end check
would miss is still a collision.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pymunk
import pymunk.batch as pb
from pymunk.batch import BodyFields

from crowdbench.scenario import WorldSpec

_NO_COLLISION = pymunk.ShapeFilter(categories=0, mask=0)
_COLLIDE = pymunk.ShapeFilter()
COLLISION_SLOP = 1e-3  # m: the overlap pymunk tolerates before pushing bodies apart


class World:
    """A pymunk space of ``n_agents`` discs and static wall segments, stepped in bulk."""

    def __init__(self, spec: WorldSpec, n_agents: int, is_robot: np.ndarray) -> None:
        """Create the bodies once; :meth:`reset` places them for each episode.

        Args:
            spec: stepping and body parameters.
            n_agents: number of discs.
            is_robot: ``(n_agents,)`` which discs are robots (their mass is ``robot_mass``).
        """
        self.spec = spec
        self.n_agents = n_agents
        self.substep = spec.dt / spec.substeps
        self.masses = np.where(is_robot, spec.robot_mass, spec.human_mass).astype(float)
        self.segments = np.zeros((0, 4))
        self._build_space(np.zeros((n_agents, 2)), np.full(n_agents, 0.3), self.segments)
        self._write_buf = pb.Buffer()
        self._read_buf = pb.Buffer()
        layout = pb.get_body_layout(BodyFields.POSITION | BodyFields.VELOCITY)
        p0, v0 = layout[BodyFields.POSITION][0], layout[BodyFields.VELOCITY][0]
        self._pos_cols = np.array([p0, p0 + 1])
        self._vel_cols = np.array([v0, v0 + 1])
        self._map_native_order()
        self.active = np.ones(n_agents, dtype=bool)
        self.positions = np.zeros((n_agents, 2))
        self.velocities = np.zeros((n_agents, 2))
        self._last_desired = np.zeros((n_agents, 2))

    def _build_space(self, positions: np.ndarray, radii: np.ndarray, segments: np.ndarray) -> None:
        """A fresh space: nothing (cached contacts, warm-start impulses) survives an episode."""
        self.space = pymunk.Space()
        self.space.collision_slop = COLLISION_SLOP
        self.space.iterations = 20
        self.bodies: list[pymunk.Body] = []
        self.shapes: list[pymunk.Circle] = []
        for i in range(self.n_agents):
            body = pymunk.Body(float(self.masses[i]), float("inf"))
            body.position = (float(positions[i, 0]), float(positions[i, 1]))
            shape = pymunk.Circle(body, float(radii[i]))
            shape.friction = 0.0
            shape.elasticity = 0.0
            self.space.add(body, shape)
            self.bodies.append(body)
            self.shapes.append(shape)
        half = self.spec.wall_thickness / 2
        for x1, y1, x2, y2 in segments:
            seg = pymunk.Segment(self.space.static_body, (x1, y1), (x2, y2), half)
            seg.friction = 0.0
            seg.elasticity = 0.0
            self.space.add(seg)
        self.segments = np.array(segments, dtype=float).reshape(-1, 4)

    def reset(self, positions: np.ndarray, radii: np.ndarray, segments: np.ndarray) -> None:
        """Place every disc at rest and set the walls for a new episode (m).

        The pymunk space is built anew, so an episode is a function of its initial state only,
        whatever episodes the world played before.
        """
        self._build_space(positions, radii, segments)
        self._map_native_order()
        self.active[:] = True
        self.positions = np.array(positions, dtype=float)
        self.velocities = np.zeros((self.n_agents, 2))
        self._last_desired = np.zeros((self.n_agents, 2))

    def _map_native_order(self) -> None:
        """Map pymunk.batch's body order (which includes the static body) onto agent indices."""
        self._read_buf.clear()
        pb.get_space_bodies(self.space, BodyFields.BODY_ID, self._read_buf)
        native_ids = np.frombuffer(self._read_buf.int_buf(), dtype=np.uintp)
        index_of = {b.id: i for i, b in enumerate(self.bodies)}
        self._slot = np.full(self.n_agents, -1, dtype=np.int64)  # agent -> native slot
        for slot, body_id in enumerate(native_ids.tolist()):
            if body_id in index_of:
                self._slot[index_of[body_id]] = slot
        assert (self._slot >= 0).all(), "a body is missing from the pymunk space"
        self._native_buf = np.zeros((len(native_ids), 2))

    def deactivate(self, index: int) -> None:
        """Take agent ``index`` out of the world: it stops and nothing collides with it."""
        self.active[index] = False
        self.shapes[index].filter = _NO_COLLISION

    def step(self, desired: np.ndarray) -> np.ndarray:
        """Advance one control step holding ``desired`` velocities ``(A, 2)`` (m/s).

        Inactive agents are held still. Returns the positions before and after every substep,
        ``(substeps + 1, A, 2)``; :attr:`positions` and :attr:`velocities` are updated.
        """
        vel = np.where(self.active[:, None], desired, 0.0)
        n = self.spec.substeps
        traj = np.empty((n + 1, self.n_agents, 2))
        traj[0] = self.positions
        current = self.velocities
        # a body whose last velocity is what it was told to do touches nothing: it takes its new
        # velocity at once; one that contacts held back keeps its solved velocity for now
        free = np.all(np.abs(current - self._last_desired) <= 1e-9, axis=1)
        self._write(BodyFields.VELOCITY, np.where(free[:, None], vel, current))
        for s in range(n):
            # F = m (v_des - v) / h: velocity integration reaches v_des before the solver runs
            start = np.where(free[:, None], vel, current) if s == 0 else current
            self._write(BodyFields.FORCE, self.masses[:, None] * (vel - start) / self.substep)
            self.space.step(self.substep)
            traj[s + 1], current = self._read_state()
        self.positions = traj[-1].copy()
        self.velocities = current
        self._last_desired = vel
        return traj

    def _write(self, field: BodyFields, values: np.ndarray) -> None:
        self._native_buf[self._slot] = values
        self._write_buf.set_float_buf(self._native_buf.ravel())
        pb.set_space_bodies(self.space, field, self._write_buf)

    def _read_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities ``(A, 2)`` in one bulk read."""
        self._read_buf.clear()
        pb.get_space_bodies(self.space, BodyFields.POSITION | BodyFields.VELOCITY, self._read_buf)
        data = np.frombuffer(self._read_buf.float_buf(), dtype=np.float64).reshape(-1, 4)
        rows = data[self._slot]
        return rows[:, self._pos_cols], rows[:, self._vel_cols]


def swept_distances(
    traj: np.ndarray,
    radii: np.ndarray,
    robots: np.ndarray,
    is_robot: np.ndarray,
    active: np.ndarray,
    segments: np.ndarray,
    wall_half_thickness: float,
    goals: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Distances of each robot over a whole step, from the substep positions ``traj``.

    Within a substep motion is linear, so the closest approach of two discs is exact there.

    Returns, for each robot in ``robots`` (``(R,)`` arrays, m):
        * the smallest surface distance to any active human during the step (+inf if none),
        * the smallest surface distance to a wall (+inf if none),
        * the smallest surface distance to another active robot (+inf if none),
        * the smallest distance from its centre to its goal during the step.
    """
    return _swept(
        np.ascontiguousarray(traj, dtype=np.float64),
        np.ascontiguousarray(radii, dtype=np.float64),
        np.ascontiguousarray(robots, dtype=np.int64),
        np.ascontiguousarray(is_robot, dtype=np.bool_),
        np.ascontiguousarray(active, dtype=np.bool_),
        np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4),
        float(wall_half_thickness),
        np.ascontiguousarray(goals, dtype=np.float64),
    )


@nb.njit(cache=True)
def _point_segment(px, py, ax, ay, bx, by):  # pragma: no cover - compiled
    ex = bx - ax
    ey = by - ay
    len_sq = ex * ex + ey * ey
    t = 0.0
    if len_sq > 0.0:
        t = ((px - ax) * ex + (py - ay) * ey) / len_sq
        t = min(max(t, 0.0), 1.0)
    dx = px - (ax + t * ex)
    dy = py - (ay + t * ey)
    return np.sqrt(dx * dx + dy * dy)


@nb.njit(cache=True)
def _segment_segment(p0x, p0y, p1x, p1y, ax, ay, bx, by):  # pragma: no cover - compiled
    # proper crossing: the two segments intersect, distance 0
    d1 = (bx - ax) * (p0y - ay) - (by - ay) * (p0x - ax)
    d2 = (bx - ax) * (p1y - ay) - (by - ay) * (p1x - ax)
    d3 = (p1x - p0x) * (ay - p0y) - (p1y - p0y) * (ax - p0x)
    d4 = (p1x - p0x) * (by - p0y) - (p1y - p0y) * (bx - p0x)
    if d1 * d2 < 0.0 and d3 * d4 < 0.0:
        return 0.0
    return min(
        min(_point_segment(p0x, p0y, ax, ay, bx, by), _point_segment(p1x, p1y, ax, ay, bx, by)),
        min(_point_segment(ax, ay, p0x, p0y, p1x, p1y), _point_segment(bx, by, p0x, p0y, p1x, p1y)),
    )


@nb.njit(cache=True)
def _swept(traj, radii, robots, is_robot, active, segs, half, goals):  # pragma: no cover
    n_sub = traj.shape[0] - 1
    n_agents = traj.shape[1]
    n_r = robots.shape[0]
    d_human = np.full(n_r, np.inf)
    d_wall = np.full(n_r, np.inf)
    d_robot = np.full(n_r, np.inf)
    d_goal = np.full(n_r, np.inf)
    for r in range(n_r):
        i = robots[r]
        for j in range(n_agents):
            if j == i or not active[j]:
                continue
            best = np.inf
            for s in range(n_sub):
                # relative motion is linear within a substep: closest approach in closed form
                ax = traj[s, j, 0] - traj[s, i, 0]
                ay = traj[s, j, 1] - traj[s, i, 1]
                wx = traj[s + 1, j, 0] - traj[s + 1, i, 0] - ax
                wy = traj[s + 1, j, 1] - traj[s + 1, i, 1] - ay
                ww = wx * wx + wy * wy
                t = 0.0
                if ww > 0.0:
                    t = min(max(-(ax * wx + ay * wy) / ww, 0.0), 1.0)
                cx = ax + t * wx
                cy = ay + t * wy
                best = min(best, np.sqrt(cx * cx + cy * cy))
            surface = best - radii[i] - radii[j]
            if is_robot[j]:
                d_robot[r] = min(d_robot[r], surface)
            else:
                d_human[r] = min(d_human[r], surface)
        for k in range(segs.shape[0]):
            for s in range(n_sub):
                d = _segment_segment(
                    traj[s, i, 0], traj[s, i, 1], traj[s + 1, i, 0], traj[s + 1, i, 1],
                    segs[k, 0], segs[k, 1], segs[k, 2], segs[k, 3],
                )
                d_wall[r] = min(d_wall[r], d - radii[i] - half)
        gx = goals[i, 0]
        gy = goals[i, 1]
        for s in range(n_sub):
            d = _point_segment(
                gx, gy, traj[s, i, 0], traj[s, i, 1], traj[s + 1, i, 0], traj[s + 1, i, 1]
            )
            d_goal[r] = min(d_goal[r], d)
    return d_human, d_wall, d_robot, d_goal
