"""Suite runner: planners x seeds x episodes, in child processes, appended to a results file.

Every planner meets exactly the same scenes: episode ``k`` of seed ``s`` depends on ``(s, k)``
alone (docs/definitions.md §2), so results do not depend on the number of workers or on the order in
which episodes finish. Each finished episode is appended to ``OUT/results.jsonl`` as one JSON
line, written with a single ``write`` on a file opened for appending, then flushed to disk: a
killed run leaves whole lines only (a torn last line from an older crash is reported and
skipped), and a run started again with the same arguments skips what is already there.

Every episode is played in a child process (:mod:`crowdbench.pool`), with one worker as with
many: whatever the planner's code does (raise, exit, crash, hang) ends that episode as
``planner_error`` with its reason, never the run.

The file's records, their format and the scenario manifest beside it are
:mod:`crowdbench.results`'s; replaying a file's episodes to check it is
:mod:`crowdbench.verify`'s.
"""

from __future__ import annotations

import dataclasses
import fcntl
import math
import os
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence, Sized
from pathlib import Path
from typing import Any

from crowdbench import pool
from crowdbench.config import ConfigError, build, check_field
from crowdbench.episodes import (
    MAX_WORKER_DEATHS,
    PLANNER_TIMEOUT,
    Built,
    Job,
    build_sim,
    episode_record,
    failed_records,
)
from crowdbench.outputs import out_folder
from crowdbench.planner_choice import PlannerChoice, parse_planner
from crowdbench.provenance import code_version
from crowdbench.registry import resolve
from crowdbench.results import (
    RESULTS_NAME,
    ResultRecord,
    ResultsError,
    done_keys,
    read_results,
    record_lines,
    truncate_torn_tail,
    write_manifest,
)
from crowdbench.scenario import Scenario
from crowdbench.specs import MAX_SWEEP_SETTINGS as MAX_SETTINGS
from crowdbench.specs import ProtocolSpec

__all__ = [  # what scripts import from here: the runner, and the results file it writes
    "RESULTS_NAME",
    "ResultsError",
    "code_version",
    "parse_planner",
    "read_results",
    "run_suite",
    "suite_planners",
]


def suite_planners(scenario: Scenario) -> list[PlannerChoice]:
    """The planners a suite lists, every sweep expanded to one choice per setting."""
    out = []
    for entry in scenario.planners:
        if isinstance(entry, str):
            out.append(parse_planner(entry))
        else:
            n = math.prod(len(v) if isinstance(v, Sized) else 1 for v in entry.sweep.values())
            if n > MAX_SETTINGS:
                raise ConfigError(
                    f"{scenario.name}: planners: the sweep of {entry.name} has {n} settings, "
                    f"more than {MAX_SETTINGS}"
                )
            out += [PlannerChoice(entry.name, combo) for combo in entry.settings()]
    return out


@dataclasses.dataclass(frozen=True)
class _Fatal:
    """An error of the run, not of a planner (a scene that cannot be generated)."""

    message: str


def _worker_setup(
    scenario: Scenario, choices: list[PlannerChoice], code: dict[str, str]
) -> Callable[[Callable[[Any], None]], Callable[[Any], Any]]:
    """What a pool child runs: build each planner on first use, then play jobs."""

    def setup(tell: Callable[[Any], None]) -> Callable[[Any], Any]:
        if "torch" in sys.modules:  # one thread per worker: the workers already fill the cores
            sys.modules["torch"].set_num_threads(1)
        built: dict[int, Built | str] = {}

        def play(job: Job) -> list[ResultRecord] | _Fatal:
            choice = choices[job.planner]
            try:
                if job.planner not in built:
                    built[job.planner] = b = build_sim(scenario, choice)
                    if isinstance(b, Built):
                        tell((job.planner, b.identity))
                b = built[job.planner]
                if isinstance(b, str):
                    return failed_records(scenario, choice, job, code, b)
                return episode_record(b, scenario, choice, job.seed, job.episode, code)
            except ConfigError as exc:
                return _Fatal(str(exc))

        return play

    return setup


def run_suite(
    scenario: Scenario,
    planners: Sequence[str | PlannerChoice],
    out: str | Path,
    *,
    seeds: int | None = None,
    episodes: int | None = None,
    first_seed: int | None = None,
    workers: int | None = None,
    progress: bool = True,
    planner_timeout: float | None = PLANNER_TIMEOUT,
    backend: str = "local",
    address: str | None = None,
) -> Path:
    """Run ``planners`` on ``scenario`` and append every episode to ``out/results.jsonl``.

    Args:
        scenario: the suite.
        planners: names (``"orca"``, ``"orca:time_horizon=2.0"``) or choices.
        out: output folder (created); a run resumes what it finds there.
        seeds, episodes, first_seed: override the suite's protocol.
        workers: worker processes (default: every core; 1 runs in this process).
        progress: show a progress bar (episodes done, rate, ETA) on stderr.
        planner_timeout: limit on one planner call (s); a call past it is a planner error.
        backend: ``"local"`` (a process pool here) or ``"ray"`` (tasks on a Ray cluster, whose
            CPUs replace ``workers``; see :mod:`crowdbench.ray_backend`).
        address: the Ray cluster (``HOST:PORT``); None: Ray's default (``RAY_ADDRESS``, the
            cluster ``ray start`` runs on this machine, or a new local instance).

    Returns the results file.
    """
    if backend not in ("local", "ray"):
        raise ValueError(f"backend {backend!r}: expected 'local' or 'ray'")
    if address is not None and backend != "ray":
        raise ValueError("address is for backend='ray' only")
    execute = _ray_executor() if backend == "ray" else None
    choices = [parse_planner(p) for p in planners]
    labels = [c.label for c in choices]
    if len(set(labels)) != len(labels):
        raise ValueError(f"a planner is listed twice: {labels}")
    for c in choices:
        # fail now, in the parent, on an unknown planner or a bad parameter, without building
        # it: a learned planner would start torch's thread pool here, and a pool of forked
        # workers then deadlocks in it
        build(resolve(c.name).Params, dict(c.params), f"planner {c.label}")
    n_seeds = seeds if seeds is not None else scenario.protocol.seeds
    n_eps = episodes if episodes is not None else scenario.protocol.episodes
    s0 = first_seed if first_seed is not None else scenario.protocol.first_seed
    check_counts(seeds=n_seeds, episodes=n_eps, first_seed=s0)
    check_timeout(planner_timeout)
    check_episode_length(scenario)
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise ConfigError(f"workers: expected 1 to {MAX_WORKERS}, got {workers}")
    out = out_folder(out)
    path = out / RESULTS_NAME
    digest = scenario.digest()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise ResultsError(f"{path}: another run is writing to this results file") from None
    try:
        write_manifest(out, scenario, {c.label: (s0, n_seeds, n_eps) for c in choices})
        truncate_torn_tail(path)
        have = done_keys(read_results(path), digest)
    except BaseException:
        os.close(fd)
        raise
    index = {c.label: p for p, c in enumerate(choices)}
    done = {
        (index[label], s, k)
        for label, s, k in have
        if label in index and s0 <= s < s0 + n_seeds and 0 <= k < n_eps
    }
    # generated as they are played: a run of 10^9 episodes needs no list of them
    jobs = (
        Job(p, s, k)
        for p in range(len(choices))
        for s in range(s0, s0 + n_seeds)
        for k in range(n_eps)
        if (p, s, k) not in done
    )
    total = len(choices) * n_seeds * n_eps
    workers = workers or os.cpu_count() or 1
    bar = _progress(total, len(done), progress, f"{scenario.name}")
    if len(done) < total:
        # a fresh machine's first episodes compile the numba kernels (tens of seconds), and
        # the bar's first ETA then reads as hours: say so until one episode is in
        bar.set_postfix_str(COMPILING, refresh=True)
    first = True
    try:
        stream = (
            execute(scenario, choices, list(jobs), planner_timeout, address)
            if execute is not None
            else execute_local(scenario, choices, jobs, workers, planner_timeout, close_fds=(fd,))
        )
        for records in stream:
            os.write(
                fd, record_lines(records)
            )  # one write of whole lines: O_APPEND keeps them whole
            os.fsync(fd)
            if first:
                bar.set_postfix_str("", refresh=False)
                first = False
            bar.update(1)
    finally:
        os.close(fd)
        bar.close()
    return path


def _ray_executor() -> Any:
    """``crowdbench.ray_backend.execute_ray``, imported only when asked for (Ray is optional)."""
    try:
        from crowdbench.ray_backend import execute_ray
    except ModuleNotFoundError as exc:
        if exc.name != "ray":
            raise
        raise ConfigError("install the ray extra: pip install 'crowdbench[ray]'") from None
    return execute_ray


def execute_local(
    scenario: Scenario,
    choices: list[PlannerChoice],
    jobs: Iterable[Job],
    workers: int,
    timeout: float | None,
    close_fds: Sequence[int] = (),
) -> Iterator[list[ResultRecord]]:
    """Play ``jobs`` in child processes and yield each one's records as it finishes.

    Each episode is played in a child of :mod:`crowdbench.pool`, with one worker as with
    many: a planner that raises or exits ends its episode as ``planner_error`` (the child
    records it), one whose call outlasts ``timeout`` is killed by the parent and so recorded,
    and an episode whose worker dies (a segfault in a plugin, ``os._exit``, a kill) is played
    again in a fresh worker, then recorded as ``planner_error`` if it kills that one too.
    """
    code = code_version()
    known: dict[int, dict[str, Any]] = {}  # planner index -> identity its worker reported

    def on_info(info: Any) -> None:
        known[info[0]] = info[1]

    results = pool.play_all(
        jobs,
        _worker_setup(scenario, choices, code),
        workers=workers,
        timeout=timeout,
        max_deaths=MAX_WORKER_DEATHS,
        on_info=on_info,
        close_fds=close_fds,
    )
    for job, result in results:
        assert isinstance(job, Job)
        if isinstance(result, _Fatal):
            raise ConfigError(result.message)
        if isinstance(result, pool.Lost):
            choice = choices[job.planner]
            yield failed_records(scenario, choice, job, code, result.reason, known.get(job.planner))
        else:
            yield result


COMPILING = "on a fresh machine the first episodes compile numba kernels (~30 s)"
"""What the progress bar says until the run's first episode is in."""
MAX_EPISODE_STEPS = 1_000_000  # control steps of one episode: time_limit / dt
MAX_PLANNER_TIMEOUT = 86_400.0  # s
MAX_WORKERS = 256  # worker processes of a local run


def check_counts(*, seeds: int, episodes: int, first_seed: int, source: str = "run") -> None:
    """Refuse counts beyond the suite file's own caps (``protocol``), as its YAML would be."""
    for key, value in (("seeds", seeds), ("episodes", episodes), ("first_seed", first_seed)):
        check_field(ProtocolSpec, key, value, source)


def check_timeout(seconds: float | None, source: str = "planner_timeout") -> None:
    """A planner timeout is ``None`` (no limit) or a number of seconds in ``(0, 86400]``."""
    if seconds is None:
        return
    if not (isinstance(seconds, (int, float)) and 0 < seconds <= MAX_PLANNER_TIMEOUT):
        raise ConfigError(
            f"{source}: expected a time in (0, {MAX_PLANNER_TIMEOUT:g}] s, got {seconds!r}"
        )


def check_episode_length(scenario: Scenario) -> None:
    """Refuse a suite whose episodes would never end: more than ``MAX_EPISODE_STEPS`` steps."""
    steps = scenario.world.time_limit / scenario.world.dt
    if steps > MAX_EPISODE_STEPS:
        raise ConfigError(
            f"{scenario.name}: world: time_limit / dt is {steps:.3g} steps an episode, more "
            f"than {MAX_EPISODE_STEPS} (is dt too small?)"
        )


def _progress(total: int, done: int, enabled: bool, desc: str) -> Any:
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=done,
        disable=not enabled,
        desc=desc,
        unit="ep",
        file=sys.stderr,
        dynamic_ncols=True,
        smoothing=0.05,
    )
