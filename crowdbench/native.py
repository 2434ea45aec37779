"""pymunk's C library, driven without its Python wrappers: spaces, bulk transfers, the step.

:class:`crowdbench.world.World` keeps a chipmunk space per world; this module builds those
spaces straight through pymunk's C API (:class:`NativeSpace`), prepares the bulk transfers of
body records that ``pymunk.batch`` makes (:class:`BulkBodies`), and steps a batch of spaces in
one compiled call (:func:`step_spaces`): before every substep the force that brings each body
to its desired velocity, then ``cpSpaceStep``, then the positions and velocities read back,
world by world, into the batch's own arrays.
"""

from __future__ import annotations

from typing import Any

import numba as nb
import numpy as np
import pymunk.batch as pb
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic
from pymunk._chipmunk import ffi, lib
from pymunk.batch import BodyFields

COLLISION_SLOP = 1e-3  # m: the overlap pymunk tolerates before pushing bodies apart
_READ = BodyFields.POSITION | BodyFields.VELOCITY
_FIRST_WRITE = BodyFields.VELOCITY | BodyFields.FORCE
# floats per body record of each field set (a transfer of another set adds its own)
_STRIDES: dict[BodyFields, int] = {
    f: pb.get_body_layout(f).float_stride for f in (_READ, _FIRST_WRITE, BodyFields.FORCE)
}
_GET = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
_SET = ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched")
_GET_ADDRESS = int(ffi.cast("uintptr_t", _GET))
_SET_ADDRESS = int(ffi.cast("uintptr_t", _SET))


def _address(name: str) -> int:
    """The address of pymunk's C function ``name``.

    It travels as an argument of the compiled kernel, never as a global, so numba's on-disk
    cache holds no address of this process; the kernel calls it through :func:`_call`.
    """
    return int(ffi.cast("uintptr_t", ffi.addressof(lib, name)))


_CP_SPACE_STEP = _address("cpSpaceStep")  # void cpSpaceStep(cpSpace *, cpFloat)
_CP_SPACE_EACH_BODY = _address("cpSpaceEachBody")  # void (cpSpace *, iterator, void *data)


@intrinsic
def _call(typingctx, function, *args):  # type: ignore[no-untyped-def]  # pragma: no cover
    """Call the C function at address ``function`` with ``args`` (integers and doubles).

    Pointers go as 64-bit integers (same calling convention on the 64-bit platforms pymunk
    ships); the function returns nothing. A ctypes function passed to a kernel would cost a
    few microseconds of argument conversion at every call; an address costs nothing.
    """
    args = args[0] if len(args) == 1 and isinstance(args[0], types.BaseTuple) else args
    sig = types.void(function, types.StarArgTuple(args))

    def codegen(context, builder, signature, llargs):  # type: ignore[no-untyped-def]
        values = cgutils.unpack_tuple(builder, llargs[1])
        fnty = ir.FunctionType(ir.VoidType(), [v.type for v in values])
        builder.call(builder.inttoptr(llargs[0], fnty.as_pointer()), values)
        return context.get_dummy_value()

    return sig, codegen


class BulkBodies:
    """One prepared ``pymunk.batch`` transfer of ``fields`` of every body of a space.

    ``pymunk.batch.set_space_bodies`` / ``get_space_bodies`` build their cffi arguments on
    every call, and a read hands back a fresh buffer to wrap; the world makes a dozen such
    transfers per step, so it prepares each once, for a C ``cpSpace *`` (:class:`NativeSpace`):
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
        # for compiled callers (:func:`step_kernel`): the addresses of the transfer's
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


def each_body(space: ffi.CData, fields: BodyFields, buffer: pb.Buffer) -> None:
    """``pymunk.batch.get_space_bodies`` for a C ``cpSpace *``: every body's ``fields``."""
    data = ffi.new("pmBatchedData *")
    data.fields = fields.value
    data.floatArray = buffer._float_arr
    data.intArray = buffer._int_arr
    lib.cpSpaceEachBody(space, _GET, data)


class NativeSpace:
    """A chipmunk space with one disc body per agent and the walls, owned through pymunk's C API.

    Made as pymunk's ``Space``, ``Body``, ``Circle`` and ``Segment`` make them (``cpSpaceNew``,
    ``cpBodyNew``, ``cpCircleShapeNew``, ...), added in the order the world always used: the
    walls' static body (when there are walls), the discs' bodies in agent order, the discs,
    the walls. Shape ids are handed out per space in that order, and they fix the order in
    which chipmunk solves contacts, so a world plays exactly as it did with pymunk's wrappers
    (``tests/test_world.py`` checks trajectories against a space built by them). A body's
    user data is its agent index + 1, the id that
    :meth:`crowdbench.world.World._map_native_order` reads back.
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


READ_COLS = np.array(
    [
        pb.get_body_layout(_READ)[BodyFields.POSITION][0],
        pb.get_body_layout(_READ)[BodyFields.VELOCITY][0],
    ]
)
FIRST_COLS = np.array(
    [
        pb.get_body_layout(_FIRST_WRITE)[BodyFields.VELOCITY][0],
        pb.get_body_layout(_FIRST_WRITE)[BodyFields.FORCE][0],
    ]
)
FORCE_COL = pb.get_body_layout(BodyFields.FORCE)[BodyFields.FORCE][0]
# what step_kernel needs of pymunk besides the worlds, as one argument (each argument of a
# compiled call costs its conversion): the C functions' addresses (cpSpaceStep,
# cpSpaceEachBody, the batched set and get iterators), the record columns (first write:
# velocity, force; read: position, velocity; force write: force) and the three strides
_CONSTANTS = np.array(
    [_CP_SPACE_STEP, _CP_SPACE_EACH_BODY, _SET_ADDRESS, _GET_ADDRESS]
    + [*FIRST_COLS.tolist(), *READ_COLS.tolist(), FORCE_COL]
    + [_STRIDES[_FIRST_WRITE], _STRIDES[BodyFields.FORCE], _STRIDES[_READ]],
    dtype=np.int64,
)
NATIVE_COLUMNS = 11  # a world's row of the native table: space, body count, 3 x 3 addresses


def transfers(space: ffi.CData, n_bodies: int) -> tuple[BulkBodies, BulkBodies, BulkBodies]:
    """The three transfers a step makes: the first write, the force writes, the reads."""
    return (
        BulkBodies(space, _FIRST_WRITE, n_bodies, write=True),
        BulkBodies(space, BodyFields.FORCE, n_bodies, write=True),
        BulkBodies(space, _READ, n_bodies, write=False),
    )


def step_spaces(
    substep: float,
    native: np.ndarray,
    slot: np.ndarray,
    desired: np.ndarray,
    active: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    held: np.ndarray,
    masses: np.ndarray,
    traj: np.ndarray,
) -> int:
    """One control step of every space of a batch, in one compiled call (:func:`step_kernel`).

    ``native`` ``(B, NATIVE_COLUMNS)`` and ``slot`` ``(B, A)`` say where each world's space and
    records are; ``desired`` ``(B, A, 2)`` (m/s) is held for the step by the active agents.
    ``positions``, ``velocities`` (m, m/s) and ``held`` (the velocities told in the last step)
    are ``(B, A, 2)`` and updated in place; ``traj`` ``(B, substeps + 1, A, 2)`` receives the
    positions before and after every substep (s, its length, fixes the number of substeps).
    Returns the first world whose read got an unexpected number of records (-1: none).
    """
    return step_kernel(
        _CONSTANTS,
        substep,
        native,
        slot,
        desired,
        active,
        positions,
        velocities,
        held,
        masses,
        traj,
    )


@nb.njit(cache=True)
def step_kernel(
    constants, h, table, slot, desired, active, positions, velocities, held, masses, traj
):  # pragma: no cover - compiled
    """Every world's step: the bulk transfers and pymunk's substeps, in C, world by world.

    ``constants``: ``_CONSTANTS``. Row ``b`` of ``table`` holds world ``b``'s ``cpSpace *``,
    its body count and, for each of its three :class:`BulkBodies` transfers (first write,
    force write, read), the addresses of the C argument, of the record count and of the
    records: each ``cpSpaceEachBody`` call here is the one the transfer's ``__call__`` makes.
    Returns the first world whose read got an unexpected number of records (-1: none).
    """
    cp_step, each_body, set_it, get_it = constants[0], constants[1], constants[2], constants[3]
    first_cols, read_cols, force_col = constants[4:6], constants[6:8], constants[8]
    first_stride, force_stride, read_stride = constants[9], constants[10], constants[11]
    last = traj.shape[1] - 1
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
            desired[b], active[b], positions[b], velocities[b], held[b], masses[b], h,
            slot[b], first_cols, first_records, traj[b, 0],
        )  # fmt: skip
        first_count[0] = 0  # a write pops records from the first, a read pushes from there
        _call(each_body, space, set_it, first)
        for s in range(1, last + 1):
            if s > 1:
                force_count[0] = 0
                _call(each_body, space, set_it, force)
            _call(cp_step, space, h)
            read_count[0] = 0
            _call(each_body, space, get_it, read)
            if read_count[0] != read_records.size:
                return b
            _end_substep(
                read_records, slot[b], read_cols, held[b], masses[b], h, s, force_col,
                force_records, traj[b], velocities[b],
            )  # fmt: skip
        for i in range(positions.shape[1]):
            positions[b, i, 0] = traj[b, last, i, 0]
            positions[b, i, 1] = traj[b, last, i, 1]
    return -1


@nb.njit(cache=True)
def _begin_step(
    desired, active, positions, current, held, masses, h, slot, cols, native, traj0
):  # pragma: no cover - compiled
    """Fill ``held`` (the velocities held now), ``traj0`` and the first substep's records.

    A body whose velocity is still the one it was told in the last step (it touched nothing)
    takes its new one at once; one that contacts held back keeps its solved velocity for now.
    Either way the force ``F = m (v_des - v) / h`` makes velocity integration reach ``v_des``
    before the solver runs.
    """
    v_col = cols[0]
    f_col = cols[1]
    for i in range(desired.shape[0]):
        vx = desired[i, 0] if active[i] else 0.0
        vy = desired[i, 1] if active[i] else 0.0
        told_x = held[i, 0]
        told_y = held[i, 1]
        held[i, 0] = vx
        held[i, 1] = vy
        cx = current[i, 0]
        cy = current[i, 1]
        if abs(cx - told_x) <= 1e-9 and abs(cy - told_y) <= 1e-9:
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
