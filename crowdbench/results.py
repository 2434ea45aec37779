"""The results file: one typed, versioned record per robot and episode, as JSON lines.

A run appends to ``OUT/results.jsonl`` one :class:`ResultRecord` per robot of every episode
played, and keeps beside it, in ``OUT/scenarios.json``, every scenario definition the records
refer to by hash, with the grids of episodes each run asked for (the manifest). This module is
the only one that builds a record (:func:`new_record`), turns records into lines
(:func:`record_lines`) and reads lines back into records (:func:`read_results`), so that the
format, its version (:data:`FORMAT_VERSION`) and the checks of a hand-edited file live in one
place (docs/definitions.md §8).

A record is a :class:`~typing.TypedDict`: plain JSON data that a child process or a Ray task
sends back as it is and that scripts may index by key, with the keys and their types declared
once here. Files are data: JSON only, never executed nor unpickled.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, NotRequired, TypedDict, cast

from crowdbench.provenance import code_version

if TYPE_CHECKING:
    from crowdbench.scenario import Scenario

RESULTS_NAME = "results.jsonl"
MANIFEST_NAME = "scenarios.json"

FORMAT_VERSION = 1
"""Version of a record's fields; every crowdbench so far has written 1. A reader refuses a
record of a later version, whose fields it may misread."""

ROUND_DIGITS = 5  # positions and distances are stored to 10 micrometres


class ResultsError(ValueError):
    """A results file is unreadable, torn beyond the last line, or mixes definitions."""


class ResultRecord(TypedDict):
    """One robot's episode, as one line of ``results.jsonl`` (keys in the order written).

    ``planner_name`` and ``planner_params`` (what a replay rebuilds the planner from) may be
    missing from the records of very old files; :func:`read_results` gives every other key,
    filling those that old files may lack with their defaults (:data:`OPTIONAL_DEFAULTS`).
    """

    kind: Literal["episode"]
    format: int  # FORMAT_VERSION of the writer
    suite: str
    scenario_hash: str  # Scenario.digest(): the scene's definition, kept in the manifest
    planner: str  # the row's label: name, plus the parameters given
    planner_name: NotRequired[str]  # registered name or "pkg.mod:Class"
    planner_params: NotRequired[dict[str, Any]]  # every parameter, defaults included
    code: dict[str, str]  # provenance.code_version() of the run
    seed: int
    episode: int
    robot: int
    training: str | None  # the suite a learned planner was trained on
    training_run: dict[str, Any] | None  # its model, steps, ...
    outcome: str  # success / collision / timeout / planner_error
    reason: str | None  # a planner error's reason
    time: float  # s: when the robot was done, or the episode stopped
    optimal_time: float  # s: straight start-goal distance over v_max (T*)
    positions: list[list[float]]  # (N + 1, 2) m: the robot's track, to ROUND_DIGITS
    distances: list[float | None]  # (N,) m: to the nearest human each step; None: none sensed


def new_record(
    *,
    suite: str,
    scenario_hash: str,
    planner: str,
    planner_name: str,
    planner_params: dict[str, Any],
    code: dict[str, str],
    seed: int,
    episode: int,
    robot: int,
    training: str | None,
    training_run: dict[str, Any] | None,
    outcome: str,
    reason: str | None,
    time: float,
    optimal_time: float,
    positions: list[list[float]],
    distances: list[float | None],
) -> ResultRecord:
    """A record of the current :data:`FORMAT_VERSION`: the one place a record is made."""
    return {
        "kind": "episode",
        "format": FORMAT_VERSION,
        "suite": suite,
        "scenario_hash": scenario_hash,
        "planner": planner,
        "planner_name": planner_name,
        "planner_params": planner_params,
        "code": code,
        "seed": seed,
        "episode": episode,
        "robot": robot,
        "training": training,
        "training_run": training_run,
        "outcome": outcome,
        "reason": reason,
        "time": time,
        "optimal_time": optimal_time,
        "positions": positions,
        "distances": distances,
    }


def record_lines(records: Iterable[ResultRecord]) -> bytes:
    """``records`` as whole JSON lines, compact, ready for one append."""
    return b"".join(json.dumps(r, separators=(",", ":")).encode() + b"\n" for r in records)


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
    "format": (int,),
    "robot": (int,),
    "planner_name": (str,),
    "planner_params": (dict,),
    "training": (str, type(None)),
    "training_run": (dict, type(None)),
    "reason": (str, type(None)),
    "code": (dict,),
}
# what a record that lacks an optional key (an older file's) reads as
OPTIONAL_DEFAULTS: dict[str, Callable[[], Any]] = {
    "format": lambda: FORMAT_VERSION,
    "robot": lambda: 0,
    "training": lambda: None,
    "training_run": lambda: None,
    "reason": lambda: None,
    "code": dict,
}


def read_results(path: Path, *, warn: Callable[[str], Any] | None = None) -> list[ResultRecord]:
    """Every record of a results file; a torn last line is skipped (and reported via ``warn``).

    A record that lacks an optional key (:data:`OPTIONAL_DEFAULTS`) gets its default. Raises
    :class:`ResultsError` for a malformed line anywhere but at the end, and for a record of a
    later format than :data:`FORMAT_VERSION`.
    """
    records: list[ResultRecord] = []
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
        for key, default in OPTIONAL_DEFAULTS.items():
            if key not in rec:
                rec[key] = default()
        records.append(cast(ResultRecord, rec))
    return records


def _malformed(rec: dict[str, Any]) -> str | None:
    """What is wrong with a record's fields (a hand-edited file, a newer format), or None."""
    for key, types in (*RECORD_TYPES.items(), *OPTIONAL_TYPES.items()):
        if key not in rec:
            if key in RECORD_TYPES:
                return f"no {key!r}"
            continue
        value = rec[key]
        if isinstance(value, bool) or not isinstance(value, types):
            allowed = " or ".join(t.__name__ for t in types)
            return f"{key!r} is {type(value).__name__}, expected {allowed}"
    if rec.get("format", FORMAT_VERSION) > FORMAT_VERSION:
        return (
            f"format {rec['format']}: written by a later crowdbench (this one reads format "
            f"{FORMAT_VERSION} and earlier)"
        )
    return None


def truncate_torn_tail(path: Path) -> None:
    """Drop a torn last line so that appending starts on a fresh line."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        with path.open("r+b") as fh:
            fh.truncate(cut)


def done_keys(records: Iterable[ResultRecord], digest: str) -> set[tuple[str, int, int]]:
    """``(planner label, seed, episode)`` already in the results for scenario ``digest``."""
    return {
        (r["planner"], int(r["seed"]), int(r["episode"]))
        for r in records
        if r.get("scenario_hash") == digest
    }


def write_manifest(
    out: Path, scenario: Scenario, planned: dict[str, tuple[int, int, int]] | None = None
) -> None:
    """Keep every scenario definition a results file refers to, by hash, beside it.

    With it, the episodes each run asked for: ``planned[label]`` lists the
    ``(first seed, seeds, episodes)`` grids of the runs of that planner, which ``verify``
    checks the results for.
    """
    path = out / MANIFEST_NAME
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


def load_manifest(folder: Path) -> dict[str, Any]:
    """The scenario definitions (by hash) written beside a results file."""
    path = folder / MANIFEST_NAME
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


def in_protocol(
    first_seed: int, seeds: int, episodes: int, planner: str | None = None
) -> Callable[[ResultRecord], bool]:
    """A test of whether a record is one of ``seeds`` x ``episodes`` from ``first_seed`` on.

    ``planner``: only that label's records. A results file may hold more, from a longer run.
    """

    def keep(record: ResultRecord) -> bool:
        return (
            (planner is None or record["planner"] == planner)
            and first_seed <= record["seed"] < first_seed + seeds
            and record["episode"] < episodes
        )

    return keep


def unique_records(records: Iterable[ResultRecord]) -> list[ResultRecord]:
    """One record per suite, planner, seed, episode and robot: the last one read.

    As a board counts them: a resumed run, or two runs into one folder, may have written a
    line twice. The records come in the order their kept lines were read.
    """
    unique: dict[tuple[str, str, int, int, int], ResultRecord] = {}
    for r in records:
        key = (r["suite"], r["planner"], int(r["seed"]), int(r["episode"]), int(r.get("robot", 0)))
        unique.pop(key, None)
        unique[key] = r
    return list(unique.values())


def collect(
    paths: Iterable[str | Path], warn: Callable[[str], Any] | None = None
) -> tuple[list[ResultRecord], dict[str, Any]]:
    """Read every results file under ``paths`` (files or folders) and their manifests."""
    records: list[ResultRecord] = []
    manifest: dict[str, Any] = {}
    files: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(p.rglob(RESULTS_NAME))
            if not found:
                raise ResultsError(f"{p}: no {RESULTS_NAME} below this folder")
            files.extend(found)
        elif p.exists():
            files.append(p)
        else:
            raise ResultsError(f"{p}: no such results file or folder")
    for f in files:
        records.extend(read_results(f, warn=warn))
        manifest.update(load_manifest(f.parent))
    return records, manifest
