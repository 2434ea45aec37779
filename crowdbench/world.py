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
:func:`swept_distances` computes distances over the whole step (closest approach of linear
motion within each substep), not only at its end: a fast head-on pass that a step-end check
would miss is still a collision.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import Any

import numba as nb
import numpy as np
import pymunk
import pymunk.batch as pb
from numba.core import types
from numba.extending import intrinsic
from pymunk._chipmunk import ffi, lib
from pymunk.batch import BodyFields

from crowdbench.scenario import WorldSpec

_NO_COLLISION = pymunk.ShapeFilter(categories=0, mask=0)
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
        self._native: _Native | None = None
        self._transfers: dict[int, tuple[_BulkBodies, _BulkBodies, _BulkBodies]] = {}
        self._build_space(np.zeros((n_agents, 2)), np.full(n_agents, 0.3), self.segments)
        self._id_buf = pb.Buffer()
        read = pb.get_body_layout(_READ)
        self._read_cols = np.array([read[BodyFields.POSITION][0], read[BodyFields.VELOCITY][0]])
        first = pb.get_body_layout(_FIRST_WRITE)
        self._first_cols = np.array([first[BodyFields.VELOCITY][0], first[BodyFields.FORCE][0]])
        self._force_col = pb.get_body_layout(BodyFields.FORCE)[BodyFields.FORCE][0]
        self._map_native_order()
        self.active = np.ones(n_agents, dtype=bool)
        self.positions = np.zeros((n_agents, 2))
        self.velocities = np.zeros((n_agents, 2))
        self._last_desired = np.zeros((n_agents, 2))

    def __reduce__(self) -> Any:
        """A world holds C objects of pymunk's: it can be neither pickled nor copied."""
        raise TypeError(
            "a World cannot be pickled or copied (it holds pymunk's C objects): build another "
            "from the same scenario and reset it to the same episode"
        )

    def _build_space(self, positions: np.ndarray, radii: np.ndarray, segments: np.ndarray) -> None:
        """A fresh space: nothing (cached contacts, warm-start impulses) survives an episode.

        Each episode gets new bodies and shapes in a new space (a body keeps the bias velocity
        of its last contact, which pymunk cannot clear), made straight through pymunk's C
        library (:class:`_Native`): pymunk's Python wrappers cost most of a reset and the world
        needs none of what they add.
        """
        if self._native is not None:
            self._native.free()
        half = self.spec.wall_thickness / 2
        self._native = _Native(self.masses, positions, radii, segments, half)
        self._cp_space = self._native.space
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
        self._id_buf.clear()
        _each_body(self._cp_space, BodyFields.BODY_ID, self._id_buf)
        # a body's id is its user data: agent index + 1 (0 for the walls' static body)
        native_ids = np.frombuffer(self._id_buf.int_buf(), dtype=np.uintp).astype(np.int64)
        self._slot = np.full(self.n_agents, -1, dtype=np.int64)  # agent -> native slot
        for slot, body_id in enumerate(native_ids.tolist()):
            if 0 < body_id <= self.n_agents:
                self._slot[body_id - 1] = slot
        assert (self._slot >= 0).all(), "a body is missing from the pymunk space"
        # the records the world writes and reads, in native order: velocity and force before
        # the first substep, force before the others, positions and velocities after each
        # (made once per body count and moved to each new space: every record that a step
        # reads is written in that step, or is the walls' static body's, which stays zero)
        n_native = len(native_ids)
        if n_native not in self._transfers:
            self._transfers[n_native] = (
                _BulkBodies(self._cp_space, _FIRST_WRITE, n_native, write=True),
                _BulkBodies(self._cp_space, BodyFields.FORCE, n_native, write=True),
                _BulkBodies(self._cp_space, _READ, n_native, write=False),
            )
        self._write_first, self._write_force, self._read = self._transfers[n_native]
        for transfer in self._transfers[n_native]:
            transfer.space = self._cp_space
        # what the compiled step needs of this world's C objects (see _step_worlds_kernel)
        self._native_table = np.array(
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
        self.positions[index] = (x, y)
        self.velocities[index] = 0.0
        self._last_desired[index] = 0.0

    def step(self, desired: np.ndarray) -> np.ndarray:
        """Advance one control step holding ``desired`` velocities ``(A, 2)`` (m/s).

        Inactive agents are held still. Returns the positions before and after every substep,
        ``(substeps + 1, A, 2)``; :attr:`positions` and :attr:`velocities` are updated.
        """
        return step_worlds([self], np.asarray(desired, dtype=float)[None])[0]


def step_worlds(worlds: Sequence[World], desired: np.ndarray) -> np.ndarray:
    """:meth:`World.step` for every world of a batch, in one compiled call.

    ``desired`` is ``(B, A, 2)`` (m/s); returns the trajectories ``(B, substeps + 1, A, 2)``.
    World ``b`` ends exactly where ``worlds[b].step(desired[b])`` takes it: the kernel steps
    the worlds one after the other, each in its own pymunk space. The worlds must share a
    body count and stepping spec (a ``ValueError`` says when they do not).
    """
    ref = worlds[0]
    n_b, n_a, n = len(worlds), ref.n_agents, ref.spec.substeps
    desired = np.asarray(desired, dtype=float)
    if desired.shape != (n_b, n_a, 2):
        raise ValueError(f"desired velocities must be ({n_b}, {n_a}, 2), got {desired.shape}")
    if any(w.n_agents != n_a or w.spec.substeps != n or w.substep != ref.substep for w in worlds):
        raise ValueError("the worlds of a batch must share their body count and substeps")
    traj = np.empty((n_b, n + 1, n_a, 2))
    vel = np.empty((n_b, n_a, 2))
    current = np.empty((n_b, n_a, 2))
    failed = _step_worlds_kernel(
        _CP_SPACE_STEP,
        _CP_SPACE_EACH_BODY,
        _SET_ADDRESS,
        _GET_ADDRESS,
        ref.substep,
        stack_batch([w._native_table for w in worlds]),
        stack_batch([w._slot for w in worlds]),
        ref._first_cols,
        ref._read_cols,
        ref._force_col,
        _STRIDES[_FIRST_WRITE],
        _STRIDES[BodyFields.FORCE],
        _STRIDES[_READ],
        desired,
        stack_batch([w.active for w in worlds]),
        stack_batch([w.positions for w in worlds]),
        stack_batch([w.velocities for w in worlds]),
        stack_batch([w._last_desired for w in worlds]),
        stack_batch([w.masses for w in worlds]),
        traj,
        vel,
        current,
    )
    if failed >= 0:
        raise RuntimeError(f"pymunk returned an unexpected number of body records (world {failed})")
    for b, w in enumerate(worlds):
        w.positions = traj[b, -1].copy()
        w.velocities = current[b]
        w._last_desired = vel[b]
    return traj


def stack_batch(arrays: Sequence[np.ndarray]) -> np.ndarray:
    """``np.stack(arrays)`` of equal-shaped arrays (a batch's); a view for a batch of one.

    Made by ``np.concatenate``, a third of ``np.stack``'s cost for a batch of 64 small
    arrays (``np.stack`` checks and expands every one); the reshape still fails when the
    sizes do not add up.
    """
    if len(arrays) == 1:
        return arrays[0][None]
    return np.concatenate(arrays).reshape(len(arrays), *arrays[0].shape)


_READ = BodyFields.POSITION | BodyFields.VELOCITY
_STRIDES: dict[BodyFields, int] = {}  # floats per body record of each field set
_FIRST_WRITE = BodyFields.VELOCITY | BodyFields.FORCE
_GET = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
_SET = ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched")
_GET_ADDRESS = int(ffi.cast("uintptr_t", _GET))
_SET_ADDRESS = int(ffi.cast("uintptr_t", _SET))


def _c_function(name: str, restype: Any, *argtypes: Any) -> Any:
    """The C function ``name`` of pymunk as a ctypes function, which compiled code can call.

    Pointers go as ``uint64`` (same calling convention on the 64-bit platforms pymunk
    ships); the function travels as an argument of the compiled kernel, never as a global,
    so numba's on-disk cache holds no address of this process.
    """
    address = int(ffi.cast("uintptr_t", ffi.addressof(lib, name)))
    return ctypes.CFUNCTYPE(restype, *argtypes)(address)


_CP_SPACE_STEP = _c_function("cpSpaceStep", None, ctypes.c_uint64, ctypes.c_double)
_CP_SPACE_EACH_BODY = _c_function(
    "cpSpaceEachBody", None, ctypes.c_uint64, ctypes.c_uint64, ctypes.c_uint64
)


class _BulkBodies:
    """One prepared ``pymunk.batch`` transfer of ``fields`` of every body of a space.

    ``pymunk.batch.set_space_bodies`` / ``get_space_bodies`` build their cffi arguments on
    every call, and a read hands back a fresh buffer to wrap; the world makes a dozen such
    transfers per step, so it prepares each once, for a C ``cpSpace *`` (:class:`_Native`):
    the same C iteration (``cpSpaceEachBody`` with pymunk's batched iterators, as pymunk
    7.4's ``batch.py`` calls it) over :attr:`records`, a ``(bodies, stride)`` float64 array
    in native body order that is the buffer's own storage. It has room to spare, so a read
    never makes pymunk reallocate it (``tests/test_world.py`` checks both directions against
    ``pymunk.batch``).
    """

    def __init__(self, space: ffi.CData, fields: BodyFields, n_bodies: int, write: bool) -> None:
        if fields not in _STRIDES:
            _STRIDES[fields] = pb.get_body_layout(fields).float_stride
        stride = _STRIDES[fields]
        self._size = n_bodies * stride
        # pymunk grows an array when a push comes within 2 slots of its end: never, here
        self._storage = np.zeros(self._size + 4)
        self.records = self._storage[: self._size].reshape(n_bodies, stride)
        self._buffer = pb.Buffer()
        self._buffer.set_float_buf(self._storage)
        self._array = self._buffer._float_arr
        self._data = ffi.new("pmBatchedData *")
        self._data.fields = fields.value
        self._data.floatArray = self._array
        self._data.intArray = self._buffer._int_arr
        # for compiled callers (:func:`_step_worlds_kernel`): the addresses of the transfer's
        # C argument, of its record count (``pmFloatArray.num``, an int at offset 0) and of
        # :attr:`records`
        self.addresses = (
            int(ffi.cast("uintptr_t", self._data)),
            int(ffi.cast("uintptr_t", self._array)),
            self._storage.ctypes.data,
        )
        self.space = space
        self._iterator = _SET if write else _GET
        self._write = write

    def __call__(self) -> None:
        """Write :attr:`records` into the bodies, or read the bodies into it."""
        self._array.num = 0  # a write pops records from the first, a read pushes from there
        lib.cpSpaceEachBody(self.space, self._iterator, self._data)
        if not self._write and self._array.num != self._size:
            raise RuntimeError("pymunk returned an unexpected number of body records")


def _each_body(space: ffi.CData, fields: BodyFields, buffer: pb.Buffer) -> None:
    """``pymunk.batch.get_space_bodies`` for a C ``cpSpace *``: every body's ``fields``."""
    data = ffi.new("pmBatchedData *")
    data.fields = fields.value
    data.floatArray = buffer._float_arr
    data.intArray = buffer._int_arr
    lib.cpSpaceEachBody(space, _GET, data)


class _Native:
    """A chipmunk space with one disc body per agent and the walls, owned through pymunk's C API.

    Made as pymunk's ``Space``, ``Body``, ``Circle`` and ``Segment`` make them (``cpSpaceNew``,
    ``cpBodyNew``, ``cpCircleShapeNew``, ...), added in the order the world always used: the
    walls' static body (when there are walls), the discs' bodies in agent order, the discs,
    the walls. Shape ids are handed out per space in that order, and they fix the order in
    which chipmunk solves contacts, so a world plays exactly as it did with pymunk's wrappers
    (``tests/test_world.py`` checks trajectories against a space built by them). A body's
    user data is its agent index + 1, the id :meth:`World._map_native_order` reads back.
    Shapes keep chipmunk's defaults of zero friction and zero elasticity.
    """

    def __init__(
        self,
        masses: np.ndarray,
        positions: np.ndarray,
        radii: np.ndarray,
        segments: np.ndarray,
        half_thickness: float,
    ) -> None:
        space = lib.cpSpaceNew()
        self.space: ffi.CData | None = space
        lib.cpSpaceSetCollisionSlop(space, COLLISION_SLOP)
        lib.cpSpaceSetIterations(space, 20)
        self.bodies: list[ffi.CData] = []
        self.shapes: list[ffi.CData] = []  # the discs, in agent order
        self.walls: list[ffi.CData] = []
        if len(segments):
            self.bodies.append(lib.cpBodyNewStatic())  # freed with the others
            lib.cpSpaceAddBody(space, self.bodies[-1])
        discs = []
        for i, (m, (x, y)) in enumerate(zip(masses.tolist(), positions.tolist(), strict=True)):
            body = lib.cpBodyNew(m, float("inf"))
            lib.cpBodySetPosition(body, (x, y))
            lib.cpBodySetUserData(body, ffi.cast("void *", i + 1))
            lib.cpSpaceAddBody(space, body)
            discs.append(body)
        self.bodies.extend(discs)
        self.discs = discs  # the discs' bodies, in agent order
        for body, r in zip(discs, radii.tolist(), strict=True):
            self.shapes.append(lib.cpCircleShapeNew(body, r, (0.0, 0.0)))
            lib.cpSpaceAddShape(space, self.shapes[-1])
        for x1, y1, x2, y2 in np.asarray(segments, dtype=float).reshape(-1, 4).tolist():
            wall = lib.cpSegmentShapeNew(self.bodies[0], (x1, y1), (x2, y2), half_thickness)
            self.walls.append(wall)
            lib.cpSpaceAddShape(space, wall)

    def free(self) -> None:
        """Free the space, then its shapes and bodies (chipmunk's space teardown reads them)."""
        if getattr(self, "space", None) is None:
            return
        lib.cpSpaceFree(self.space)
        self.space = None
        for shape in self.shapes + self.walls:
            lib.cpShapeFree(shape)
        for body in self.bodies:
            lib.cpBodyFree(body)
        self.shapes, self.walls, self.bodies, self.discs = [], [], [], []

    def __del__(self) -> None:
        self.free()


def _pointer_at(pointee: types.Type) -> Any:
    """An intrinsic: the ``pointee *`` at an integer address, for ``numba.carray``."""

    @intrinsic
    def at(typingctx, address):  # type: ignore[no-untyped-def]  # pragma: no cover - compiled
        sig = types.CPointer(pointee)(address)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

        return sig, codegen

    return at


_f64_at = _pointer_at(types.float64)
_i32_at = _pointer_at(types.int32)


@nb.njit(cache=True)
def _step_worlds_kernel(
    cp_step, each_body, set_it, get_it, h, table, slot, first_cols, read_cols, force_col,
    first_stride, force_stride, read_stride,
    desired, active, positions, velocities, last_desired, masses, traj, vel, current,
):  # fmt: skip  # pragma: no cover - compiled
    """Every world's step: the bulk transfers and pymunk's substeps, in C, world by world.

    Row ``b`` of ``table`` holds world ``b``'s ``cpSpace *``, its body count and, for each
    of its three :class:`_BulkBodies` transfers (first write, force write, read), the
    addresses of the C argument, of the record count and of the records: each
    ``cpSpaceEachBody`` call here is the one the transfer's ``__call__`` makes. Returns the
    first world whose read got an unexpected number of records (-1: none).
    """
    for b in range(table.shape[0]):
        space = table[b, 0]
        n_native = table[b, 1]
        first, first_count = table[b, 2], nb.carray(_i32_at(table[b, 3]), 1)
        first_records = nb.carray(_f64_at(table[b, 4]), (n_native, first_stride))
        force, force_count = table[b, 5], nb.carray(_i32_at(table[b, 6]), 1)
        force_records = nb.carray(_f64_at(table[b, 7]), (n_native, force_stride))
        read, read_count = table[b, 8], nb.carray(_i32_at(table[b, 9]), 1)
        read_records = nb.carray(_f64_at(table[b, 10]), (n_native, read_stride))
        _begin_step(
            desired[b], active[b], positions[b], velocities[b], last_desired[b], masses[b], h,
            slot[b], first_cols, first_records, traj[b, 0], vel[b],
        )  # fmt: skip
        first_count[0] = 0  # a write pops records from the first, a read pushes from there
        each_body(space, set_it, first)
        for s in range(1, traj.shape[1]):
            if s > 1:
                force_count[0] = 0
                each_body(space, set_it, force)
            cp_step(space, h)
            read_count[0] = 0
            each_body(space, get_it, read)
            if read_count[0] != read_records.size:
                return b
            _end_substep(
                read_records, slot[b], read_cols, vel[b], masses[b], h, s, force_col,
                force_records, traj[b], current[b],
            )  # fmt: skip
    return -1


@nb.njit(cache=True)
def _begin_step(
    desired, active, positions, current, last_desired, masses, h, slot, cols, native, traj0, vel
):  # pragma: no cover - compiled
    """Fill ``vel`` (the held velocities), ``traj0`` and the first substep's native records.

    A body whose velocity is still the one it was told (it touched nothing) takes ``vel`` at
    once; one that contacts held back keeps its solved velocity for now. Either way the force
    ``F = m (v_des - v) / h`` makes velocity integration reach ``v_des`` before the solver runs.
    """
    v_col = cols[0]
    f_col = cols[1]
    for i in range(desired.shape[0]):
        vx = desired[i, 0] if active[i] else 0.0
        vy = desired[i, 1] if active[i] else 0.0
        vel[i, 0] = vx
        vel[i, 1] = vy
        cx = current[i, 0]
        cy = current[i, 1]
        if abs(cx - last_desired[i, 0]) <= 1e-9 and abs(cy - last_desired[i, 1]) <= 1e-9:
            cx = vx
            cy = vy
        k = slot[i]
        native[k, v_col] = cx
        native[k, v_col + 1] = cy
        native[k, f_col] = masses[i] * (vx - cx) / h
        native[k, f_col + 1] = masses[i] * (vy - cy) / h
        traj0[i, 0] = positions[i, 0]
        traj0[i, 1] = positions[i, 1]


@nb.njit(cache=True)
def _end_substep(
    records, slot, cols, vel, masses, h, s, f_col, force_records, traj, current
):  # pragma: no cover - compiled
    """Read substep ``s``'s positions (into ``traj[s]``) and velocities from pymunk's records.

    Before the last substep, also write the next one's force ``F = m (v_des - v) / h``.
    """
    p_col = cols[0]
    v_col = cols[1]
    next_force = s + 1 < traj.shape[0]
    for i in range(vel.shape[0]):
        k = slot[i]
        traj[s, i, 0] = records[k, p_col]
        traj[s, i, 1] = records[k, p_col + 1]
        vx = records[k, v_col]
        vy = records[k, v_col + 1]
        current[i, 0] = vx
        current[i, 1] = vy
        if next_force:
            force_records[k, f_col] = masses[i] * (vel[i, 0] - vx) / h
            force_records[k, f_col + 1] = masses[i] * (vel[i, 1] - vy) / h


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


def swept_distances_batch(
    traj: np.ndarray,
    radii: np.ndarray,
    robots: np.ndarray,
    is_robot: np.ndarray,
    active: np.ndarray,
    segments: np.ndarray,
    n_segments: np.ndarray,
    wall_half_thickness: float,
    goals: np.ndarray,
) -> np.ndarray:
    """:func:`swept_distances` of ``B`` worlds of one layout at once, in one compiled call.

    Args:
        traj: ``(B, substeps + 1, A, 2)`` substep positions of each world (m).
        radii: ``(B, A)`` (m).
        robots: ``(R,)`` the robots' indices, the same in every world.
        is_robot: ``(A,)`` which agents are robots.
        active: ``(B, A)`` which agents are in each world.
        segments: ``(B, S, 4)`` walls (m); world ``b`` has ``n_segments[b]`` of them.
        n_segments: ``(B,)``.
        wall_half_thickness: half the walls' thickness (m).
        goals: ``(B, A, 2)`` (m).

    Returns:
        ``(4, B, R)``: the human, wall, robot and goal distances of :func:`swept_distances`
        (m), world by world, bit for bit.
    """
    return _swept_batch(
        np.ascontiguousarray(traj, dtype=np.float64),
        np.ascontiguousarray(radii, dtype=np.float64),
        np.ascontiguousarray(robots, dtype=np.int64),
        np.ascontiguousarray(is_robot, dtype=np.bool_),
        np.ascontiguousarray(active, dtype=np.bool_),
        np.ascontiguousarray(segments, dtype=np.float64),
        np.ascontiguousarray(n_segments, dtype=np.int64),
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
    n_r = robots.shape[0]
    out = np.full((4, n_r), np.inf)
    _swept_world(traj, radii, robots, is_robot, active, segs, segs.shape[0], half, goals, out)
    return out[0], out[1], out[2], out[3]


@nb.njit(cache=True)
def _swept_batch(
    traj, radii, robots, is_robot, active, segs, n_seg, half, goals
):  # pragma: no cover - compiled
    out = np.full((4, traj.shape[0], robots.shape[0]), np.inf)
    for b in range(traj.shape[0]):
        if n_seg[b] < 0 or n_seg[b] > segs.shape[1]:
            raise ValueError("n_segments must lie between 0 and the number of segment rows")
        _swept_world(
            traj[b],
            radii[b],
            robots,
            is_robot,
            active[b],
            segs[b],
            n_seg[b],
            half,
            goals[b],
            out[:, b],
        )
    return out


@nb.njit(cache=True)
def _swept_world(
    traj, radii, robots, is_robot, active, segs, n_seg, half, goals, out
):  # pragma: no cover - compiled
    """One world's swept distances, written into ``out`` ``(4, R)`` (filled with +inf).

    The rows are the human, wall, robot and goal distances of :func:`swept_distances` (m).
    """
    n_sub = traj.shape[0] - 1
    n_agents = traj.shape[1]
    d_human = out[0]
    d_wall = out[1]
    d_robot = out[2]
    d_goal = out[3]
    for r in range(robots.shape[0]):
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
        for k in range(n_seg):
            for s in range(n_sub):
                d = _segment_segment(
                    traj[s, i, 0],
                    traj[s, i, 1],
                    traj[s + 1, i, 0],
                    traj[s + 1, i, 1],
                    segs[k, 0],
                    segs[k, 1],
                    segs[k, 2],
                    segs[k, 3],
                )
                d_wall[r] = min(d_wall[r], d - radii[i] - half)
        gx = goals[i, 0]
        gy = goals[i, 1]
        for s in range(n_sub):
            d = _point_segment(
                gx, gy, traj[s, i, 0], traj[s, i, 1], traj[s + 1, i, 0], traj[s + 1, i, 1]
            )
            d_goal[r] = min(d_goal[r], d)
