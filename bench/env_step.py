"""Environment throughput: env steps/s of the high-density scene, beside navground.

Run ``python bench/env_step.py`` (about 20-60 s). The scene is ``high_density``: a pymunk
world, 20 ORCA humans and one robot driven by ``make_planner("orca")``, every agent observed
each step. Three ways of stepping it are timed:

* ``single``: one :class:`crowdbench.sim.CrowdSim` (a :class:`crowdbench.batch.CrowdBatch` of
  one world), ``observations`` + ``planned`` + ``step``: one observation call, one call per
  planner group (the robot's, the crowd's), one compiled world step and one compiled pass of
  events and bookkeeping;
* ``batch``: a ``CrowdBatch`` of ``BATCH`` worlds stepped by :func:`crowdbench.sim.step_many`,
  as the training VecEnv steps its worlds: one observation call and one ORCA call per group
  for the whole batch, every world's arrays already stacked in the batch's own;
* ``pettingzoo``: the ``parallel_env`` loop over that one-world batch, the robot's action
  from ORCA on its observation (the env adds the agent names, each agent's own copy of its
  observation, the action checks and the infos).

navground (``navground.sim``, C++) runs ORCA on the same circle scene: 21 discs of radius 0.3 m
on a 6 m circle, 1 m/s, neighbours within 10 m (at most 10), 5 s horizons, ``DT`` 0.25 s, each
agent looping between its start and the antipodal point (our crowd's continuous flow keeps it
moving too), ``world.run`` for as many steps per world as ours. Its figure is per world; the
ratio is ours / navground's steps/s, world for world.

Every case runs ``REPEATS`` times, the cases interleaved, and the best run is reported. The
rates come from this thread's CPU time, which a busy shared machine disturbs far less than the
wall clock (printed beside it); everything runs in this one thread, navground's C++ loop too.
An episode of ours ends when the robot arrives or collides (about 20 steps here), and the sim
is then reset (a new scene, a fresh pymunk space): resets are timed apart, not in steps/s.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from crowdbench.env import parallel_env
from crowdbench.registry import make_planner
from crowdbench.scenario import resolve_scenario
from crowdbench.sim import CrowdBatch, CrowdSim, step_many, worlds_of

SCENARIO = "high_density"
DT = 0.25  # s: the control step (docs/definitions.md §1)
AGENTS = 21  # the robot and 20 humans
BATCH = 64  # worlds of the batched run, as the training VecEnv steps them
STEPS_SINGLE = 1000  # control steps of a timed single-world run
STEPS_BATCH = 100  # control steps of a timed batched run (x BATCH world-steps)
REPEATS = 5  # timed runs per case; the best is reported
RING = 6.0  # m: the high-density circle
RADIUS = 0.3  # m
SPEED = 1.0  # m/s


class _Timer:
    """Seconds spent stepping (wall clock and this thread's CPU time), resetting, and steps."""

    def __init__(self) -> None:
        self.step = 0.0
        self.cpu = 0.0
        self.reset = 0.0
        self.steps = 0
        self.resets = 0
        self._t0 = self._c0 = 0.0

    def start(self) -> None:
        """Start timing a stretch of stepping."""
        self._t0 = time.perf_counter()
        self._c0 = time.thread_time()

    def stop(self, steps: int) -> None:
        """End the stretch: ``steps`` world-steps were taken."""
        self.step += time.perf_counter() - self._t0
        self.cpu += time.thread_time() - self._c0
        self.steps += steps


def _reset_done(sims: list[CrowdSim], episode: list[int], timer: _Timer) -> None:
    t0 = time.perf_counter()
    for b, sim in enumerate(sims):
        if sim.done:
            episode[b] += 1
            sim.reset(b, episode[b])
            timer.resets += 1
    timer.reset += time.perf_counter() - t0


def run_single(steps: int) -> _Timer:
    """One CrowdSim stepped ``steps`` times, reset whenever its episode ends."""
    sim = CrowdSim(resolve_scenario(SCENARIO), robot_planner=make_planner("orca"))
    sim.reset(0, 0)
    timer, episode = _Timer(), [0]
    for _ in range(steps):
        timer.start()
        sim.step(sim.planned(sim.observations()))
        timer.stop(1)
        _reset_done([sim], episode, timer)
    return timer


def run_batch(steps: int) -> _Timer:
    """A ``CrowdBatch`` of ``BATCH`` worlds stepped by ``step_many``, each reset when it ends."""
    spec = resolve_scenario(SCENARIO)
    batch = CrowdBatch(spec, BATCH, robot_planner=make_planner("orca"))  # ORCA is stateless
    sims = worlds_of(batch)
    for b, sim in enumerate(sims):
        sim.reset(b, 0)
    timer, episode = _Timer(), [0] * BATCH
    for _ in range(steps):
        timer.start()
        step_many(sims)
        timer.stop(BATCH)
        _reset_done(sims, episode, timer)
    return timer


def run_pettingzoo(steps: int) -> _Timer:
    """The ``parallel_env`` loop: the robot's action is ORCA's on its observation."""
    env = parallel_env(SCENARIO, seed=0)
    robot = make_planner("orca")
    robot.reset(1, DT)
    obs, _ = env.reset()
    timer = _Timer()
    for _ in range(steps):
        timer.start()
        actions = {
            name: robot.act({k: v[None] for k, v in obs[name].items()})[0] for name in env.agents
        }
        obs, *_ = env.step(actions)
        timer.stop(1)
        if not env.agents:
            t0 = time.perf_counter()
            obs, _ = env.reset()
            timer.reset += time.perf_counter() - t0
            timer.resets += 1
    return timer


def navground_world(seed: int) -> object:
    """navground's version of the scene: ORCA discs crossing a circle, looping."""
    import navground.core as core
    import navground.sim as ngsim

    rng = np.random.default_rng(seed)
    angle = 2.0 * np.pi * (np.arange(AGENTS) + rng.uniform(-0.2, 0.2, AGENTS)) / AGENTS
    start = RING * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    world = ngsim.World()
    for p in start:
        agent = ngsim.Agent(radius=RADIUS, control_period=DT)
        agent.kinematics = core.Kinematics.make_type("Omni")
        agent.kinematics.max_speed = SPEED
        behavior = core.Behavior.make_type("ORCA")
        behavior.optimal_speed = SPEED
        behavior.horizon = 10.0  # m: RVO2's neighbour distance (ORCAParams.neighbor_dist)
        behavior.time_horizon = 5.0
        behavior.static_time_horizon = 5.0
        behavior.max_number_of_neighbors = 10
        behavior.safety_margin = 0.0
        agent.behavior = behavior
        agent.state_estimation = ngsim.state_estimations.BoundedStateEstimation(range=10.0)
        agent.task = ngsim.tasks.WaypointsTask(
            waypoints=[(-p).tolist(), p.tolist()], loop=True, tolerance=RADIUS
        )
        agent.position = p.tolist()
        world.add_agent(agent)
    return world


def run_navground(worlds: int, steps: int) -> _Timer:
    """``worlds`` navground worlds, each ``world.run(steps, DT)`` (the loop runs in C++)."""
    timer = _Timer()
    for seed in range(worlds):
        world = navground_world(seed)
        timer.start()
        world.run(steps, DT)
        timer.stop(steps)
    return timer


def best_of(runs: dict[str, Callable[[], _Timer]]) -> dict[str, _Timer]:
    """The fastest of ``REPEATS`` runs of each case (by CPU time), the cases interleaved.

    Interleaving spreads the noise of a shared machine over every case alike.
    """
    out: dict[str, _Timer] = {}
    for _ in range(REPEATS):
        for name, run in runs.items():
            t = run()
            if name not in out or t.cpu / t.steps < out[name].cpu / out[name].steps:
                out[name] = t
    return out


def main() -> None:
    """Print steps/s of each way of stepping the scene and the ratio to navground."""
    run_single(30)  # warm up: numba loads its compiled kernels
    run_batch(2)
    run_pettingzoo(30)
    runs: dict[str, Callable[[], _Timer]] = {
        "single": lambda: run_single(STEPS_SINGLE),
        "batch": lambda: run_batch(STEPS_BATCH),
        "pettingzoo": lambda: run_pettingzoo(STEPS_SINGLE),
    }
    try:
        import navground.sim  # noqa: F401
    except ImportError as exc:
        why = f"navground not available ({exc})"
    else:
        runs["navground single"] = lambda: run_navground(1, STEPS_SINGLE)
        runs["navground batch"] = lambda: run_navground(BATCH, STEPS_BATCH)
        why = ""
    results = best_of(runs)
    print(
        f"{SCENARIO}: {AGENTS} agents (20 ORCA humans, ORCA robot), best of {REPEATS}; "
        "steps/s from CPU time (wall clock in brackets)"
    )
    print(
        f"{'run':<14}{'env steps/s':>20}{'agent-steps/s':>15}{'us/step':>9}"
        f"{'navground':>11}{'ratio':>7}  reset"
    )
    for label in ("single", "batch", "pettingzoo"):
        t = results[label]
        rate, wall = t.steps / t.cpu, t.steps / t.step
        ng = results.get("navground batch" if label == "batch" else "navground single")
        ng_rate = (
            f"{ng.steps / ng.cpu:>11.0f}{rate / (ng.steps / ng.cpu):>6.2f}x"
            if ng
            else f"{'-':>11}{'-':>7}"
        )
        reset = f"  {1e3 * t.reset / t.resets:.2f} ms" if t.resets else ""
        name = f"batch x{BATCH}" if label == "batch" else label
        print(
            f"{name:<14}{rate:>10.0f} ({wall:>7.0f}){rate * AGENTS:>15.0f}{1e6 / rate:>9.1f}"
            f"{ng_rate}{reset}"
        )
    if why:
        print(why)
    print(
        "steps/s: world-steps per second (a batch step of 64 worlds counts 64); navground: the"
        " same per world (world.run, C++); ratio = ours / navground; reset: one episode's"
        " reset (a new scene and pymunk space), not in steps/s"
    )


if __name__ == "__main__":
    main()
