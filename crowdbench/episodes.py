"""One episode, played one way: a planner under test, its sim, and the records it leaves.

:func:`build_sim` builds the planner and its :class:`~crowdbench.sim.CrowdSim`,
:func:`episode_record` plays episode ``k`` of seed ``s`` and returns one record a robot, and
:func:`failed_records` stands for an episode whose planner could not run. The suite runner's
process pool (:mod:`crowdbench.runner`) and the Ray backend (:mod:`crowdbench.ray_backend`)
both play episodes through these functions, and render's replay plays its episode again
through :func:`episode_record` too. Every record is made by :func:`robot_record` (with
:func:`crowdbench.results.new_record`, which owns the format); every call into planner code
runs under a ``watch`` (the pool's watchdog, or a deadline) and whatever it raises ends the
episode as ``planner_error``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import signal
import threading
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import numba.core.event
import numpy as np

from crowdbench import pool
from crowdbench.config import ConfigError
from crowdbench.planner import Planner
from crowdbench.planner_choice import PlannerChoice
from crowdbench.results import ROUND_DIGITS, ResultRecord, new_record
from crowdbench.scenario import Scenario
from crowdbench.sim import CrowdSim, PlannerError

MAX_WORKER_DEATHS = 2  # an episode whose worker dies this often is recorded as planner_error

PLANNER_TIMEOUT = 30.0  # s: a planner call that takes longer is a planner_error


@dataclasses.dataclass(frozen=True)
class Job:
    """One episode to play."""

    planner: int  # index into the run's planner list
    seed: int
    episode: int


@dataclasses.dataclass(frozen=True)
class Built:
    """A planner under test, the sim it drives, and what its records say it is."""

    sim: CrowdSim
    planner: Planner
    identity: dict[str, Any]  # planner_params, training, training_run


Watch = Callable[[], contextlib.AbstractContextManager[None]]


NOT_BUILT = "could not be built"
"""What the reason of a planner error says when the planner's constructor failed."""


def build_sim(scenario: Scenario, choice: PlannerChoice, watch: Watch = pool.watch) -> Built | str:
    """Build ``choice`` and its sim; the reason as a string when the planner's code fails.

    Every call into the planner's code (its constructor, ``sensing``, ``params_dict``) runs
    under ``watch``; whatever it raises, ``SystemExit`` and ``KeyboardInterrupt`` included, is
    the planner's failure. A failure of the scene itself (its crowd's planners) propagates.
    """
    try:
        with watch():
            planner = choice.build()
            planner.sensing()
            training, training_run = planner.provenance()
            identity = {
                "planner_params": planner.params_dict(),
                "training": training,
                "training_run": training_run,
            }
            json.dumps(identity)  # records are JSON: fail here, not in the parent's write
    except BaseException as exc:  # noqa: BLE001 - any failure of plugin code is the planner's
        return cut_reason(f"planner {choice.label} {NOT_BUILT}: {pool.describe(exc)}")
    try:
        sim = CrowdSim(scenario, robot_planner=planner)
    except Exception as exc:  # noqa: BLE001 - values that validate but do not build a scene
        message = f"{scenario.name}: the scene cannot be set up: {pool.describe(exc)}"
        raise ConfigError(message) from None
    return Built(sim, planner, identity)


def episode_record(
    built: Built,
    scenario: Scenario,
    choice: PlannerChoice,
    seed: int,
    k: int,
    code: dict[str, str] | None = None,
    watch: Watch = pool.watch,
    on_step: Callable[[CrowdSim], None] | None = None,
) -> list[ResultRecord]:
    """Play episode ``k`` of ``seed`` with ``built``'s planner driving the robots.

    One record a robot. Every call into planner code runs under ``watch`` (the pool's
    watchdog, or a deadline); whatever it raises ends the episode as ``planner_error``.
    ``on_step`` sees the sim after the reset and after every step (a replay draws the crowd
    from it); it only reads.
    """
    sim = built.sim
    try:
        sim.reset(seed, k, reset_planners=False)
    except ConfigError as exc:
        raise ConfigError(f"{scenario.name}: episode {k} of seed {seed}: {exc}") from None
    n_r = sim.n_robots
    episode = sim.episode
    assert episode is not None
    positions = [sim.positions[:n_r].copy()]
    distances: list[np.ndarray] = []
    reason = None
    if on_step is not None:
        on_step(sim)
    try:
        planner_call(lambda: reset_planners(sim), watch)
        while not sim.done:
            obs = sim.observations()
            desired = planner_call(lambda: sim.planned(obs), watch)  # noqa: B023 - called now
            res = sim.step(desired)
            positions.append(sim.positions[:n_r].copy())
            distances.append(np.where(res.was_active, res.d_human, np.nan))
            if on_step is not None:
                on_step(sim)
    except PlannerError as exc:
        reason = cut_reason(str(exc))
    pos = np.stack(positions, axis=1)  # (R, T+1, 2)
    dist = np.stack(distances, axis=1) if distances else np.zeros((n_r, 0))
    records = []
    for r in range(n_r):
        outcome = sim.robot_outcome[r] if reason is None else "planner_error"
        assert outcome is not None  # every robot has one once the episode is done
        # a robot's track ends when it is done: it no longer moves
        steps = int(np.sum(~np.isnan(dist[r]))) if reason is None else dist.shape[1]
        records.append(
            robot_record(
                scenario,
                choice,
                built.identity,
                code,
                seed,
                k,
                r,
                outcome=outcome,
                reason=reason,
                time=float(sim.robot_time[r]) if reason is None else sim.time,
                optimal_time=episode.optimal_time(r),  # its own start and goal (random?)
                positions=np.round(pos[r, : steps + 1], ROUND_DIGITS).tolist(),
                distances=[
                    None if not math.isfinite(d) else round(float(d), ROUND_DIGITS)
                    for d in dist[r, :steps]
                ],
            )
        )
    return records


MAX_REASON = 500  # characters of a planner error kept in its record


def cut_reason(text: str) -> str:
    """``text`` cut to :data:`MAX_REASON` characters: a planner error as its record keeps it."""
    return text if len(text) <= MAX_REASON else text[: MAX_REASON - 3] + "..."


def reset_planners(sim: CrowdSim) -> None:
    """``Planner.reset`` of every group, as ``CrowdSim.reset`` does, apart from episode setup."""
    for g in sim.groups:
        if g.planner is not None:
            g.planner.reset(len(g.rows), sim.dt)


T = TypeVar("T")


def planner_call(fn: Callable[[], T], watch: Watch) -> T:
    """``fn()`` under ``watch``; anything it raises, exits included, as a :class:`PlannerError`."""
    try:
        with watch():
            return fn()
    except PlannerError:
        raise
    except pool.CallTimeout as exc:
        raise PlannerError(str(exc)) from None
    except BaseException as exc:  # noqa: BLE001 - sys.exit, KeyboardInterrupt from a plugin
        raise PlannerError(f"a planner raised {pool.describe(exc)}") from None


class PlannerTimeout(Exception):
    """A planner call ran past the per-call time limit."""


@contextlib.contextmanager
def deadline(seconds: float | None) -> Iterator[None]:
    """Raise :class:`PlannerTimeout` inside the block after ``seconds`` (main thread only).

    The in-process limit of a Ray task, whose parent cannot kill it; the local pool's children
    are timed by their parent instead (:func:`crowdbench.pool.watch`). As there, the time numba
    spends compiling inside the block is not counted (:class:`_AlarmHeldWhileCompiling`).
    """
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum: int, frame: Any) -> None:
        raise PlannerTimeout(pool.timeout_reason(seconds))

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        with numba.core.event.install_listener("numba:compile", _AlarmHeldWhileCompiling()):
            yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


class _AlarmHeldWhileCompiling(pool.OutermostCompile):
    """Stops a :func:`deadline`'s alarm while numba compiles, then sets it for the time left."""

    def __init__(self) -> None:
        super().__init__()
        self.left = 0.0  # s: what the alarm had left when the compile began

    def began(self) -> None:
        self.left, _ = signal.setitimer(signal.ITIMER_REAL, 0)

    def ended(self) -> None:
        if self.left > 0:
            signal.setitimer(signal.ITIMER_REAL, self.left)


def robot_record(
    scenario: Scenario,
    choice: PlannerChoice,
    identity: dict[str, Any],
    code: dict[str, str] | None,
    seed: int,
    k: int,
    robot: int,
    *,
    outcome: str,
    reason: str | None,
    time: float,
    optimal_time: float,
    positions: list[list[float]],
    distances: list[float | None],
) -> ResultRecord:
    """Robot ``robot``'s record of episode ``k`` of ``seed``: which episode, what played it.

    ``identity`` is what the planner says it is (:attr:`Built.identity`: its parameters and
    training); an episode whose planner never reported it has its choice's parameters only.
    """
    return new_record(
        suite=scenario.name,
        scenario_hash=scenario.digest(),
        planner=choice.label,
        planner_name=choice.name,
        planner_params=identity["planner_params"],
        code=code or {},
        seed=seed,
        episode=k,
        robot=robot,
        training=identity.get("training"),
        training_run=identity.get("training_run"),
        outcome=outcome,
        reason=reason,
        time=time,
        optimal_time=optimal_time,
        positions=positions,
        distances=distances,
    )


def identity_of(record: ResultRecord) -> dict[str, Any]:
    """What a record says its planner is, as :attr:`Built.identity` holds it."""
    return {
        "planner_params": record.get("planner_params"),
        "training": record["training"],
        "training_run": record["training_run"],
    }


def failed_records(
    scenario: Scenario,
    choice: PlannerChoice,
    job: Job,
    code: dict[str, str],
    reason: str,
    identity: dict[str, Any] | None = None,
) -> list[ResultRecord]:
    """``planner_error`` records of an episode that left no track.

    ``identity`` is what the planner's worker said the planner is (its parameters, training),
    when it got that far; the records then join the planner's others on a leaderboard.
    """
    ident = identity or {"planner_params": dict(choice.params)}
    episode = scenario.episode(job.seed, job.episode)  # the robots' ends, drawn or fixed
    return [
        robot_record(
            scenario,
            choice,
            ident,
            code,
            job.seed,
            job.episode,
            r,
            outcome="planner_error",
            reason=cut_reason(reason),
            time=0.0,
            optimal_time=episode.optimal_time(r),
            positions=[episode.positions[r].tolist()],
            distances=[],
        )
        for r in range(scenario.n_robots)
    ]
