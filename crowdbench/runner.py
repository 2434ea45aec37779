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

Results files are data: JSON only, never executed nor unpickled, and a ``"pkg.mod:Class"``
planner they name is imported only when the user names it too (``verify --allow-import``).
"""

from __future__ import annotations

import dataclasses
import fcntl
import json
import math
import os
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence, Sized
from pathlib import Path
from typing import Any

import numpy as np

from crowdbench import pool, registry
from crowdbench.config import ConfigError, build, check_field
from crowdbench.episodes import (
    MAX_WORKER_DEATHS,
    PLANNER_TIMEOUT,
    Built,
    Job,
    PlannerChoice,
    build_sim,
    code_version,
    episode_record,
    failed_records,
    parse_planner,
)
from crowdbench.registry import resolve
from crowdbench.scenario import MAX_SWEEP_SETTINGS as MAX_SETTINGS
from crowdbench.scenario import ProtocolSpec, Scenario, from_dict

RESULTS_NAME = "results.jsonl"


class ResultsError(ValueError):
    """A results file is unreadable, torn beyond the last line, or mixes definitions."""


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

        def play(job: Job) -> list[dict[str, Any]] | _Fatal:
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
        problem = _malformed(rec)
        if problem:
            raise ResultsError(f"{path}: line {n}: malformed episode record: {problem}")
        records.append(rec)
    return records


_NUMBER = (int, float)
# what a record must hold, and of which types (bool is refused where an int is due)
RECORD_TYPES: dict[str, tuple[type, ...]] = {
    "suite": (str,),
    "scenario_hash": (str,),
    "planner": (str,),
    "seed": (int,),
    "episode": (int,),
    "outcome": (str,),
    "time": _NUMBER,
    "optimal_time": _NUMBER,
    "positions": (list,),
    "distances": (list,),
}
OPTIONAL_TYPES: dict[str, tuple[type, ...]] = {
    "robot": (int,),
    "planner_name": (str,),
    "planner_params": (dict,),
    "training": (str, type(None)),
    "training_run": (dict, type(None)),
    "reason": (str, type(None)),
    "code": (dict,),
}


def _malformed(rec: dict[str, Any]) -> str | None:
    """What is wrong with a record's fields (a hand-edited file), or None."""
    for key, types in (*RECORD_TYPES.items(), *OPTIONAL_TYPES.items()):
        if key not in rec:
            if key in RECORD_TYPES:
                return f"no {key!r}"
            continue
        value = rec[key]
        if isinstance(value, bool) or not isinstance(value, types):
            allowed = " or ".join(t.__name__ for t in types)
            return f"{key!r} is {type(value).__name__}, expected {allowed}"
    return None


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
        _write_manifest(out, scenario, {c.label: (s0, n_seeds, n_eps) for c in choices})
        _truncate_torn_tail(path)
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
    try:
        stream = (
            execute(scenario, choices, list(jobs), planner_timeout, address)
            if execute is not None
            else _execute(scenario, choices, jobs, workers, planner_timeout, close_fds=(fd,))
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
    jobs: Iterable[Job],
    workers: int,
    timeout: float | None,
    close_fds: Sequence[int] = (),
) -> Iterator[list[dict[str, Any]]]:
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


def _write_manifest(
    out: Path, scenario: Scenario, planned: dict[str, tuple[int, int, int]] | None = None
) -> None:
    """Keep every scenario definition a results file refers to, by hash, beside it.

    With it, the episodes each run asked for: ``planned[label]`` lists the
    ``(first seed, seeds, episodes)`` grids of the runs of that planner, which ``verify``
    checks the results for.
    """
    path = out / "scenarios.json"
    known: dict[str, Any] = {}
    if path.exists():
        try:
            known = json.loads(path.read_text())
            if not isinstance(known, dict):
                raise ValueError("not a mapping")
        except (ValueError, UnicodeDecodeError):
            raise ResultsError(f"{path}: unreadable scenario manifest") from None
    digest = scenario.digest()
    grids = known.get(digest, {}).get("planned", {}) if isinstance(known.get(digest), dict) else {}
    for label, grid in (planned or {}).items():
        if list(grid) not in grids.setdefault(label, []):
            grids[label].append(list(grid))
    known[digest] = {"definition": scenario.to_dict(), "code": code_version(), "planned": grids}
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(known, indent=1, sort_keys=True))
    os.replace(tmp, path)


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


def out_folder(out: str | Path, source: str = "--out") -> Path:
    """``out`` as a folder, created with its parents; :class:`ConfigError` if it cannot be."""
    if not str(out).strip():
        raise ConfigError(f"{source}: empty path (give a folder)")
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ConfigError(f"{source} {path}: exists and is not a folder") from None
    except NotADirectoryError:
        raise ConfigError(f"{source} {path}: lies under a file, not a folder") from None
    except OSError as exc:
        raise ConfigError(f"{source} {path}: cannot create it: {exc.strerror}") from None
    return path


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
        known = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError):
        raise ResultsError(f"{path}: unreadable scenario manifest") from None
    if not isinstance(known, dict) or not all(
        isinstance(v, dict) and isinstance(v.get("definition"), dict) for v in known.values()
    ):
        raise ResultsError(f"{path}: not a scenario manifest (hash -> {{definition: ...}})")
    return known


# every field a score is computed from (metrics.EpisodeRecord), and what names the row
COMPARED = (
    "outcome",
    "time",
    "optimal_time",
    "positions",
    "distances",
    "reason",
    "training",
    "training_run",
)


def verify(
    path: str | Path,
    *,
    sample: int = 20,
    rng_seed: int = 0,
    allow_import: Sequence[str] = (),
) -> tuple[int, list[str], dict[str, str]]:
    """Check a results file is complete and play a random sample of its episodes again.

    Returns ``(episodes replayed, one line per problem, code version now)``. Problems are a
    torn last line, an episode missing from a grid a run asked for (kept in
    ``scenarios.json``) or from the seeds x episodes rectangle the file covers, a robot's
    record missing or written twice, and a replayed episode whose record differs in any
    field a score reads (:data:`COMPARED`). The scenario is rebuilt from the definition kept
    beside the results (by hash), the planner from its recorded name and parameters; a
    ``"pkg.mod:Class"`` planner that is not registered is imported only if ``allow_import``
    names it (results are data, not a list of code to run).
    """
    path = Path(path)
    if path.is_dir():
        path = path / RESULTS_NAME
    problems: list[str] = []
    records = read_results(path, warn=problems.append)
    if not records:
        raise ResultsError(f"{path}: no episodes to verify")
    manifest = load_manifest(path.parent)
    episodes: dict[tuple, dict[int, list[dict]]] = {}
    for r in records:
        key = (r["scenario_hash"], r["planner"], r["seed"], r["episode"])
        episodes.setdefault(key, {}).setdefault(r["robot"], []).append(r)
    for digest in sorted({k[0] for k in episodes}):
        if digest not in manifest:
            raise ResultsError(f"{path}: scenario {digest} is not in scenarios.json beside it")
    problems += _completeness(episodes, manifest)
    keys = sorted(episodes, key=str)
    pick = np.random.default_rng(rng_seed).permutation(len(keys))[: max(1, sample)]
    groups: dict[tuple[str, str], list[tuple]] = {}
    for i in sorted(pick):
        groups.setdefault(keys[i][:2], []).append(keys[i])
    with registry.only_registered(allow_import):
        for (digest, label), chosen in groups.items():
            first = next(iter(episodes[chosen[0]].values()))[0]
            scenario = from_dict(manifest[digest]["definition"], f"{path} scenario {digest}")
            choice = PlannerChoice(first["planner_name"], dict(first["planner_params"]))
            resolve(choice.name)  # refuse an untrusted name here, before any worker starts
            jobs = [Job(0, int(seed), int(k)) for _, _, seed, k in chosen]
            again = _execute(scenario, [choice], jobs, 1, PLANNER_TIMEOUT)
            for new in again:
                head = new[0]
                robots = episodes[(digest, label, head["seed"], head["episode"])]
                for robot, old in sorted(robots.items()):
                    fresh = new[robot] if 0 <= robot < len(new) else {}
                    for field in COMPARED:
                        if old[0].get(field) != fresh.get(field):
                            problems.append(
                                f"{label} seed {head['seed']} episode {head['episode']} "
                                f"robot {robot}: {field} differs"
                            )
                            break
    return len(pick), problems, code_version()


def _completeness(
    episodes: dict[tuple, dict[int, list[dict]]], manifest: dict[str, Any]
) -> list[str]:
    """Episodes and robots missing or written twice (see :func:`verify`)."""
    problems = []
    by_row: dict[tuple[str, str], set[tuple[int, int]]] = {}
    for (digest, label, seed, k), robots in episodes.items():
        by_row.setdefault((digest, label), set()).add((seed, k))
        n_robots = len(manifest[digest]["definition"].get("robots", [])) or 1
        for robot, copies in sorted(robots.items()):
            if len(copies) > 1:
                problems.append(
                    f"{label} seed {seed} episode {k} robot {robot}: recorded {len(copies)} times"
                )
        missing_robots = sorted(set(range(n_robots)) - set(robots))
        if missing_robots:
            problems.append(f"{label} seed {seed} episode {k}: robots {missing_robots} missing")
    for (digest, label), have in sorted(by_row.items()):
        grids = manifest[digest].get("planned", {}).get(label)
        if grids:
            want = {
                (s, k) for s0, n_s, n_e in grids for s in range(s0, s0 + n_s) for k in range(n_e)
            }
        else:  # an older manifest: the rectangle of seeds x episodes the results span
            seeds = [s for s, _ in have]
            want = {
                (s, k)
                for s in range(min(seeds), max(seeds) + 1)
                for k in range(max(k for _, k in have) + 1)
            }
        missing = sorted(want - have)
        if missing:
            shown = ", ".join(f"{s}:{k}" for s, k in missing[:10])
            more = f" and {len(missing) - 10} more" if len(missing) > 10 else ""
            problems.append(
                f"{label}: {len(missing)} episodes missing (seed:episode {shown}{more})"
            )
    return problems
