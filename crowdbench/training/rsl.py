"""rsl-rl 5.5.1 adapters: PPO with optimizer settings and a shared trunk, a runner with hooks.

The models are the learned planner's (its :class:`crowdbench.training.learner.Learner` names
them by ``class_name``, as rsl-rl's configs do); this module knows none of them.

* :class:`CrowdPPO` is rsl-rl's PPO with the optimizer's own settings (rsl-rl passes only
  ``lr``; docs/definitions.md §6 asks RMSProp with ``alpha`` 0.99, ``eps`` 1e-5) and, with the
  critic's ``share_trunk``, the actor's ``trunk`` handed to the critic (CrowdNav++ shares it).
* :class:`CrowdRunner` is rsl-rl's ``OnPolicyRunner`` loop with per-iteration callbacks,
  atomic checkpoints that carry the env's episode counters, and a ``weights_only`` loader;
  in one process of a data-parallel run (:mod:`crowdbench.training.parallel`) it sets up
  rsl-rl's multi-GPU path over ``gloo`` on CPU.
  :meth:`CrowdRunner.learn` copies the body of ``OnPolicyRunner.learn`` (rsl-rl 5.5.1), which
  has no hook between iterations: it adds the callbacks (progress log, checkpoints, snapshots,
  stop on a signal), counts steps and wall time across sessions, and prints rsl-rl's console
  block only every ``print_every`` iterations. In several processes, rsl-rl logs rank 0's
  worlds alone: every rank's finished episodes and reward terms are added to rank 0's logger
  first (:class:`EpisodeTally`, :func:`log_every_rank`), so that the console block and the
  TensorBoard logs are the whole run's.

Deviation kept from rsl-rl: gradients are clipped to ``max_grad_norm`` over the actor's
parameters (trunk included) and over the critic head's apart, where CrowdNav++ clips all
parameters together.
"""

from __future__ import annotations

import contextlib
import io
import os
import pickle
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch
from rsl_rl.algorithms import PPO
from rsl_rl.env import VecEnv
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.storage import RolloutStorage
from rsl_rl.utils import (
    check_nan,
    resolve_class,
    resolve_obs_groups,
    resolve_optimizer,
)
from tensordict import TensorDict

from crowdbench.config import ConfigError
from crowdbench.training.parallel import SOLO, Group, check_same_weights, env_state, gather

CHECKPOINT_KEYS = ("iter", "actor_state_dict", "critic_state_dict")  # what :meth:`save` writes


def read_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict:
    """The training state in ``path`` (``weights_only``: no pickled code is run).

    Raises:
        ConfigError: the file is missing, unreadable, or not a state :meth:`CrowdRunner.save`
            wrote (one line, naming the file).
    """
    try:
        state = torch.load(path, weights_only=True, map_location=map_location)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such training checkpoint") from None
    except (pickle.UnpicklingError, EOFError, RuntimeError, OSError, ValueError) as exc:
        raise ConfigError(f"{path}: not a training checkpoint: {_first_line(exc)}") from None
    missing = [k for k in CHECKPOINT_KEYS if not isinstance(state, dict) or k not in state]
    if missing:
        raise ConfigError(f"{path}: not a training checkpoint (no {missing[0]!r})")
    return state


def _first_line(exc: BaseException, limit: int = 200) -> str:
    """An exception's first line, cut to ``limit`` characters."""
    text = str(exc).strip().splitlines()
    return (text[0] if text else type(exc).__name__)[:limit]


def all_reduce_sum(tensor: torch.Tensor) -> None:
    """Sum ``tensor`` in place over the processes of the run's group."""
    torch.distributed.all_reduce(tensor, op=torch.distributed.ReduceOp.SUM)


def normalised_across(values: torch.Tensor, reduce: Callable[[torch.Tensor], None]) -> torch.Tensor:
    """``values`` less the mean, over the std (unbiased, + 1e-8), of every process's values.

    ``reduce`` sums a tensor in place over the processes (:func:`all_reduce_sum`); the sums
    are taken in float64, so that the mean and std are those of the values put together.
    """
    flat = values.double()
    sums = torch.stack([flat.sum(), flat.square().sum(), torch.tensor(float(values.numel()))])
    reduce(sums)
    total, squares, n = sums.tolist()
    mean = total / n
    std = max((squares - total * mean) / max(n - 1.0, 1.0), 0.0) ** 0.5
    return (values - mean) / (std + 1e-8)


class CrowdPPO(PPO):
    """rsl-rl's PPO with keyword settings for the optimizer and a shared actor-critic trunk."""

    normalize_advantage_per_mini_batch: bool  # rsl-rl's, set in its __init__

    def __init__(
        self,
        actor: Any,
        critic: Any,
        storage: RolloutStorage,
        optimizer: str = "rmsprop",
        optimizer_cfg: dict[str, Any] | None = None,
        update_threads: int = 0,
        **kwargs: Any,
    ) -> None:
        """``optimizer_cfg``: keyword arguments of the torch optimizer besides ``lr``.

        ``update_threads``: torch intra-op threads for :meth:`update` only (0: as the rollout).
        """
        super().__init__(actor, critic, storage, optimizer=optimizer, **kwargs)
        self.update_threads = update_threads
        self.actor_frozen = False  # set by the training loop during a critic warm-up
        if optimizer_cfg:
            params = list(self.optimizer.param_groups[0]["params"])  # type: ignore[has-type]
            self.optimizer = resolve_optimizer(optimizer)(  # type: ignore[operator]
                params, lr=self.learning_rate, **optimizer_cfg
            )

    def compute_returns(self, obs: TensorDict) -> None:
        """rsl-rl's returns and advantages; in several processes, normalised over all of them.

        rsl-rl normalises the advantages by the mean and std of the rollout it holds, which in
        a data-parallel run is one process's worlds: each process would shift and scale its
        own differently, and the averaged gradient would not be one process's. Here the mean
        and the (unbiased) std are those of every process's rollout together.
        """
        super().compute_returns(obs)
        if self.is_multi_gpu and not self.normalize_advantage_per_mini_batch:
            st = self.storage  # the advantages before the parent normalised them, then ours
            st.advantages = normalised_across(st.returns - st.values, all_reduce_sum)

    def update(self) -> dict[str, float]:
        """PPO's update, on :attr:`update_threads` torch threads where set.

        The rollout's forwards are small (one step of the envs) and run best on one thread;
        the update's mini-batches are large enough to use a second core while the env is idle.
        With :attr:`actor_frozen` the actor's parameters (the shared trunk among them) take no
        gradient, so the optimizer leaves them, and their state, as they are: the value loss
        trains the critic's head alone.
        """
        rollout_threads = torch.get_num_threads()
        torch.set_num_threads(self.update_threads or rollout_threads)
        held = [p for p in self.actor.parameters() if p.requires_grad] if self.actor_frozen else []
        for p in held:
            p.requires_grad_(False)
        try:
            return super().update()  # type: ignore[no-any-return]
        finally:
            for p in held:
                p.requires_grad_(True)
            torch.set_num_threads(rollout_threads)

    @staticmethod
    def construct_algorithm(obs: TensorDict, env: VecEnv, cfg: dict, device: str) -> CrowdPPO:
        """PPO.construct_algorithm, with ``critic.share_trunk`` handing the actor's trunk over."""
        alg_class, alg_cfg = resolve_class(cfg["algorithm"])
        actor_class, actor_cfg = resolve_class(cfg["actor"])
        critic_class, critic_cfg = resolve_class(cfg["critic"])
        for key in ("rnd_cfg", "symmetry_cfg"):
            if alg_cfg.get(key):
                raise ValueError(f"CrowdPPO does not support {key}")
        cfg["obs_groups"] = resolve_obs_groups(obs, cfg["obs_groups"], ["actor", "critic"])
        share = critic_cfg.pop("share_trunk", False)
        actor = actor_class(obs, cfg["obs_groups"], "actor", env.num_actions, **actor_cfg).to(
            device
        )
        if share:
            critic_cfg["trunk"] = actor.trunk
        critic = critic_class(obs, cfg["obs_groups"], "critic", 1, **critic_cfg).to(device)
        storage = RolloutStorage(
            "rl", env.num_envs, cfg["num_steps_per_env"], obs, [env.num_actions], device
        )
        alg = alg_class(
            actor, critic, storage, device=device, **alg_cfg, multi_gpu_cfg=cfg["multi_gpu"]
        )
        alg.compile(cfg.get("torch_compile_mode"))
        return alg  # type: ignore[no-any-return]


IterationCallback = Callable[["CrowdRunner", dict[str, Any]], bool]
"""Called after every iteration with its statistics; returning ``True`` stops the run."""


class EpisodeTally:
    """A process's finished episodes and reward terms, as rsl-rl's ``Logger`` buffers them.

    rsl-rl's ``Logger.process_env_step`` buffers them only in the process that writes the logs
    (rank 0); ranks ``r > 0`` of a data-parallel run keep theirs here, for rank 0's logger.
    """

    def __init__(self, num_envs: int) -> None:
        self.running_return = torch.zeros(num_envs)
        self.running_length = torch.zeros(num_envs)
        self.returns: list[float] = []
        self.lengths: list[float] = []
        self.extras: list[dict] = []

    def add(self, rewards: torch.Tensor, dones: torch.Tensor, extras: dict) -> None:
        """One env step, as ``Logger.process_env_step`` takes it."""
        if "log" in extras:  # CrowdVecEnv's (rsl-rl would take an "episode" first: none here)
            self.extras.append(extras["log"])
        self.running_return += rewards.cpu()
        self.running_length += 1
        done = dones.cpu() > 0
        self.returns.extend(self.running_return[done].tolist())
        self.lengths.extend(self.running_length[done].tolist())
        self.running_return[done] = 0
        self.running_length[done] = 0

    def pop(self) -> tuple[list[float], list[float], list[dict]]:
        """The episodes' returns and lengths and the steps' extras since the last pop."""
        out = self.returns, self.lengths, self.extras
        self.returns, self.lengths, self.extras = [], [], []
        return out


def log_every_rank(group: Group, logger: Any, tally: EpisodeTally | None) -> None:
    """Add ranks ``1 .. P-1``'s tallies to rank 0's rsl-rl ``logger`` (collective).

    ``tally``: this rank's (``None`` at rank 0, whose logger buffers its own). Rank 0's logger
    then averages every rank's episodes and reward terms, in rank order.
    """
    parts = gather(group, tally.pop() if tally is not None else None)
    if parts is None or logger.writer is None:  # a worker, or a run that writes no logs
        return
    for part in parts[1:]:
        returns, lengths, extras = part
        logger.rewbuffer.extend(returns)
        logger.lenbuffer.extend(lengths)
        logger.ep_extras.extend(extras)


class CrowdRunner(OnPolicyRunner):
    """rsl-rl's on-policy loop with per-iteration callbacks and resumable, atomic checkpoints.

    Attributes:
        iterations_done: PPO iterations completed over every session of the run.
        env_steps: environment steps collected over every session.
        wall_time: training wall time over every session (s).
        print_every: print rsl-rl's console block every this many iterations (0: never).
        tally: a worker's episodes for rank 0's logger (:func:`log_every_rank`); ``None`` at
            rank 0 and alone.
    """

    def __init__(
        self,
        env: VecEnv,
        train_cfg: dict,
        log_dir: str | None = None,
        device: str = "cpu",
        print_every: int = 10,
        group: Group = SOLO,
    ) -> None:
        """``group``: this process's place in a data-parallel run (:data:`SOLO`: alone)."""
        self.group = group
        super().__init__(env, train_cfg, log_dir, device)
        self.callbacks: list[IterationCallback] = []
        self.iterations_done = 0
        self.env_steps = 0
        self.wall_time = 0.0
        self.print_every = print_every
        self._writer_ready = False
        # a worker's episodes for rank 0's rsl-rl logger, running on across calls of learn
        worker = self.is_distributed and not group.lead
        self.tally = EpisodeTally(env.num_envs) if worker else None

    def _configure_multi_gpu(self) -> None:
        """rsl-rl's multi-GPU settings from :attr:`group`, on CPU (rsl-rl's own asks CUDA).

        The process group is joined already (:func:`crowdbench.training.parallel.join_group`);
        alone, rsl-rl's single-process settings, whatever ``WORLD_SIZE`` the shell holds.
        """
        self.gpu_world_size = self.group.size
        self.is_distributed = self.group.size > 1
        self.gpu_local_rank = self.gpu_global_rank = self.group.rank
        self.cfg["multi_gpu"] = (
            {
                "global_rank": self.group.rank,
                "local_rank": self.group.rank,
                "world_size": self.group.size,
            }
            if self.is_distributed
            else None
        )

    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """Run ``num_learning_iterations`` PPO iterations (rsl-rl's loop, plus the callbacks)."""
        obs = self.env.get_observations().to(self.device)
        self.alg.train_mode()
        if self.is_distributed:  # as rsl-rl's loop: every process starts from rank 0's weights
            self.alg.broadcast_parameters()
        if not self._writer_ready:
            self.logger.init_logging_writer()
            self._writer_ready = True
        steps_per_env = self.cfg["num_steps_per_env"]
        start_it = self.iterations_done
        # rsl-rl's console block counts steps and time from its own zero: a resumed run's
        # "Total steps" and "Time elapsed" go on from the run's (and its ETA, with start_it 0,
        # from the run's mean iteration time)
        self.logger.tot_timesteps = self.env_steps
        self.logger.tot_time = self.wall_time
        total_it = start_it + num_learning_iterations
        for it in range(start_it, total_it):
            start = time.time()
            with torch.inference_mode():
                for _ in range(steps_per_env):
                    actions = self.alg.act(obs)
                    obs, rewards, dones, extras = self.env.step(actions.to(self.env.device))
                    if self.cfg.get("check_for_nan", True):
                        check_nan(obs, rewards, dones)
                    obs = obs.to(self.device)
                    rewards, dones = rewards.to(self.device), dones.to(self.device)
                    self.alg.process_env_step(obs, rewards, dones, extras)
                    self.logger.process_env_step(rewards, dones, extras, None)
                    if self.tally is not None:
                        self.tally.add(rewards, dones, extras)
                collect_time = time.time() - start
                start = time.time()
                self.alg.compute_returns(obs)
            loss_dict = self.alg.update()
            learn_time = time.time() - start
            self.current_learning_iteration = it
            self.iterations_done = it + 1
            self.env_steps += steps_per_env * self.env.num_envs * self.group.size
            self.wall_time += collect_time + learn_time
            if self.is_distributed:
                log_every_rank(self.group, self.logger, self.tally)
            quiet = not self.print_every or (it + 1) % self.print_every
            with contextlib.redirect_stdout(io.StringIO()) if quiet else contextlib.nullcontext():
                self.logger.log(
                    it=it,
                    start_it=0,
                    total_it=total_it,
                    collect_time=collect_time,
                    learn_time=learn_time,
                    loss_dict=loss_dict,
                    learning_rate=self.alg.learning_rate,
                    action_std=self.alg.get_policy().output_std,
                    rnd_weight=None,
                )
            stats = {
                "iteration": it,
                "collect_time": collect_time,
                "learn_time": learn_time,
                "loss": dict(loss_dict),
                # the std is one value per action dimension, broadcast to the batch
                "action_std": self.alg.get_policy().output_std.detach().reshape(-1, 2)[0].tolist(),
            }
            stop = False
            for callback in self.callbacks:
                stop = bool(callback(self, stats)) or stop
            if stop:
                break

    def save(self, path: str | Path, infos: dict | None = None) -> None:
        """Write the training state (models, optimizer, env counters, RNG) atomically.

        In a data-parallel run every process calls it (the env counters are gathered from
        all) and rank 0 writes the file, with its own RNG state.
        """
        check_same_weights(self.group, [self.alg.actor, self.alg.critic])
        worlds = env_state(self.env, self.group) if hasattr(self.env, "state_dict") else None
        if not self.group.lead:
            return
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        state = self.alg.save()
        state["iter"] = self.iterations_done
        state["infos"] = infos
        state["env_steps"] = self.env_steps
        state["wall_time"] = self.wall_time
        state["torch_rng"] = torch.get_rng_state()
        if worlds is not None:
            state["env_state"] = worlds
        tmp = path.with_name(path.name + ".tmp")
        torch.save(state, tmp)
        os.replace(tmp, path)

    def load(
        self,
        path: str | Path,
        load_cfg: dict | None = None,
        strict: bool = True,
        map_location: str | None = None,
    ) -> dict:
        """Read a checkpoint written by :meth:`save` (``weights_only=True``: no pickled code).

        Raises:
            ConfigError: the file is missing, is not a training checkpoint, or holds a model
                of another shape (one line, naming the file).
        """
        state = read_checkpoint(path, map_location or self.device)
        if load_cfg is None and "optimizer_state_dict" not in state:
            # weights alone (a snapshot kept by training/resume.py): the optimizer starts afresh
            load_cfg = {"actor": True, "critic": True, "iteration": True}
        try:
            self.alg.load(state, load_cfg, strict)
        except (RuntimeError, KeyError, ValueError, TypeError) as exc:
            raise ConfigError(
                f"{path}: does not fit this run's model: {_first_line(exc)}"
            ) from None
        self.iterations_done = int(state["iter"])
        self.current_learning_iteration = max(0, self.iterations_done - 1)
        self.env_steps = int(state.get("env_steps", 0))
        self.wall_time = float(state.get("wall_time", 0.0))
        if "torch_rng" in state:
            torch.set_rng_state(state["torch_rng"])
        if "env_state" in state and hasattr(self.env, "load_state_dict"):
            self.env.load_state_dict(state["env_state"])
        # the worlds restarted on fresh episodes: so do the GRU states
        self.alg.actor.reset()
        self.alg.critic.reset()
        return state.get("infos") or {}
