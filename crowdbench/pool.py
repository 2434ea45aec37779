"""Episode workers: forked child processes that play jobs under a watchdog in the parent.

Every episode of a local run is played in a child process, with one worker as with many, so
that nothing a planner does stops the run: an exception or ``sys.exit`` is caught in the child
and recorded by the runner, a crash or ``os._exit`` ends the child alone, and a call that hangs
(a compiled loop, a planner that catches or ignores signals) is ended by the parent, which kills
the child once the call has run past the timeout. The child marks the start of each watched
call in shared memory (:func:`watch`), so the parent needs nothing from the child to time it;
the time numba spends compiling a kernel inside a call is not counted (:class:`_CompileClock`).

A child dies with its parent: ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` on Linux, and elsewhere an
idle child that sees its parent gone exits; a child closes the parent's file descriptors it is
told to (the results file, whose lock must not outlive the parent).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import faulthandler
import math
import multiprocessing as mp
import os
import signal
import sys
import time
import traceback
from collections import deque
from collections.abc import Callable, Hashable, Iterable, Iterator, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any

import numba.core.event

POLL = 0.02  # s: how often the parent checks its children's watched calls
IDLE_CHECK = 1.0  # s: how often an idle child checks that its parent is alive
PR_SET_PDEATHSIG = 1  # <linux/prctl.h>

_BEAT: dict[str, Any] = {}  # in a child: its slot in the shared array of call start times


class WorkerFailure(RuntimeError):
    """Code of crowdbench itself (not a planner's) raised in a worker; carries its traceback."""


@dataclasses.dataclass(frozen=True)
class Lost:
    """A job that ended without records: its call timed out, or its worker died too often."""

    reason: str


class CallTimeout(Exception):
    """A watched call returned, but after the timeout."""


@contextlib.contextmanager
def watch() -> Iterator[None]:
    """Bracket a call into planner code: the parent kills this child if it outlasts the timeout.

    The parent looks every :data:`POLL` seconds; a call that returns past the timeout between
    two looks raises :class:`CallTimeout` here. Outside a pool child (a Ray task, a test) it
    does nothing.
    """
    beats = _BEAT.get("beats")
    if beats is None:
        yield
        return
    slot = _BEAT["slot"]
    beats[slot] = time.monotonic()
    try:
        yield
    finally:
        began = beats[slot]  # moved on by the numba compiles the call made (_CompileClock)
        beats[slot] = 0.0
    limit = _BEAT["timeout"]
    if limit and time.monotonic() - began > limit:
        raise CallTimeout(timeout_reason(limit))


class OutermostCompile(numba.core.event.Listener):
    """Calls :meth:`began` and :meth:`ended` around each outermost numba compile.

    A kernel's first call in a fresh checkout compiles it (seconds to a minute on a busy
    machine, ORCA's the longest) and writes numba's cache: that is the first call's cost, not
    the planner's, so a planner timeout does not count it. Nested compiles count once.
    """

    def __init__(self) -> None:
        self.depth = 0

    def on_start(self, event: numba.core.event.Event) -> None:
        """Called by numba when a compile starts (perhaps inside another)."""
        self.depth += 1
        if self.depth == 1:
            self.began()

    def on_end(self, event: numba.core.event.Event) -> None:
        """Called by numba when a compile ends."""
        self.depth -= 1
        if self.depth == 0:
            self.ended()

    def began(self) -> None:
        """The outermost compile starts."""

    def ended(self) -> None:
        """The outermost compile is over."""


class _CompileClock(OutermostCompile):
    """Moves a watched call's start on by the time numba spends compiling during it."""

    def __init__(self) -> None:
        super().__init__()
        self.started = 0.0
        self.call_began = 0.0  # the watched call's start, while a compile holds the clock

    def began(self) -> None:
        beats, slot = _BEAT["beats"], _BEAT["slot"]
        if beats[slot]:  # inside a watched call: the parent waits
            self.started, self.call_began = time.monotonic(), beats[slot]
            beats[slot] = math.inf

    def ended(self) -> None:
        if self.call_began:
            _BEAT["beats"][_BEAT["slot"]] = self.call_began + time.monotonic() - self.started
            self.call_began = 0.0


def timeout_reason(seconds: float) -> str:
    """The reason recorded for a call past the timeout, by the child or the parent."""
    return f"planner call took longer than {seconds:g} s"


def describe(exc: BaseException, limit: int = 300) -> str:
    """``Type: message`` of an exception, cut to ``limit`` characters, whatever its ``__str__``."""
    try:
        text = str(exc)
    except BaseException:  # noqa: BLE001 - a planner's exception may fail to print itself
        text = "<unprintable>"
    text = " ".join(text.split())
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _die_with_parent(parent: int) -> None:
    """Have the kernel kill this process when its parent dies (Linux), or exit if it has."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def _child(
    conn: Connection,
    slot: int,
    beats: Any,
    timeout: float | None,
    parent: int,
    close_fds: Sequence[int],
    setup: Callable[[Callable[[Any], None]], Callable[[Any], Any]],
) -> None:
    """A worker's life: serve jobs from ``conn`` until told to stop or the parent is gone."""
    _die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    faulthandler.disable()  # a plugin that crashes its worker is reported by the parent
    for fd in close_fds:
        with contextlib.suppress(OSError):
            os.close(fd)
    _BEAT.update(beats=beats, slot=slot, timeout=timeout)
    numba.core.event.register("numba:compile", _CompileClock())

    def tell(info: Any) -> None:
        conn.send(("info", info))

    try:
        play = setup(tell)
        while True:
            while not conn.poll(IDLE_CHECK):
                if os.getppid() != parent:
                    os._exit(0)
            job = conn.recv()
            if job is None:
                break
            conn.send(("done", play(job)))
    except BaseException:  # noqa: BLE001 - handed to the parent, which raises it
        with contextlib.suppress(BaseException):
            conn.send(("failed", traceback.format_exc(limit=20)))
    finally:
        os._exit(0)


@dataclasses.dataclass
class _Worker:
    proc: Any
    conn: Connection
    slot: int
    job: Hashable | None = None


def play_all(
    jobs: Iterable[Hashable],
    setup: Callable[[Callable[[Any], None]], Callable[[Any], Any]],
    *,
    workers: int,
    timeout: float | None,
    max_deaths: int,
    on_info: Callable[[Any], None] = lambda info: None,
    close_fds: Sequence[int] = (),
) -> Iterator[tuple[Hashable, Any]]:
    """Play ``jobs`` in up to ``workers`` child processes; yield ``(job, result)`` as each ends.

    ``setup(tell)`` runs once in each child and returns the function that plays a job there;
    ``tell(info)`` sends ``info`` to ``on_info`` in the parent. The result is what that function
    returned, or a :class:`Lost` when a watched call (see :func:`watch`) ran past ``timeout``
    seconds or the child died ``max_deaths`` times playing the job (a job whose worker dies is
    played again, in a fresh worker, before it is given up). Code of ``setup`` or of the play
    function that raises makes the parent raise :class:`WorkerFailure`.
    """
    ctx = mp.get_context("fork")  # a child starts at once, with the parent's imports
    n = max(1, workers)
    beats = ctx.Array("d", n, lock=False)  # slot -> monotonic time its current call began
    fresh = iter(jobs)  # read as workers free up: a long run is never held as a list
    queue: deque[Hashable] = deque()  # jobs to play again, before fresh ones
    deaths: dict[Hashable, int] = {}
    pool: list[_Worker] = []
    parent = os.getpid()

    def start(slot: int) -> _Worker:
        beats[slot] = 0.0
        here, there = ctx.Pipe()
        proc = ctx.Process(
            target=_child,
            args=(there, slot, beats, timeout, parent, tuple(close_fds), setup),
            daemon=True,
        )
        proc.start()
        there.close()
        return _Worker(proc, here, slot)

    def stop(w: _Worker) -> None:
        with contextlib.suppress(OSError):
            w.proc.kill()
        w.proc.join()
        w.conn.close()

    def next_job() -> Hashable | None:
        if queue:
            return queue.popleft()
        return next(fresh, None)

    try:
        while True:
            for w in pool:
                if w.job is None:
                    _give(w, next_job())
            while len(pool) < n:
                job = next_job()
                if job is None:
                    break
                pool.append(start(len(pool)))
                _give(pool[-1], job)
            if not any(w.job is not None for w in pool):
                break
            wait([w.conn for w in pool] + [w.proc.sentinel for w in pool], timeout=POLL)
            for i, w in enumerate(pool):
                lost: Lost | None = None
                if _readable(w.conn):
                    try:
                        kind, value = w.conn.recv()
                    except (EOFError, OSError):
                        kind, value = "dead", None
                    if kind == "info":
                        on_info(value)
                        continue
                    if kind == "failed":
                        raise WorkerFailure(f"a worker failed:\n{value}")
                    if kind == "done":
                        job, w.job = w.job, None
                        yield job, value
                        continue
                elif w.proc.is_alive():
                    began = beats[w.slot]
                    if not (timeout and began and time.monotonic() - began > timeout):
                        continue
                    lost = Lost(timeout_reason(timeout))
                job, w.job = w.job, None
                stop(w)
                if job is not None and lost is None:
                    deaths[job] = deaths.get(job, 0) + 1
                    if deaths[job] >= max_deaths:
                        how = _exit_reason(w.proc.exitcode)
                        lost = Lost(
                            f"worker process died {max_deaths} times playing this episode "
                            f"(last: {how})"
                        )
                    else:
                        queue.appendleft(job)  # again, in a fresh worker
                pool[i] = start(w.slot)
                if job is not None and lost is not None:
                    yield job, lost
        for w in pool:
            with contextlib.suppress(OSError):
                w.conn.send(None)
    finally:
        for w in pool:
            stop(w)


def _give(w: _Worker, job: Hashable | None) -> None:
    """Send ``job`` to a worker; one that died meanwhile is found by the next check."""
    if job is None:
        return
    w.job = job
    with contextlib.suppress(OSError):
        w.conn.send(job)


def _readable(conn: Connection) -> bool:
    try:
        return conn.poll()
    except (EOFError, OSError):
        return True


def _exit_reason(code: int | None) -> str:
    """How a child ended, from its exit code (negative: the signal that killed it)."""
    if code is None:
        return "unknown"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"
