"""Planner benchmarks: microseconds per agent-step of our planners beside their references.

Run ``python bench/planner_speed.py``. Each section runs identical scenes through our planner and
through the reference implementation in one process, prints the cost per agent-step of each
and their ratio, and says whether the trajectories are identical. Timings are the best of
``REPEATS`` runs of the whole episode.

* ``bench_orca``: :class:`crowdbench_planners.orca.ORCA` against RVO2 (``pyrvo``).
* ``bench_sfm``: the social force model (to be added).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from crowdbench.observation import observe, observe_batch
from crowdbench.planner import Planner, preferred_velocity

DT = 0.25  # s, control period
STEPS = 100  # steps per episode
REPEATS = 3  # the best of REPEATS episodes is reported
BATCH_WORLDS = 64  # worlds per batched call, as the training env sends them
BATCH_AGENTS = 21  # agents per world of the batch
SINGLE_SIZES = (5, 20, 100)


@dataclasses.dataclass
class World:
    """A jittered circle-crossing scene: positions, goals (m), radii (m), speed limits (m/s)."""

    position: np.ndarray
    goal: np.ndarray
    radius: np.ndarray
    v_max: np.ndarray


def circle_world(n: int, seed: int) -> World:
    """``n`` agents on a circle (radius grows with ``n``), each heading to the opposite side."""
    rng = np.random.default_rng(seed)
    ring = max(4.0, 0.15 * n)
    angle = np.arange(n) * 2.0 * np.pi / n
    position = ring * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    position += rng.uniform(-0.1, 0.1, (n, 2))
    goal = -position + rng.uniform(-0.1, 0.1, (n, 2))
    return World(
        position.astype(np.float32),
        goal.astype(np.float32),
        rng.uniform(0.25, 0.35, n).astype(np.float32),
        rng.uniform(0.9, 1.3, n).astype(np.float32),
    )


def run_planner(planner: Planner, worlds: list[World], steps: int) -> tuple[float, float, list]:
    """Step ``worlds`` with one batched ``act`` per step; return (observe s, act s, history).

    ``history`` holds the stacked positions (m) and velocities (m/s) after each step.

    Observation building (:func:`observe` for one world, :func:`observe_batch` for many) and
    ``act`` plus the integration ``p += v * dt`` are timed separately.
    """
    sensing = planner.sensing()
    w, n = len(worlds), worlds[0].position.shape[0]
    planner.reset(w * n, DT)
    pos = np.stack([world.position for world in worlds])  # (W, n, 2)
    vel = np.zeros_like(pos)
    heading = np.zeros(n, dtype=np.float32)
    observers = np.arange(n)
    sensing_range = np.full(n, sensing.range, dtype=np.float32)
    dt = np.float32(DT)
    goals = np.stack([wd.goal for wd in worlds])
    v_max = np.stack([wd.v_max for wd in worlds])
    radii = np.stack([wd.radius for wd in worlds])
    headings = np.zeros((w, n), dtype=np.float32)
    t_obs = t_act = 0.0
    history = []
    for _ in range(steps):
        t0 = time.perf_counter()
        if w == 1:
            wd = worlds[0]
            obs = observe(
                pos[0], vel[0], wd.goal, wd.v_max, heading, wd.radius,
                observers, sensing_range, sensing.max_neighbors,
            )  # fmt: skip
        else:  # every world in one compiled call, as the training VecEnv does
            obs = observe_batch(
                pos, vel, goals, v_max, headings, radii,
                observers, sensing_range, sensing.max_neighbors,
            )  # fmt: skip
        t1 = time.perf_counter()
        out = planner.act(obs)
        vel = out.reshape(w, n, 2)
        pos = pos + vel * dt  # RVO2's Agent::update, float32
        t2 = time.perf_counter()
        t_obs += t1 - t0
        t_act += t2 - t1
        history.append((pos.reshape(w * n, 2), out))
    return t_obs, t_act, history


def run_rvo2(worlds: list[World], steps: int, params: object) -> tuple[float, list]:
    """Step ``worlds`` in one RVO2 simulator each; return (seconds, history).

    Timed: the preferred velocities, the Python calls that set them, ``doStep`` and reading
    back every position and velocity.
    """
    import pyrvo

    p = params
    sims = []
    for wd in worlds:
        sim = pyrvo.RVOSimulator()
        sim.set_time_step(DT)
        for i in range(wd.position.shape[0]):
            sim.add_agent(
                wd.position[i].tolist(),
                p.neighbor_dist,
                p.max_neighbors,
                p.time_horizon,
                p.time_horizon_obst,
                float(wd.radius[i]),
                float(wd.v_max[i]),
                (0.0, 0.0),
            )
        sims.append(sim)
    n = worlds[0].position.shape[0]
    goal = np.concatenate([wd.goal for wd in worlds])
    v_max = np.concatenate([wd.v_max for wd in worlds])[:, None]
    pos = np.concatenate([wd.position for wd in worlds])
    agents = range(n)
    elapsed = 0.0
    history = []
    for _ in range(steps):
        t0 = time.perf_counter()
        pref = preferred_velocity({"goal": goal, "position": pos, "v_max": v_max}).tolist()
        rows: list = []
        vel_rows: list = []
        for w, sim in enumerate(sims):
            base = w * n
            for i in agents:
                sim.set_agent_pref_velocity(i, pref[base + i])
            sim.do_step()
            rows += [sim.get_agent_position(i).to_tuple() for i in agents]
            vel_rows += [sim.get_agent_velocity(i).to_tuple() for i in agents]
        pos = np.array(rows, dtype=np.float32)
        vel = np.array(vel_rows, dtype=np.float32)
        elapsed += time.perf_counter() - t0
        history.append((pos, vel))
    return elapsed, history


def bench_orca() -> bool:
    """Print ORCA's and RVO2's cost per agent-step; return whether all outputs were identical."""
    from crowdbench_planners.orca import ORCA

    planner = ORCA()
    cases = [(f"{BATCH_WORLDS} x {BATCH_AGENTS} batched", BATCH_WORLDS, BATCH_AGENTS)]
    cases += [(f"single {n}", 1, n) for n in SINGLE_SIZES]
    run_planner(planner, [circle_world(3, 0)], 2)  # load the compiled kernels
    print("ORCA (crowdbench_planners.orca) vs RVO2 (pyrvo), us per agent-step, best of", REPEATS)
    header = (
        f"{'scene':<18}{'agents':>7}{'observe':>9}{'act':>8}{'ours':>8}{'pyrvo':>8}"
        f"{'ratio':>8}{'act ratio':>11}  identical"
    )
    print(header)
    all_same = True
    for label, n_worlds, n_agents in cases:
        worlds = [circle_world(n_agents, seed) for seed in range(n_worlds)]
        agent_steps = n_worlds * n_agents * STEPS
        best_obs = best_act = best_total = best_rvo = np.inf
        same = True
        for _ in range(REPEATS):
            t_obs, t_act, ours = run_planner(planner, worlds, STEPS)
            t_rvo, ref = run_rvo2(worlds, STEPS, planner.params)
            best_obs = min(best_obs, t_obs)
            best_act = min(best_act, t_act)
            best_total = min(best_total, t_obs + t_act)
            best_rvo = min(best_rvo, t_rvo)
            same = same and all(
                np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
                for a, b in zip(ours, ref, strict=True)
            )
        all_same = all_same and same
        us = 1e6 / agent_steps
        print(
            f"{label:<18}{n_worlds * n_agents:>7}{best_obs * us:>9.3f}{best_act * us:>8.3f}"
            f"{best_total * us:>8.3f}{best_rvo * us:>8.3f}{best_rvo / best_total:>7.2f}x"
            f"{best_rvo / best_act:>10.1f}x  {'yes' if same else 'NO'}"
        )
    print(
        "observe: observe() for one world, observe_batch() for 64; act: ORCA.act + integration;"
        " ours = both; ratio = pyrvo / ours"
    )
    return all_same


def bench_sfm() -> bool:
    """Social force model against pysocialforce (cost only: the models differ, see the print)."""
    from sfm_bench import bench_sfm as run  # a sibling: a script's own folder is importable

    run()
    return True


def main() -> None:
    """Run every planner benchmark; exit with status 1 if an output differs from its reference."""
    ok = bench_orca()
    ok = bench_sfm() and ok
    if not ok:
        raise SystemExit("outputs differ from the reference implementation")


if __name__ == "__main__":
    main()
