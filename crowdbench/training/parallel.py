"""Data-parallel training on CPU cores: ``processes: P`` in a training config.

A run of ``num_envs`` worlds trains in ``P`` processes: process ``r`` (its *rank*) steps the
run's worlds ``r * B / P`` to ``(r + 1) * B / P - 1`` (a slice of :class:`CrowdVecEnv`, which
plays the episodes those worlds play in one process) and keeps a whole copy of the model. Each
PPO mini-batch is then a slice of every process's rollouts: each computes the gradients of its
slice, and the processes average them before the optimizer's step. That is rsl-rl's own
multi-GPU path (``PPO.reduce_parameters``, the KL ``all_reduce`` of its adaptive schedule, the
rate broadcast from rank 0), run over ``torch.distributed``'s ``gloo`` backend on CPU, which
rsl-rl's runner does not set up (it asks NCCL and CUDA): :class:`Group` and
:meth:`crowdbench.training.rsl.CrowdRunner._configure_multi_gpu` do.

What stays as in one process:

* the averaged gradient of a mini-batch is the mean over the same number of robot-steps, so
  PPO's update is the same algorithm (the mini-batches draw their worlds within each process,
  and the floating-point sums run in another order, so a run is not bit-identical to a
  one-process run of the same config; ``processes: 1`` is unchanged);
* the weights and the optimizer's state are the same in every process: rank 0's are broadcast
  when learning starts, and every process applies the same averaged gradients;
* checkpoints and the progress log are the whole run's: rank 0 writes them, with the episodes
  and reward terms of every process gathered, and the env state of every world (so a run may
  resume with another ``processes``);
* a signal to rank 0 stops every process after the same iteration.

What differs: each rank ``r > 0`` samples its actions from its own torch seed
(:func:`seed_rank`), and the losses in the progress log are rank 0's mini-batches'.

Rank 0 is the process that ran ``crowdbench train``; it starts ranks 1 .. P-1 itself
(:func:`start_workers`, ``multiprocessing``'s ``spawn``) and meets them through a file store in
a temporary folder. A worker that fails ends the run with its error.
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import multiprocessing
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist

from crowdbench.config import ConfigError

TIMEOUT_S = 600  # a collective waits this long for a process that is gone (s)


class ParallelError(RuntimeError):
    """A process of a data-parallel run failed, or did not end (the message says which)."""


@dataclasses.dataclass(frozen=True)
class Group:
    """A process's place in a run: ``rank`` of ``size`` processes (``size`` 1: alone)."""

    rank: int = 0
    size: int = 1

    @property
    def lead(self) -> bool:
        """Whether this process writes the run's files (rank 0)."""
        return self.rank == 0

    def worlds(self, num_envs: int) -> tuple[int, int]:
        """``(first, count)``: the run's worlds this process steps, of ``num_envs``."""
        count = num_envs // self.size
        return self.rank * count, count


SOLO = Group()


def check_split(num_envs: int, processes: int, mini_batches: int) -> None:
    """Raise :class:`ConfigError` unless ``num_envs`` splits into processes, then mini-batches."""
    if num_envs % processes:
        raise ConfigError(
            f"num_envs {num_envs} is not a multiple of processes {processes} "
            "(each process steps as many worlds)"
        )
    if (num_envs // processes) % mini_batches:
        raise ConfigError(
            f"num_envs {num_envs} / processes {processes} = {num_envs // processes} worlds per "
            f"process is not a multiple of ppo.num_mini_batches {mini_batches} (recurrent "
            "mini-batches split each process's worlds)"
        )


def join_group(rank: int, size: int, store: Path) -> Group:
    """Join the run's ``gloo`` process group through the file ``store``; this process's place."""
    dist.init_process_group(
        "gloo",
        init_method=f"file://{store}",
        rank=rank,
        world_size=size,
        timeout=datetime.timedelta(seconds=TIMEOUT_S),
    )
    return Group(rank, size)


def leave_group(group: Group) -> None:
    """Leave the process group joined by :func:`join_group` (nothing for :data:`SOLO`)."""
    if group.size > 1 and dist.is_initialized():
        dist.destroy_process_group()


def seed_rank(seed: int, group: Group, iteration: int) -> None:
    """Give rank ``r > 0`` a torch seed of its own for ``(seed, r, iteration)``.

    Every rank starts from the config's seed (the same initial weights) and a resumed run
    restores rank 0's generator in every rank: without this, the ranks would draw the same
    action noise. Rank 0 keeps the generator it has, as a one-process run does.
    """
    if group.rank:
        words = np.random.SeedSequence([seed, group.rank, iteration]).generate_state(2)
        torch.manual_seed(int(words[0]) << 32 | int(words[1]))


def gather(group: Group, value: Any) -> list[Any] | None:
    """Every rank's ``value`` (picklable) in rank order at rank 0; ``None`` at the others."""
    if group.size == 1:
        return [value]
    out: list[Any] | None = [None] * group.size if group.lead else None
    dist.gather_object(value, out, dst=0)
    return out


def share(group: Group, flags: Sequence[int]) -> list[int]:
    """Rank 0's ``flags`` (small integers), in every rank: its decisions, taken by all."""
    if group.size == 1:
        return list(flags)
    tensor = torch.tensor(list(flags), dtype=torch.int64)
    dist.broadcast(tensor, src=0)
    return [int(v) for v in tensor.tolist()]


def env_state(env: Any, group: Group) -> dict[str, Any] | None:
    """The run's env state at rank 0 (every rank's worlds joined in order); ``None`` elsewhere.

    The state of one process of the run's worlds (:meth:`CrowdVecEnv.state_dict`), so that a
    checkpoint reads the same whatever ``processes`` wrote it.
    """
    local = env.state_dict()
    parts = gather(group, local)
    if parts is None:
        return None
    if len(parts) == 1:
        return local
    rounds = [r for part in parts for r in part["rounds"]]
    return {"num_envs": len(rounds), "seed": local["seed"], "rounds": rounds}


def check_same_weights(group: Group, modules: Sequence[torch.nn.Module]) -> None:
    """Raise :class:`ParallelError` unless every rank holds the same weights in ``modules``.

    They start from rank 0's and take the same averaged steps, so they stay equal bit for bit;
    checked at every checkpoint, so that a run that drifted apart is not saved as one.
    """
    if group.size == 1:
        return
    digest = hashlib.sha256()
    for module in modules:
        for name, tensor in module.state_dict().items():
            digest.update(name.encode())
            digest.update(tensor.detach().contiguous().numpy().tobytes())
    digests = gather(group, digest.hexdigest())
    if digests is not None and len(set(digests)) > 1:
        differ = [rank for rank, d in enumerate(digests) if d != digests[0]]
        raise ParallelError(f"the weights of ranks {differ} differ from rank 0's")


class Workers:
    """Ranks 1 .. P-1 of a run, started by rank 0 (see the module docstring)."""

    def __init__(self, target: Callable[..., None], size: int, args: tuple[Any, ...]) -> None:
        """Start ``target(rank, size, store, *args)`` in ``size - 1`` spawned processes."""
        self.size = size
        self.folder = Path(tempfile.mkdtemp(prefix="crowdbench-ranks-"))
        self.store = self.folder / "store"
        context = multiprocessing.get_context("spawn")
        self.processes = [
            context.Process(
                target=target,
                args=(rank, size, self.store, *args),
                name=f"crowdbench-rank-{rank}",
                daemon=True,
            )
            for rank in range(1, size)
        ]
        for process in self.processes:
            process.start()

    def failed(self, wait: float = 0.0) -> str | None:
        """The first worker that ended with an error, as a phrase; ``None`` if none has.

        ``wait``: seconds to give a worker whose connection dropped to be seen ending.
        """
        for process in self.processes:
            process.join(wait / len(self.processes))
        for rank, process in enumerate(self.processes, start=1):
            if process.exitcode not in (None, 0):
                return f"the training process of rank {rank} failed (exit code {process.exitcode})"
        return None

    def join(self, timeout: float = 60.0) -> None:
        """Wait for the workers to end, then remove the store.

        Raises:
            ParallelError: a worker failed or did not end within ``timeout`` seconds.
        """
        for process in self.processes:
            process.join(timeout)
        late = [p.name for p in self.processes if p.is_alive()]
        for process in self.processes:
            if process.is_alive():
                process.terminate()
        shutil.rmtree(self.folder, ignore_errors=True)
        problem = self.failed()
        if problem is None and late:
            problem = f"{', '.join(late)} did not end within {timeout:g} s"
        if problem:
            raise ParallelError(problem)

    def stop(self) -> None:
        """End the workers now (rank 0 failed) and remove the store."""
        for process in self.processes:
            if process.is_alive():
                process.terminate()
            process.join(5)
        shutil.rmtree(self.folder, ignore_errors=True)
