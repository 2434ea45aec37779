"""Ray backend of the suite runner: a run's episodes as Ray tasks on a cluster.

:func:`execute_ray` keeps the contract of the local process pool
(:func:`crowdbench.runner.execute_local`): it yields each episode's records as it finishes and
the parent appends them to the one results file, so resume and determinism are the local
pool's (episode ``k`` of seed ``s`` depends on ``(s, k)`` alone, docs/definitions.md §2).
Every node of the cluster must import the same crowdbench and the same planner plugins as the
parent; Ray ships no code here. A cluster with token authentication needs
``RAY_AUTH_MODE=token`` and its token (``RAY_AUTH_TOKEN``) in the environment of the run, as
any Ray driver does.

Each task plays a chunk of up to :data:`CHUNK` episodes of one planner and streams back
``(index in chunk, records)`` after each (a Ray streaming generator), so the parent knows which
episode a worker was playing when it died: the first of its chunk not yet streamed back. That
episode is played again in a task of its own, the rest of the chunk in another; one whose worker
dies :data:`~crowdbench.episodes.MAX_WORKER_DEATHS` times is recorded as ``planner_error``, as the
local pool does. Ray's own retries (``max_retries``) run a task again from its start and count
deaths per task, not per episode, so they are off and the parent does the retrying.

Planner timeouts: the parent cannot kill a Ray worker as the local pool's parent kills its
child, so each task arms a SIGALRM deadline around each planner call (``episodes.deadline``); a
Ray task of a plain (non-actor) remote function runs on the main thread of its worker process,
where that deadline works. The task checks this and refuses to run without it rather than run
without a limit. A planner that blocks the signal (a compiled loop) is not stopped there. Time
numba spends compiling is not counted, as in the local pool.
"""

from __future__ import annotations

import contextlib
import dataclasses
import faulthandler
import json
import logging
import math
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import ray
import ray.exceptions

from crowdbench import episodes
from crowdbench.config import ConfigError
from crowdbench.episodes import MAX_WORKER_DEATHS, Job
from crowdbench.planner_choice import PlannerChoice
from crowdbench.provenance import code_version
from crowdbench.results import ResultRecord
from crowdbench.scenario import Scenario, from_dict

CHUNK = 8  # most episodes a task plays: a task costs ~ms to schedule, an episode 10 ms and up
TASKS_PER_CPU = 4  # chunks are made smaller on a small run, so that every CPU gets this many
IN_FLIGHT_PER_CPU = 2  # tasks submitted ahead of the cluster's CPUs
CACHE_SIZE = 16  # (scenario, planner) sims a worker keeps between tasks
START_TIMEOUT = 60.0  # s: a local cluster that is not up by then is an error

_CACHE: dict[tuple[str, str, str], tuple[Scenario, episodes.Built | str]] = {}


def _sim_for(
    spec: dict[str, Any], digest: str, choice: PlannerChoice, watch: episodes.Watch
) -> tuple[Scenario, episodes.Built | str]:
    """The sim of ``(scenario, planner)`` in this worker, built on first use and kept.

    The second value is the reason, as a string, where the planner could not be built.
    """
    key = (digest, choice.name, json.dumps(choice.params, sort_keys=True, default=repr))
    if key not in _CACHE:
        if len(_CACHE) >= CACHE_SIZE:
            _CACHE.clear()
        scenario = from_dict(spec, "<run>")
        _CACHE[key] = (scenario, episodes.build_sim(scenario, choice, watch))
    return _CACHE[key]


@ray.remote(num_cpus=1, num_returns="streaming", max_retries=0, retry_exceptions=False)
def _play_chunk(
    spec: dict[str, Any],
    digest: str,
    choices: list[PlannerChoice],
    code: dict[str, str],
    timeout: float | None,
    chunk: list[Job],
) -> Iterator[tuple[int, list[ResultRecord]]]:
    """Play ``chunk`` in this worker; yield ``(index in chunk, records)`` after each episode."""
    if timeout and threading.current_thread() is not threading.main_thread():
        raise RuntimeError("crowdbench's planner timeout needs Ray tasks on the main thread")
    faulthandler.disable()  # a plugin that crashes its worker is reported by the parent

    def watch() -> contextlib.AbstractContextManager[None]:
        return episodes.deadline(timeout)

    for i, job in enumerate(chunk):
        choice = choices[job.planner]
        scenario, built = _sim_for(spec, digest, choice, watch)
        if isinstance(built, str):
            yield i, episodes.failed_records(scenario, choice, job, code, built)
        else:
            yield (
                i,
                episodes.episode_record(
                    built, scenario, choice, job.seed, job.episode, code, watch
                ),
            )


def execute_ray(
    scenario: Scenario,
    choices: list[PlannerChoice],
    jobs: list[Job],
    timeout: float | None,
    address: str | None,
) -> Iterator[list[ResultRecord]]:
    """Play ``jobs`` on a Ray cluster and yield each one's records as it finishes.

    Args:
        scenario: the suite.
        choices: the planners; ``Job.planner`` indexes this list.
        jobs: the episodes to play.
        timeout: limit on one planner call (s); None for none.
        address: the cluster (``HOST:PORT``, ``auto``); None: Ray's default, that is
            ``RAY_ADDRESS``, else the cluster ``ray start`` runs on this machine, else a Ray
            instance started here for the run. Ignored when Ray is already initialised in
            this process (that connection is used, and kept).
    """
    if not jobs:
        return
    connected = _connect(address)
    try:
        yield from _stream(scenario, choices, jobs, timeout)
    finally:
        if connected:
            ray.shutdown()


def _connect(address: str | None) -> bool:
    """Initialise Ray unless it is; whether this call did (and so must shut it down)."""
    if ray.is_initialized():
        return False
    if address is not None:
        _check_reachable(address)
    try:
        ray.init(address=address, logging_level=logging.WARNING)
    except ConnectionError as exc:
        where = address or os.environ.get("RAY_ADDRESS") or "(local)"
        raise ConfigError(f"cannot connect to the Ray cluster at {where}: {exc}") from None
    return True


def _check_reachable(address: str) -> None:
    """Fail at once on a ``HOST:PORT`` nobody listens on (``ray.init`` retries for minutes)."""
    host, sep, port = address.rpartition(":")
    if "://" in address or not sep or not port.isdigit():
        return  # "auto", "local", "ray://...": left to Ray
    try:
        socket.create_connection((host, int(port)), timeout=5).close()
    except OSError as exc:
        raise ConfigError(f"cannot reach the Ray cluster at {address}: {exc}") from None


def _stream(
    scenario: Scenario, choices: list[PlannerChoice], jobs: list[Job], timeout: float | None
) -> Iterator[list[ResultRecord]]:
    code = code_version()
    spec = ray.put(scenario.to_dict())
    shared_choices = ray.put(choices)
    digest = scenario.digest()
    cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
    # chunks of one planner (jobs come ordered by planner), at most CHUNK long
    size = max(1, min(CHUNK, math.ceil(len(jobs) / (TASKS_PER_CPU * cpus))))
    queue: deque[list[Job]] = deque()
    for p in sorted({j.planner for j in jobs}):
        mine = [j for j in jobs if j.planner == p]
        queue.extend(mine[i : i + size] for i in range(0, len(mine), size))
    deaths: dict[Job, int] = {}
    known: dict[int, dict[str, Any]] = {}  # planner index -> identity its records gave
    live: dict[Any, tuple[list[Job], set[int]]] = {}  # stream -> (its chunk, indices done)
    try:
        while queue or live:
            while queue and len(live) < IN_FLIGHT_PER_CPU * cpus:
                chunk = queue.popleft()
                gen: Any = _play_chunk.remote(spec, digest, shared_choices, code, timeout, chunk)
                live[gen] = (chunk, set())  # an ObjectRefGenerator: one ObjectRef per episode
            ready, _ = ray.wait(list(live), num_returns=1)
            for gen in ready:
                chunk, done = live[gen]
                try:
                    i, records = ray.get(next(gen))
                except StopIteration:
                    del live[gen]
                    # a stream that ended short (it should not): replay what it left, no blame
                    left = [j for n, j in enumerate(chunk) if n not in done]
                    if left:
                        queue.append(left)
                    continue
                except ray.exceptions.RayTaskError:
                    raise  # an exception of our code in the worker: a bug, as in the local pool
                except ray.exceptions.RayError:
                    # the worker (or its node) died: blame the episode it was playing
                    del live[gen]
                    with contextlib.suppress(Exception):
                        ray.cancel(gen, force=True)
                    left = [j for n, j in enumerate(chunk) if n not in done]
                    if not left:
                        continue  # it died after its last episode: nothing to blame
                    suspect, rest = left[0], left[1:]
                    deaths[suspect] = deaths.get(suspect, 0) + 1
                    if rest:
                        queue.append(rest)
                    if deaths[suspect] >= MAX_WORKER_DEATHS:
                        yield episodes.failed_records(
                            scenario,
                            choices[suspect.planner],
                            suspect,
                            code,
                            f"worker process died {MAX_WORKER_DEATHS} times playing this episode",
                            known.get(suspect.planner),  # its training, as its other records
                        )
                    else:
                        queue.appendleft([suspect])  # alone, so that its fate is its own
                    continue
                done.add(i)
                if records:
                    known.setdefault(chunk[i].planner, episodes.identity_of(records[0]))
                yield records
    finally:
        for gen in live:  # an interrupted run leaves no work behind on the cluster
            with contextlib.suppress(Exception):
                ray.cancel(gen, force=True)


def free_port() -> int:
    """A TCP port of 127.0.0.1 that nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclasses.dataclass(frozen=True)
class LocalCluster:
    """A Ray head node started by :func:`local_cluster`."""

    address: str  # HOST:PORT to give ``ray.init`` or ``crowdbench run --address``
    sid: int  # session of ``ray start``, which every process of the node is in
    env: dict[str, str] = dataclasses.field(default_factory=dict)  # a driver's: the token

    def processes(self) -> dict[int, str]:
        """The node's live processes: pid -> command line (``ray::NAME`` for a worker)."""
        found = {}
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                stat = (entry / "stat").read_text()
                # fields after the ")" closing the command name: state ppid pgrp session ...
                fields = stat[stat.rindex(")") + 2 :].split()
                if int(fields[3]) != self.sid or fields[0] == "Z":
                    continue
                cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").strip()
            except (OSError, ValueError, IndexError):
                continue  # gone meanwhile
            found[int(entry.name)] = cmd.decode(errors="replace")
        return found


@contextlib.contextmanager
def local_cluster(
    num_cpus: int = 2,
    env: dict[str, str] | None = None,
    log: Path | None = None,
    token: str | None = None,
) -> Iterator[LocalCluster]:
    """A Ray head node on this machine for the block.

    ``ray start --head --block`` runs in a session of its own, on free ports, with its own
    temporary folder and its own token (``RAY_AUTH_MODE=token``, ``RAY_AUTH_TOKEN``; a driver
    needs :attr:`LocalCluster.env` in its environment), so that it neither meets nor stops
    another cluster on the machine, nor reads or writes ``~/.ray/auth_token``; at the
    end it is sent SIGTERM (it drains and stops its processes) and whatever of its session is
    left is killed, by pid (workers run in process groups of their own). Ray binds the node's
    own address rather than 127.0.0.1 (``services.resolve_ip_for_localhost``); connecting
    through 127.0.0.1 works.

    Args:
        num_cpus: CPUs the node offers, so worker processes that run at once.
        env: environment of the cluster's processes (workers inherit it): PYTHONPATH for
            planner plugins that are not installed.
        log: file for the output of ``ray start`` (default: in the temporary folder).
        token: the cluster's token (default: a new one). Ray reads its auth settings when it
            is imported: a driver in this process must have them in ``os.environ`` before
            ``import ray``, so it must choose the token first.
    """
    port = free_port()
    auth = {"RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN": token or secrets.token_hex(32)}
    tmp = tempfile.mkdtemp(prefix="cbray")
    out_path = log or Path(tmp) / "ray_start.log"
    cmd = [
        str(Path(sys.executable).with_name("ray")),
        "start",
        "--head",
        "--block",
        f"--port={port}",
        f"--num-cpus={num_cpus}",
        "--include-dashboard=false",
        "--disable-usage-stats",
        f"--temp-dir={tmp}",
        f"--ray-client-server-port={free_port()}",
        f"--dashboard-port={free_port()}",
        f"--dashboard-agent-listen-port={free_port()}",
    ]
    with open(out_path, "wb") as out:
        proc = subprocess.Popen(
            cmd,
            stdout=out,
            stderr=subprocess.STDOUT,
            env={**os.environ, **(env or {}), **auth},
            start_new_session=True,  # its session holds the node's processes, and only them
        )
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while b"Ray runtime started" not in Path(out_path).read_bytes():
            if proc.poll() is not None or time.monotonic() > deadline:
                tail = Path(out_path).read_text(errors="replace")[-2000:]
                raise RuntimeError(f"ray start failed (exit {proc.poll()}):\n{tail}")
            time.sleep(0.1)
        yield LocalCluster(f"127.0.0.1:{port}", proc.pid, auth)
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=40)  # it drains running tasks for up to 30 s
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        for pid in LocalCluster("", proc.pid).processes():  # stragglers, if any
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        shutil.rmtree(tmp, ignore_errors=True)
