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
  as docs/definitions.md §1 says. A contact that starts within that first substep is resolved one
  substep late (an overlap of at most the relative speed times ``dt / substeps``);
* a body moves at most ``v * dt / substeps`` between two solver passes (5 cm at 1 m/s with
  the defaults), far less than the disc radius plus half the wall thickness, so the contact
  normal never flips and nothing tunnels through a wall;
* velocity control is an unbounded force: a crowd several rows deep that all push toward a
  wall squeezes its front row into it by a few centimetres (measured, 5 substeps: 5 cm at
  1 m/s, 10 cm at 2 m/s; 10 substeps halve it), never by more than a fraction of a radius.

:meth:`World.step` returns the positions after every substep, from which
:func:`crowdbench.swept.swept_distances` computes distances over the whole step (closest
approach of linear motion within each substep), not only at its end: a fast head-on pass that
a step-end check would miss is still a collision.

A batch of worlds keeps its bodies' state in one :class:`BodyArrays`, ``(B, A, ...)`` arrays
that :func:`step_bodies` steps in one compiled call (pymunk's C side is in
:mod:`crowdbench.native`); a :class:`World` is world ``i`` of such arrays, its own batch of one
unless it is given a row of a larger one.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pymunk
import pymunk.batch as pb
from pymunk._chipmunk import ffi, lib
from pymunk.batch import BodyFields

from crowdbench.native import COLLISION_SLOP as COLLISION_SLOP
from crowdbench.native import NATIVE_COLUMNS, BulkBodies, NativeSpace, each_body, step_spaces
from crowdbench.native import transfers as native_transfers
from crowdbench.scenario import WorldSpec

_NO_COLLISION = pymunk.ShapeFilter(categories=0, mask=0)


@dataclasses.dataclass
class BodyArrays:
    """The bodies' state of ``B`` worlds of ``A`` discs each, as the compiled step takes it.

    Attributes:
        positions, velocities: ``(B, A, 2)`` (m, m/s), as the pymunk spaces hold them.
        held: ``(B, A, 2)`` the velocities told in the last step (m/s).
        active: ``(B, A)`` which agents are in their world.
        masses: ``(B, A)`` (kg).
        slot: ``(B, A)`` each agent's place in its space's native body order.
        native: ``(B, NATIVE_COLUMNS)`` each world's C objects (see :func:`step_spaces`).
        segments: ``(B, S, 4)`` walls (m); world ``b`` has ``n_segments[b]`` of them, the rest
            of its rows are padding.
        n_segments: ``(B,)``.
    """

    positions: np.ndarray
    velocities: np.ndarray
    held: np.ndarray
    active: np.ndarray
    masses: np.ndarray
    slot: np.ndarray
    native: np.ndarray
    segments: np.ndarray
    n_segments: np.ndarray

    @classmethod
    def zeros(cls, n_worlds: int, n_agents: int) -> BodyArrays:
        """Room for ``n_worlds`` worlds of ``n_agents`` discs, no walls yet."""
        b, a = n_worlds, n_agents
        return cls(
            positions=np.zeros((b, a, 2)),
            velocities=np.zeros((b, a, 2)),
            held=np.zeros((b, a, 2)),
            active=np.ones((b, a), dtype=bool),
            masses=np.zeros((b, a)),
            slot=np.zeros((b, a), dtype=np.int64),
            native=np.zeros((b, NATIVE_COLUMNS), dtype=np.uint64),
            segments=np.zeros((b, 0, 4)),
            n_segments=np.zeros(b, dtype=np.int64),
        )

    def select(self, worlds: slice) -> BodyArrays:
        """The rows of ``worlds``, as views: what is written there is written here."""
        return BodyArrays(*(getattr(self, f.name)[worlds] for f in dataclasses.fields(self)))

    def set_segments(self, i: int, segments: np.ndarray) -> None:
        """Give world ``i`` the walls ``segments`` ``(S, 4)`` (m), widening the padding to fit."""
        n = segments.shape[0]
        if n > self.segments.shape[1]:
            wider = np.zeros((self.segments.shape[0], n, 4))
            wider[:, : self.segments.shape[1]] = self.segments
            self.segments = wider
        self.segments[i, :n] = segments
        self.segments[i, n:] = 0.0
        self.n_segments[i] = n


class World:
    """A pymunk space of ``n_agents`` discs and static wall segments, stepped in bulk.

    Its state lives in row :attr:`index` of a :class:`BodyArrays` (its own, by default):
    :attr:`positions`, :attr:`velocities`, :attr:`active` and :attr:`segments` are views of it.
    """

    def __init__(
        self,
        spec: WorldSpec,
        n_agents: int,
        is_robot: np.ndarray,
        arrays: BodyArrays | None = None,
        index: int = 0,
    ) -> None:
        """Create the bodies once; :meth:`reset` places them for each episode.

        Args:
            spec: stepping and body parameters.
            n_agents: number of discs.
            is_robot: ``(n_agents,)`` which discs are robots (their mass is ``robot_mass``).
            arrays: the batch's arrays this world is row ``index`` of (default: its own).
            index: its row.
        """
        self.spec = spec
        self.n_agents = n_agents
        self.substep = spec.dt / spec.substeps
        self.arrays = BodyArrays.zeros(1, n_agents) if arrays is None else arrays
        self.index = index
        self.masses = np.where(is_robot, spec.robot_mass, spec.human_mass).astype(float)
        self.arrays.masses[index] = self.masses
        self._native: NativeSpace | None = None
        self._transfers: dict[int, tuple[BulkBodies, BulkBodies, BulkBodies]] = {}
        self._id_buf = pb.Buffer()
        self.reset(np.zeros((n_agents, 2)), np.full(n_agents, 0.3), np.zeros((0, 4)))

    def __reduce__(self) -> Any:
        """A world holds C objects of pymunk's: it can be neither pickled nor copied."""
        raise TypeError(
            "a World cannot be pickled or copied (it holds pymunk's C objects): build another "
            "from the same scenario and reset it to the same episode"
        )

    @property
    def positions(self) -> np.ndarray:
        """Disc centres ``(A, 2)`` (m), as the pymunk space holds them."""
        return self.arrays.positions[self.index]

    @property
    def velocities(self) -> np.ndarray:
        """Disc velocities ``(A, 2)`` (m/s), after the last step's contacts."""
        return self.arrays.velocities[self.index]

    @property
    def active(self) -> np.ndarray:
        """``(A,)`` which agents are in the world."""
        return self.arrays.active[self.index]

    @property
    def segments(self) -> np.ndarray:
        """The walls ``(S, 4)`` (m)."""
        return self.arrays.segments[self.index, : self.arrays.n_segments[self.index]]

    def move_to(self, arrays: BodyArrays, index: int) -> None:
        """Make this world row ``index`` of ``arrays`` (a batch it joins), its state copied."""
        for f in dataclasses.fields(BodyArrays):
            if f.name not in ("segments", "n_segments"):
                getattr(arrays, f.name)[index] = getattr(self.arrays, f.name)[self.index]
        arrays.set_segments(index, self.segments)
        self.arrays, self.index = arrays, index

    def _build_space(self, positions: np.ndarray, radii: np.ndarray, segments: np.ndarray) -> None:
        """A fresh space: nothing (cached contacts, warm-start impulses) survives an episode.

        Each episode gets new bodies and shapes in a new space (a body keeps the bias velocity
        of its last contact, which pymunk cannot clear), made straight through pymunk's C
        library (:class:`crowdbench.native.NativeSpace`): pymunk's Python wrappers cost most
        of a reset and the world needs none of what they add.
        """
        if self._native is not None:
            self._native.free()
        half = self.spec.wall_thickness / 2
        self._native = NativeSpace(self.masses, positions, radii, segments, half)
        self._cp_space = self._native.space

    def reset(self, positions: np.ndarray, radii: np.ndarray, segments: np.ndarray) -> None:
        """Place every disc at rest and set the walls for a new episode (m).

        The pymunk space is built anew, so an episode is a function of its initial state only,
        whatever episodes the world played before.
        """
        positions = np.array(positions, dtype=float)
        segments = np.array(segments, dtype=float).reshape(-1, 4)
        self._build_space(positions, radii, segments)
        self._map_native_order()
        a, i = self.arrays, self.index
        a.set_segments(i, segments)
        a.active[i] = True
        a.positions[i] = positions
        a.velocities[i] = 0.0
        a.held[i] = 0.0

    def _map_native_order(self) -> None:
        """Map pymunk.batch's body order (which includes the static body) onto agent indices."""
        self._id_buf.clear()
        each_body(self._cp_space, BodyFields.BODY_ID, self._id_buf)
        # a body's id is its user data: agent index + 1 (0 for the walls' static body)
        native_ids = np.frombuffer(self._id_buf.int_buf(), dtype=np.uintp).astype(np.int64)
        slot = np.full(self.n_agents, -1, dtype=np.int64)  # agent -> native slot
        for k, body_id in enumerate(native_ids.tolist()):
            if 0 < body_id <= self.n_agents:
                slot[body_id - 1] = k
        assert (slot >= 0).all(), "a body is missing from the pymunk space"
        # the records the world writes and reads, in native order: velocity and force before
        # the first substep, force before the others, positions and velocities after each
        # (made once per body count and moved to each new space: every record that a step
        # reads is written in that step, or is the walls' static body's, which stays zero)
        n_native = len(native_ids)
        if n_native not in self._transfers:
            self._transfers[n_native] = native_transfers(self._cp_space, n_native)
        self._write_first, self._write_force, self._read = self._transfers[n_native]
        for transfer in self._transfers[n_native]:
            transfer.space = self._cp_space
        # what the compiled step needs of this world's C objects (see step_spaces)
        self.arrays.slot[self.index] = slot
        self.arrays.native[self.index] = np.array(
            [int(ffi.cast("uintptr_t", self._cp_space)), n_native]
            + [x for t in self._transfers[n_native] for x in t.addresses],
            dtype=np.uint64,
        )

    def deactivate(self, index: int) -> None:
        """Take agent ``index`` out of the world: it stops and nothing collides with it."""
        self.active[index] = False
        assert self._native is not None
        lib.cpShapeSetFilter(self._native.shapes[index], _NO_COLLISION)

    def place(self, index: int, position: np.ndarray) -> None:
        """Move agent ``index`` to ``position`` (m) at rest: a new human in the crowd.

        The body keeps its shape and its place in the space (so the contact order of the
        others does not change); only its position and velocity are set.
        """
        assert self._native is not None
        body = self._native.discs[index]
        x, y = float(position[0]), float(position[1])
        lib.cpBodySetPosition(body, (x, y))
        lib.cpBodySetVelocity(body, (0.0, 0.0))
        a, i = self.arrays, self.index
        a.positions[i, index] = (x, y)
        a.velocities[i, index] = 0.0
        a.held[i, index] = 0.0

    def step(self, desired: np.ndarray) -> np.ndarray:
        """Advance one control step holding ``desired`` velocities ``(A, 2)`` (m/s).

        Inactive agents are held still. Returns the positions before and after every substep,
        ``(substeps + 1, A, 2)``; :attr:`positions` and :attr:`velocities` are updated.
        """
        desired = np.asarray(desired, dtype=float)
        if desired.shape != (self.n_agents, 2):
            raise ValueError(
                f"desired velocities must be ({self.n_agents}, 2), got {desired.shape}"
            )
        rows = self.arrays.select(slice(self.index, self.index + 1))
        return step_bodies(rows, desired[None], self.substep, self.spec.substeps)[0]


def step_bodies(
    arrays: BodyArrays, desired: np.ndarray, substep: float, substeps: int
) -> np.ndarray:
    """One control step of every world of ``arrays``, in one compiled call.

    ``desired`` is ``(B, A, 2)`` float64 (m/s), held by the active agents for ``substeps``
    pymunk steps of ``substep`` seconds; ``arrays`` is updated in place. Returns the
    trajectories ``(B, substeps + 1, A, 2)`` (m). Each world is stepped in its own space, one
    after the other, exactly as it would be alone.
    """
    traj = np.empty((desired.shape[0], substeps + 1, desired.shape[1], 2))
    failed = step_spaces(
        substep,
        arrays.native,
        arrays.slot,
        desired,
        arrays.active,
        arrays.positions,
        arrays.velocities,
        arrays.held,
        arrays.masses,
        traj,
    )
    if failed >= 0:
        raise RuntimeError(f"pymunk returned an unexpected number of body records (world {failed})")
    return traj
