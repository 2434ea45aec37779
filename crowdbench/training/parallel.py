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
  PPO's update is the same algorithm: on the same rollout, with mini-batches of the same
  worlds, two processes' update gives one process's weights to 1e-6
  (``tests/test_parallel.py``). A run is not bit-identical to a one-process run of the same
  config: the mini-batches draw their worlds within each process (one process's first of two
  is worlds ``0 .. B/2 - 1``, two processes' is the first quarter of each half), the ranks
  draw their own action noise, and the floating-point sums run in another order
  (``processes: 1`` is unchanged);
* the weights and the optimizer's state are the same in every process: rank 0's are broadcast
  when learning starts, and every process applies the same averaged gradients;
* checkpoints and the progress log are the whole run's: rank 0 writes them, with the episodes
  and reward terms of every process gathered, and the env state of every world (so a run may
  resume with another ``processes``);
* a signal to rank 0 stops every process after the same iteration.

What differs: each rank ``r > 0`` samples its actions from its own torch seed
(:func:`seed_rank`), and the losses in the progress log, rsl-rl's console block and its
TensorBoard logs are rank 0's mini-batches'. Their episodes and reward terms are every rank's
(:func:`crowdbench.training.rsl.log_every_rank`).
rsl-rl normalises the advantages over the rollout a process holds: here they are normalised
over every process's (:meth:`crowdbench.training.rsl.CrowdPPO.compute_returns`), as one
process would.

Rank 0 is the process that ran ``crowdbench train``; it starts ranks 1 .. P-1 itself
(:class:`Workers`, ``multiprocessing``'s ``spawn``) and meets them through a file store in a
temporary folder. A worker that fails ends the run with its error. The workers leave SIGINT
and SIGTERM to rank 0, which stops them all after the same iteration (a Ctrl-C or a batch
system's SIGTERM reaches every process), and end themselves if rank 0 disappears (removing
the temporary folder, which rank 0 removes when it ends by itself).
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import hashlib
import multiprocessing
import os
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Sequence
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
    per_process = num_envs // processes
    if per_process % mini_batches:
        alone = processes == 1
        what = f"num_envs {num_envs}" + (
            "" if alone else f" / processes {processes} = {per_process} worlds per process"
        )
        split = "the envs" if alone else "each process's worlds"
        raise ConfigError(
            f"{what} is not a multiple of ppo.num_mini_batches {mini_batches} (recurrent "
            f"mini-batches split {split})"
        )


def join_group(rank: int, size: int, store: Path) -> Group:
    """Join the run's ``gloo`` process group through the file ``store``; this process's place.

    Rank 0 calls :meth:`Workers.join_group`, which first waits for the workers to be ready.
    """
    if rank:
        _ready_file(store, rank).touch()
    dist.init_process_group(
        "gloo",
        init_method=f"file://{store}",
        rank=rank,
        world_size=size,
        timeout=datetime.timedelta(seconds=TIMEOUT_S),
    )
    return Group(rank, size)


@contextlib.contextmanager
def ranks(target: Callable[..., None], size: int, args: tuple[Any, ...]) -> Iterator[Group]:
    """Rank 0's part of a run of ``size`` processes: the group, the others running ``target``.

    ``target(rank, size, store, *args)`` runs in each worker (it enters :func:`worker`). On
    leaving, rank 0 leaves the group and waits for the workers; on an error it stops them, and
    an error that comes of a worker's failure says which worker failed.
    """
    workers = Workers(target, size, args)
    group = SOLO
    try:
        group = workers.join_group()
        yield group
    except BaseException as exc:
        # a worker that is gone drops its connections: give its end a moment to show
        problem = workers.failed(wait=5.0 if isinstance(exc, RuntimeError) else 0.0)
        workers.stop()
        if isinstance(exc, ParallelError | ConfigError | KeyboardInterrupt) or not problem:
            raise  # rank 0's own error says it all (the workers', the same)
        raise ParallelError(
            f"{problem}; its error, if it raised one, is printed above; the run resumes "
            "from its last checkpoint"
        ) from exc
    finally:
        leave_group(group)
    workers.join()


@contextlib.contextmanager
def worker(rank: int, size: int, store: Path) -> Iterator[Group]:
    """Rank ``rank > 0``'s part of a run: its place in the group, left on the way out."""
    group = start_worker(rank, size, store)
    try:
        yield group
    finally:
        leave_group(group)


def start_worker(rank: int, size: int, store: Path) -> Group:
    """Begin rank ``rank > 0`` of a run: leave the stop signals to rank 0, watch it, join."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    parent = multiprocessing.parent_process()  # rank 0, even if it died while this one started
    assert parent is not None, "a worker is a process that Workers started"

    def watch() -> None:  # rank 0 gone (killed): nothing is left to train for
        parent.join()
        # rank 0 can no longer remove the store; this process may be writing into it still
        for _ in range(50):
            shutil.rmtree(store.parent, ignore_errors=True)
            if not store.parent.exists():
                break
            time.sleep(0.02)
        os._exit(70)

    threading.Thread(target=watch, name="crowdbench-watch-rank-0", daemon=True).start()
    return join_group(rank, size, store)


def _ready_file(store: Path, rank: int) -> Path:
    """The file a worker of rank ``rank`` touches when it is about to join the group."""
    return store.with_name(f"ready.{rank}")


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

    def join_group(self, timeout: float = TIMEOUT_S) -> Group:
        """Join the group as rank 0, once every worker is ready to.

        Raises:
            ParallelError: a worker ended first (it failed to start), or none was ready
                within ``timeout`` seconds.
        """
        deadline = time.monotonic() + timeout
        while not all(_ready_file(self.store, r).exists() for r in range(1, self.size)):
            problem = self.failed()
            if problem is None and any(not p.is_alive() for p in self.processes):
                problem = "a training process ended before it joined the run"
            if problem:
                raise ParallelError(problem)
            if time.monotonic() > deadline:
                raise ParallelError(f"the training processes were not ready within {timeout:g} s")
            time.sleep(0.05)
        return join_group(0, self.size, self.store)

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
        self._kill()
        problem = self.failed()
        if problem is None and late:
            problem = f"{', '.join(late)} did not end within {timeout:g} s"
        if problem:
            raise ParallelError(problem)

    def stop(self) -> None:
        """End the workers now (rank 0 failed) and remove the store."""
        self._kill()

    def _kill(self) -> None:
        """Kill the workers still running (they ignore SIGTERM) and remove the store."""
        for process in self.processes:
            if process.is_alive():
                process.kill()
            process.join(5)
        shutil.rmtree(self.folder, ignore_errors=True)
