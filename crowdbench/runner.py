"""Suite runner: planners x seeds x episodes, in worker processes, appended to a results file.

Every planner meets exactly the same scenes: episode ``k`` of seed ``s`` depends on ``(s, k)``
alone (SPEC section 2), so results do not depend on the number of workers or on the order in
which episodes finish. Each finished episode is appended to ``OUT/results.jsonl`` as one JSON
line, written with a single ``write`` on a file opened for appending, then flushed to disk: a
killed run leaves whole lines only (a torn last line from an older crash is reported and
skipped), and a run started again with the same arguments skips what is already there.

Results files are data: JSON only, never executed nor unpickled.
"""

from __future__ import annotations

import contextlib
import dataclasses
import faulthandler
import fcntl
import json
import math
import multiprocessing as mp
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np

import crowdbench
from crowdbench.config import ConfigError, build
from crowdbench.planner import Planner
from crowdbench.registry import make_planner, resolve
from crowdbench.scenario import PlannerRef, Scenario, from_dict
from crowdbench.sim import CrowdSim, PlannerError

RESULTS_NAME = "results.jsonl"
ROUND_DIGITS = 5  # positions and distances are stored to 10 micrometres
FORMAT_VERSION = 1
MAX_WORKER_DEATHS = 2  # an episode whose worker dies this often is recorded as planner_error
PLANNER_TIMEOUT = 30.0  # s: a planner call that takes longer is a planner_error


class ResultsError(ValueError):
    """A results file is unreadable, torn beyond the last line, or mixes definitions."""


# the paths of the checkout whose uncommitted changes make a results file "+dirty"
RESULT_SOURCES = ("crowdbench", "planners", "scenarios", "pyproject.toml")


def code_version(root: Path | None = None) -> dict[str, str]:
    """The package version and, where the code is a git checkout, its commit.

    ``+dirty`` marks uncommitted changes to what makes results: the package, the planners (and
    their checkpoints), the suites and the pinned dependencies (:data:`RESULT_SOURCES`). Other
    tracked files (training logs being written, README, tests) do not change an episode.
    """
    root = root or Path(__file__).resolve().parent.parent
    commit = "unknown"
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
        if out.returncode == 0:
            commit = out.stdout.strip()
            dirty = subprocess.run(
                ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "--"]
                + list(RESULT_SOURCES),
                capture_output=True,
                text=True,
                timeout=5,
            )
            if dirty.stdout.strip():
                commit += "+dirty"
    except (OSError, subprocess.SubprocessError):
        pass
    return {"version": crowdbench.__version__, "commit": commit}


@dataclasses.dataclass(frozen=True)
class PlannerChoice:
    """The planner under test: registered name or ``"pkg.mod:Class"``, with parameters."""

    name: str
    params: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def label(self) -> str:
        """Row name in results and leaderboards: the name, plus any parameters given."""
        if not self.params:
            return self.name
        inner = ",".join(f"{k}={v}" for k, v in sorted(self.params.items()))
        return f"{self.name}({inner})"

    def build(self) -> Planner:
        """A fresh instance."""
        return make_planner(self.name, **self.params)


def parse_planner(text: str | PlannerChoice | PlannerRef) -> PlannerChoice:
    """``"orca"``, ``"orca:time_horizon=2"`` style strings, or refs, to a :class:`PlannerChoice`.

    Parameters after the first ``"="``-bearing part are ``key=value`` pairs separated by
    commas, values parsed as YAML scalars (``2`` is an int, ``2.0`` a float, ``true`` a bool).
    """
    if isinstance(text, PlannerChoice):
        return text
    if isinstance(text, PlannerRef):
        return PlannerChoice(text.name, dict(text.params))
    import yaml

    name, params = text, {}
    if "=" in text:
        head, _, tail = text.partition("=")
        name, _, first_key = head.rpartition(":") if ":" in head else ("", "", head)
        if not name:
            raise ValueError(f"planner {text!r}: give parameters as NAME:key=value,key=value")
        pairs = (first_key + "=" + tail).split(",")
        for pair in pairs:
            key, sep, value = pair.partition("=")
            if not sep or not key.strip():
                raise ValueError(f"planner {text!r}: bad parameter {pair!r} (expected key=value)")
            params[key.strip()] = yaml.safe_load(value)
    return PlannerChoice(name, params)


def suite_planners(scenario: Scenario) -> list[PlannerChoice]:
    """The planners a suite lists, every sweep expanded to one choice per setting."""
    out = []
    for entry in scenario.planners:
        if isinstance(entry, str):
            out.append(parse_planner(entry))
        else:
            out += [PlannerChoice(entry.name, combo) for combo in entry.settings()]
    return out


@dataclasses.dataclass(frozen=True)
class Job:
    """One episode to play."""

    planner: int  # index into the run's planner list
    seed: int
    episode: int


def episode_record(
    sim: CrowdSim,
    scenario: Scenario,
    choice: PlannerChoice,
    planner: Planner,
    seed: int,
    k: int,
    code: dict[str, str] | None = None,
) -> list[dict[str, Any]]:
    """Play episode ``k`` of ``seed`` with ``planner`` driving the robots; one record a robot."""
    try:
        sim.reset(seed, k)
    except ConfigError as exc:
        raise ConfigError(f"{scenario.name}: episode {k} of seed {seed}: {exc}") from None
    n_r = sim.n_robots
    timeout = _WORKER.get("timeout", PLANNER_TIMEOUT)
    positions = [sim.positions[:n_r].copy()]
    distances: list[np.ndarray] = []
    reason = None
    try:
        while not sim.done:
            obs = sim.observations()
            with _deadline(timeout):
                desired = sim.planned(obs)
            res = sim.step(desired)
            positions.append(sim.positions[:n_r].copy())
            distances.append(np.where(res.was_active, res.d_human, np.nan))
    except PlannerError as exc:
        reason = str(exc)
    pos = np.stack(positions, axis=1)  # (R, T+1, 2)
    dist = np.stack(distances, axis=1) if distances else np.zeros((n_r, 0))
    records = []
    for r in range(n_r):
        outcome = sim.robot_outcome[r] if reason is None else "planner_error"
        # a robot's track ends when it is done: it no longer moves
        steps = int(np.sum(~np.isnan(dist[r]))) if reason is None else dist.shape[1]
        robot = scenario.robots[r]
        records.append(
            {
                **_record_head(scenario, choice, planner.params_dict(), code, seed, k, r),
                "training": getattr(planner, "training_scenario", None),
                "training_run": getattr(planner, "training_run", None),
                "outcome": outcome,
                "reason": reason,
                "time": float(sim.robot_time[r]) if reason is None else sim.time,
                "optimal_time": math.dist(robot.start, robot.goal) / robot.v_max,
                "positions": np.round(pos[r, : steps + 1], ROUND_DIGITS).tolist(),
                "distances": [
                    None if not math.isfinite(d) else round(float(d), ROUND_DIGITS)
                    for d in dist[r, :steps]
                ],
            }
        )
    return records


_WORKER: dict[str, Any] = {}


class PlannerTimeout(Exception):
    """A planner call ran past the per-call time limit."""


@contextlib.contextmanager
def _deadline(seconds: float | None) -> Iterator[None]:
    """Raise :class:`PlannerTimeout` inside the block after ``seconds`` (main thread only)."""
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum: int, frame: Any) -> None:
        raise PlannerTimeout(f"planner call took longer than {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _init_worker(
    scenario_dict: dict,
    choices: list[PlannerChoice],
    code: dict,
    running: Any = None,
    slots: Any = None,
    timeout: float | None = PLANNER_TIMEOUT,
) -> None:
    faulthandler.disable()  # a plugin that crashes its worker is reported by the parent
    if "torch" in sys.modules:  # one thread per worker: the workers already fill the cores
        sys.modules["torch"].set_num_threads(1)
    _WORKER["code"] = code
    _WORKER["timeout"] = timeout
    _WORKER["running"] = running
    if slots is not None:
        with slots.get_lock():
            _WORKER["slot"] = slots.value
            slots.value += 1
    _WORKER["scenario"] = from_dict(scenario_dict, "<run>")
    _WORKER["choices"] = choices
    _WORKER["sims"] = {}


def _play(job: Job) -> list[dict[str, Any]]:
    running = _WORKER.get("running")
    if running is not None:  # tell the parent what this worker plays, should it die
        i = 3 * _WORKER["slot"]
        running[i + 1], running[i + 2], running[i] = job.seed, job.episode, job.planner
    records = _play_here(job)
    if running is not None:
        running[3 * _WORKER["slot"]] = -1
    return records


def _play_here(job: Job) -> list[dict[str, Any]]:
    scenario: Scenario = _WORKER["scenario"]
    choice: PlannerChoice = _WORKER["choices"][job.planner]
    sims = _WORKER["sims"]
    if job.planner not in sims:
        planner = choice.build()
        sims[job.planner] = (CrowdSim(scenario, robot_planner=planner), planner)
    sim, planner = sims[job.planner]
    return episode_record(sim, scenario, choice, planner, job.seed, job.episode, _WORKER["code"])


def read_results(path: Path, *, warn: Any = None) -> list[dict[str, Any]]:
    """Every record of a results file; a torn last line is skipped (and reported via ``warn``).

    Raises :class:`ResultsError` for a malformed line anywhere but at the end.
    """
    records = []
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ResultsError(f"{path}: no such results file") from None
    lines = data.split(b"\n")
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line.decode("utf-8"))
            if not isinstance(rec, dict) or rec.get("kind") != "episode":
                raise ValueError("not an episode record")
        except (ValueError, UnicodeDecodeError) as exc:
            torn = n == len(lines) or (n == len(lines) - 1 and not lines[-1])
            if torn and not data.endswith(b"\n"):
                if warn is not None:
                    warn(f"{path}: line {n}: torn last line (an interrupted write) skipped")
                continue
            raise ResultsError(
                f"{path}: line {n}: not a crowdbench episode record: {exc}"
            ) from None
        records.append(rec)
    return records


def _truncate_torn_tail(path: Path) -> None:
    """Drop a torn last line so that appending starts on a fresh line."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        with path.open("r+b") as fh:
            fh.truncate(cut)


def done_keys(records: Iterable[dict[str, Any]], digest: str) -> set[tuple[str, int, int]]:
    """``(planner label, seed, episode)`` already in the results for scenario ``digest``."""
    return {
        (r["planner"], int(r["seed"]), int(r["episode"]))
        for r in records
        if r.get("scenario_hash") == digest
    }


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
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RESULTS_NAME
    n_seeds = seeds if seeds is not None else scenario.protocol.seeds
    n_eps = episodes if episodes is not None else scenario.protocol.episodes
    s0 = first_seed if first_seed is not None else scenario.protocol.first_seed
    digest = scenario.digest()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise ResultsError(f"{path}: another run is writing to this results file") from None
    _write_manifest(out, scenario)
    _truncate_torn_tail(path)
    have = done_keys(read_results(path), digest)
    jobs = [
        Job(p, s, k)
        for p, c in enumerate(choices)
        for s in range(s0, s0 + n_seeds)
        for k in range(n_eps)
        if (c.label, s, k) not in have
    ]
    total = len(choices) * n_seeds * n_eps
    workers = workers or os.cpu_count() or 1
    bar = _progress(total, total - len(jobs), progress, f"{scenario.name}")
    try:
        stream = (
            execute(scenario, choices, jobs, planner_timeout, address)
            if execute is not None
            else _execute(scenario, choices, jobs, workers, planner_timeout)
        )
        for records in stream:
            blob = b"".join(json.dumps(r, separators=(",", ":")).encode() + b"\n" for r in records)
            os.write(fd, blob)  # one write of whole lines: O_APPEND keeps them whole
            os.fsync(fd)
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


def _execute(
    scenario: Scenario,
    choices: list[PlannerChoice],
    jobs: list[Job],
    workers: int,
    timeout: float | None,
) -> Iterator[list[dict[str, Any]]]:
    """Play ``jobs`` and yield each one's records as it finishes.

    A worker process that dies (a segfault in a plugin, a kill) breaks the pool. The pool is
    replaced; the episodes that were running then are suspects and are played again one at a
    time, each in a pool of its own, so that the one that kills its worker is found. A
    suspect that kills its worker again is recorded as ``planner_error``; the others go on.
    """
    if not jobs:
        return
    spec = scenario.to_dict()
    code = code_version()
    if workers <= 1:
        _init_worker(spec, choices, code, timeout=timeout)
        for job in jobs:
            yield _play(job)
        return
    ctx = mp.get_context("fork")  # workers start at once; scripts need no __main__ guard
    pending = dict.fromkeys(jobs)
    deaths: dict[Job, int] = {}
    suspects: list[Job] = []
    while pending:
        batch, n = (suspects[:1], 1) if suspects else (list(pending), workers)
        running = ctx.Array("q", [-1] * (3 * n), lock=False)  # slot -> job a worker is playing
        slots = ctx.Value("i", 0)
        with ProcessPoolExecutor(
            n, mp_context=ctx, initializer=_init_worker,
            initargs=(spec, choices, code, running, slots, timeout),
        ) as pool:
            futures = {pool.submit(_play, job): job for job in batch}
            try:
                yield from _drain(futures, pending, suspects)
            except BrokenProcessPool:
                hit = {
                    Job(int(running[3 * i]), int(running[3 * i + 1]), int(running[3 * i + 2]))
                    for i in range(n)
                    if running[3 * i] >= 0
                }
                for job in [j for j in batch if j in hit and j in pending]:
                    deaths[job] = deaths.get(job, 0) + 1
                    if deaths[job] >= MAX_WORKER_DEATHS:
                        del pending[job]
                        if job in suspects:
                            suspects.remove(job)
                        yield _lost_records(scenario, choices[job.planner], job, code)
                    elif job not in suspects:
                        suspects.append(job)


def _drain(
    futures: dict[Any, Job], pending: dict[Job, None], suspects: list[Job]
) -> Iterator[list[dict[str, Any]]]:
    """Yield finished jobs' records; on any error but a dead worker, cancel the rest at once."""
    try:
        for fut in as_completed(futures):
            job = futures[fut]
            records = fut.result()
            del pending[job]
            if job in suspects:
                suspects.remove(job)
            yield records
    except BrokenProcessPool:
        raise
    except BaseException:
        for fut in futures:
            fut.cancel()  # the pool's shutdown must not wait for thousands of queued episodes
        raise


def _record_head(
    scenario: Scenario,
    choice: PlannerChoice,
    params: dict[str, Any],
    code: dict[str, str] | None,
    seed: int,
    k: int,
    robot: int,
) -> dict[str, Any]:
    """The fields that say which episode a record is of, and what made it."""
    return {
        "kind": "episode",
        "format": FORMAT_VERSION,
        "suite": scenario.name,
        "scenario_hash": scenario.digest(),
        "planner": choice.label,
        "planner_name": choice.name,
        "planner_params": params,
        "code": code or {},
        "seed": seed,
        "episode": k,
        "robot": robot,
    }


def _lost_records(
    scenario: Scenario, choice: PlannerChoice, job: Job, code: dict[str, str]
) -> list[dict[str, Any]]:
    """Records for an episode whose worker died every time it was tried."""
    return [
        {
            **_record_head(scenario, choice, dict(choice.params), code, job.seed, job.episode, r),
            "training": None,
            "outcome": "planner_error",
            "reason": f"worker process died {MAX_WORKER_DEATHS} times playing this episode",
            "time": 0.0,
            "optimal_time": math.dist(robot.start, robot.goal) / robot.v_max,
            "positions": [list(robot.start)],
            "distances": [],
        }
        for r, robot in enumerate(scenario.robots)
    ]


def _write_manifest(out: Path, scenario: Scenario) -> None:
    """Keep every scenario definition a results file refers to, by hash, beside it."""
    path = out / "scenarios.json"
    known: dict[str, Any] = {}
    if path.exists():
        try:
            known = json.loads(path.read_text())
        except ValueError:
            raise ResultsError(f"{path}: unreadable scenario manifest") from None
    known[scenario.digest()] = {"definition": scenario.to_dict(), "code": code_version()}
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(known, indent=1, sort_keys=True))
    os.replace(tmp, path)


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


def load_manifest(folder: Path) -> dict[str, Any]:
    """The scenario definitions (by hash) written beside a results file."""
    path = folder / "scenarios.json"
    if not path.exists():
        return {}
    try:
        return json.loads(path.read_text())
    except ValueError:
        raise ResultsError(f"{path}: unreadable scenario manifest") from None


def timed(fn: Any) -> tuple[Any, float]:
    """Call ``fn()`` and return its value and the wall time it took (s)."""
    t0 = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - t0


COMPARED = ("outcome", "time", "positions", "distances", "reason")


def verify(
    path: str | Path, *, sample: int = 20, rng_seed: int = 0
) -> tuple[int, list[str], dict[str, str]]:
    """Play a random sample of a results file's episodes again and compare them exactly.

    Returns ``(episodes checked, one line per mismatch, code version now)``. The scenario is
    rebuilt from the definition kept beside the results (by hash), the planner from its
    recorded name and parameters.
    """
    path = Path(path)
    if path.is_dir():
        path = path / RESULTS_NAME
    records = read_results(path)
    if not records:
        raise ResultsError(f"{path}: no episodes to verify")
    manifest = load_manifest(path.parent)
    episodes: dict[tuple, list[dict]] = {}
    for r in records:
        key = (r["scenario_hash"], r["planner"], r["seed"], r["episode"])
        episodes.setdefault(key, []).append(r)
    keys = sorted(episodes, key=str)
    pick = np.random.default_rng(rng_seed).permutation(len(keys))[: max(1, sample)]
    problems = []
    built: dict[tuple, tuple[CrowdSim, Planner, Scenario, PlannerChoice]] = {}
    for i in sorted(pick):
        digest, label, seed, k = keys[i]
        recs = episodes[keys[i]]
        if digest not in manifest:
            raise ResultsError(f"{path}: scenario {digest} is not in scenarios.json beside it")
        cache_key = (digest, label)
        if cache_key not in built:
            scenario = from_dict(manifest[digest]["definition"], f"{path} scenario {digest}")
            choice = PlannerChoice(recs[0]["planner_name"], dict(recs[0]["planner_params"]))
            planner = choice.build()
            sim = CrowdSim(scenario, robot_planner=planner)
            built[cache_key] = (sim, planner, scenario, choice)
        sim, planner, scenario, choice = built[cache_key]
        again = episode_record(sim, scenario, choice, planner, int(seed), int(k))
        for old in recs:
            new = again[int(old.get("robot", 0))]
            for field in COMPARED:
                if old.get(field) != new.get(field):
                    problems.append(
                        f"{label} seed {seed} episode {k} robot {old.get('robot', 0)}: "
                        f"{field} differs"
                    )
                    break
    return len(pick), problems, code_version()
