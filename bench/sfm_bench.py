"""Cost of our social force planner against pysocialforce's Simulator, per agent-step.

Run ``python bench/sfm_bench.py``; ``bench_sfm()`` is also called from ``bench/planner_speed.py``.

Both sides start from the same circle-crossing scenes (same agent count, positions, goals and
initial velocities, 1 m/s toward the antipodal goal) and advance ``STEPS`` control steps of
``DT``; the figure is the best of ``REPEATS`` runs. "ours step" is what the environment pays
per step for SFM agents: :func:`crowdbench.observation.observe` (sensing), ``act`` and
``p += v dt``; "ours act" is ``act`` alone. pysocialforce's ``Simulator.step`` does all of
that itself (all pairs, no sensing range). The models differ: pysocialforce implements the
extended social force model (Moussaid et al. 2010 agent force, plus its own obstacle and
group terms; groups are off here), ours Helbing & Molnar 1995, so trajectories differ and
only the costs are compared.
"""

from __future__ import annotations

import contextlib
import logging
import os
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from crowdbench.observation import observe
from crowdbench_planners.social_force import SocialForce

DT = 0.25  # s: the control step (docs/definitions.md §1), also pysocialforce's step_width
STEPS = 40  # control steps per timed run (10 s of simulated time)
REPEATS = 3  # timed runs per case; the best is reported
RADIUS = 0.3  # m: every disc of docs/definitions.md §1
SCENES = (  # (label, scenes in the batch, agents per scene, circle radius in m)
    ("64 x 21 batched", 64, 21, 6.0),
    ("single 5", 1, 5, 4.0),
    ("single 20", 1, 20, 6.0),
    ("single 100", 1, 100, 16.0),
)
PSF_CONFIG = f"""
step_width = {DT}
agent_radius = {RADIUS}
[scene]
enable_group = false
"""  # PedState reads step_width at the top level; groups off (no groups in these scenes)


def circle_crossing(n: int, radius: float, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    """Start positions on a circle (jittered angles), antipodal goals, 1 m/s toward them."""
    angle = 2 * np.pi * (np.arange(n) + rng.uniform(-0.2, 0.2, n)) / n
    pos = radius * np.stack((np.cos(angle), np.sin(angle)), axis=1)
    goal = -pos
    vel = -pos / radius  # unit speed toward the goal: pysocialforce's speed cap is 1.3 x this
    return pos, vel, goal


class _OurScenes:
    """A batch of worlds stepped as the environment will: observe each, one act, integrate."""

    def __init__(self, scenes: list[tuple[np.ndarray, ...]]) -> None:
        self.planner = SocialForce()
        self.sensing = self.planner.sensing()
        self.state = [(p.copy(), v.copy(), g) for p, v, g in scenes]
        self.sizes = np.cumsum([p.shape[0] for p, _, _ in scenes])[:-1]
        self.planner.reset(sum(p.shape[0] for p, _, _ in scenes), DT)
        self.act_time = 0.0

    def step(self) -> None:
        per_world = []
        for pos, vel, goal in self.state:
            n = pos.shape[0]
            per_world.append(
                observe(
                    pos,
                    vel,
                    goal,
                    np.ones(n),
                    np.zeros(n),
                    np.full(n, RADIUS),
                    np.arange(n),
                    np.full(n, self.sensing.range),
                    self.sensing.max_neighbors,
                )
            )
        obs = {k: np.concatenate([o[k] for o in per_world]) for k in per_world[0]}
        t0 = time.perf_counter()
        v = self.planner.act(obs).astype(np.float64)
        self.act_time += time.perf_counter() - t0
        for (pos, vel, _), v_world in zip(self.state, np.split(v, self.sizes), strict=True):
            pos += v_world * DT
            vel[:] = v_world


@contextlib.contextmanager
def _pysocialforce() -> Iterator[tuple[Any, str]]:
    """Import pysocialforce quietly and give a config file for it; yields (module, path).

    Importing it sets the root logger to DEBUG with a console handler (numba's compiler
    then logs every pass, matplotlib its start-up) and opens ``file.log`` in the working
    directory; logging is muted during the import, which runs in a temporary directory, and
    the root logger is restored after it.
    """
    root = logging.getLogger()
    level, handlers = root.level, list(root.handlers)
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        logging.disable(logging.CRITICAL)
        try:
            import pysocialforce
        finally:
            logging.disable(logging.NOTSET)
            os.chdir(cwd)
            for handler in root.handlers[:]:
                if handler not in handlers:
                    root.removeHandler(handler)
                    handler.close()
            root.setLevel(level)
        config = Path(tmp) / "sfm_bench.toml"
        config.write_text(PSF_CONFIG)
        yield pysocialforce, str(config)


def _best(run: Callable[[], float]) -> float:
    return min(run() for _ in range(REPEATS))


def bench_sfm(seed: int = 0) -> list[dict[str, float | str]]:
    """Print and return microseconds per agent-step of our SFM and of pysocialforce."""
    rng = np.random.default_rng(seed)
    cases = [
        (label, [circle_crossing(n, radius, rng) for _ in range(worlds)])
        for label, worlds, n, radius in SCENES
    ]
    rows: list[dict[str, float | str]] = []

    def ours(scenes: list[tuple[np.ndarray, ...]]) -> tuple[float, float]:
        sim = _OurScenes(scenes)
        sim.step()  # warm-up: numba's compiled observe, numpy's first calls
        sim.act_time = 0.0
        t0 = time.perf_counter()
        for _ in range(STEPS):
            sim.step()
        return time.perf_counter() - t0, sim.act_time

    def reference(scenes: list[tuple[np.ndarray, ...]]) -> float:
        with np.errstate(divide="ignore", invalid="ignore"):  # its 0/0 speed-cap guard
            sims = [psf.Simulator(np.hstack((p, v, g)), config_file=config) for p, v, g in scenes]
            for sim in sims:
                sim.step()  # warm-up: its numba functions compile on the first call
            t0 = time.perf_counter()
            for _ in range(STEPS):
                for sim in sims:
                    sim.step()
            return time.perf_counter() - t0

    print(
        f"SFM cost, microseconds per agent-step (best of {REPEATS} runs of {STEPS} steps, "
        f"dt = {DT} s, circle crossing)"
    )
    print(
        f"{'scene':<16} {'agents':>6} {'ours act':>9} {'ours step':>10} "
        f"{'pysocialforce':>14} {'psf/ours step':>14} {'psf/ours act':>13}"
    )
    with contextlib.ExitStack() as stack:
        try:
            psf, config = stack.enter_context(_pysocialforce())
            psf_error = ""
        except Exception as exc:  # noqa: BLE001 - report why the reference cannot run
            psf, config, psf_error = None, "", f"{type(exc).__name__}: {exc}"
        for label, scenes in cases:
            agent_steps = STEPS * sum(p.shape[0] for p, _, _ in scenes)
            runs = [ours(scenes) for _ in range(REPEATS)]
            step_us = min(r[0] for r in runs) / agent_steps * 1e6
            act_us = min(r[1] for r in runs) / agent_steps * 1e6
            row: dict[str, float | str] = {
                "scene": label,
                "agents": agent_steps // STEPS,
                "ours_act_us": act_us,
                "ours_step_us": step_us,
            }
            text = f"{label:<16} {agent_steps // STEPS:>6} {act_us:>9.2f} {step_us:>10.2f} "
            if psf is not None:
                psf_us = _best(lambda scenes=scenes: reference(scenes)) / agent_steps * 1e6
                row |= {
                    "pysocialforce_us": psf_us,
                    "ratio_step": psf_us / step_us,
                    "ratio_act": psf_us / act_us,
                }
                text += f"{psf_us:>14.2f} {psf_us / step_us:>13.1f}x {psf_us / act_us:>12.1f}x"
            else:
                text += f"{'n/a':>14} {'n/a':>14} {'n/a':>13}"
            print(text)
            rows.append(row)
    if psf is None:
        print(f"pysocialforce could not run: {psf_error}")
    else:
        print(
            f"pysocialforce {psf.__version__}: Simulator.step, one Simulator per scene (it has no "
            "batching), all pairs, groups off. It runs the extended social force model "
            "(Moussaid et al. 2010), ours Helbing & Molnar 1995: the outputs differ, only the "
            "cost is compared. 'ours step' = observe + act + p += v dt; 'ours act' = act alone."
        )
    return rows


if __name__ == "__main__":
    bench_sfm()
