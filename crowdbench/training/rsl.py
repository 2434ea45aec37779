"""rsl-rl 5.5.1 adapters: the IntentionGRU model, PPO with optimizer settings, a runner with hooks.

* :class:`IntentionGRUModel` is an rsl-rl model (``class_name`` in the ``actor`` / ``critic``
  config, called as ``cls(obs, obs_groups, obs_set, output_dim, **cfg)``) around
  :class:`planners.intention_gru.model.IntentionGRUNet`. In a rollout it sees one step
  ``(B, ...)`` and keeps the GRU state; in the update it sees rsl-rl's padded trajectories
  ``[T, N, ...]`` with their masks and start states, encodes only the valid steps and runs the
  GRU over the padded sequences.
* Actor and critic share one trunk, as in CrowdNav++ (``share_trunk``): the critic holds a
  reference to the actor's trunk without registering it, so the optimizer and the state dicts
  see each parameter once, and rsl-rl's consecutive ``actor(obs)``, ``critic(obs)`` calls on the
  same batch run the trunk once (a one-shot memo keyed by the batch object).
* :class:`CrowdPPO` is rsl-rl's PPO with the optimizer's own settings (rsl-rl passes only
  ``lr``; docs/definitions.md §6 asks RMSProp with ``alpha`` 0.99, ``eps`` 1e-5) and the
  construction above.
* :class:`CrowdRunner` is rsl-rl's ``OnPolicyRunner`` loop with per-iteration callbacks,
  atomic checkpoints that carry the env's episode counters, and a ``weights_only`` loader.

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
    unpad_trajectories,
)
from tensordict import TensorDict
from torch import nn

from crowdbench.config import ConfigError
from planners.intention_gru.model import (
    ACTION_GAIN,
    INPUT_KEYS,
    VALUE_GAIN,
    IntentionGRUNet,
    IntentionGRUPolicy,
    load_model_config,
    make_head,
)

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


class IntentionGRUModel(nn.Module):
    """IntentionGRU as an rsl-rl model: trunk, a head and (actor) a Gaussian distribution."""

    is_recurrent: bool = True

    def __init__(
        self,
        obs: TensorDict,
        obs_groups: dict[str, list[str]],
        obs_set: str,
        output_dim: int,
        model: str | dict[str, Any] = "cpu",
        distribution_cfg: dict[str, Any] | None = None,
        trunk: IntentionGRUNet | None = None,
        buckets: int = 4,
    ) -> None:
        """Build the model.

        Args:
            obs: an observation batch (to check the groups).
            obs_groups, obs_set: rsl-rl's observation sets; ``obs_set`` must list
                :data:`planners.intention_gru.model.INPUT_KEYS`.
            output_dim: 2 for the actor (desired velocity, m/s), 1 for the critic.
            model: a model size name, a YAML path or a mapping of
                :class:`planners.intention_gru.model.ModelConfig` fields.
            distribution_cfg: rsl-rl distribution config (the actor's Gaussian).
            trunk: share this trunk (the actor's) instead of building one.
            buckets: parts of an update batch encoded with their own slot counts
                (:func:`encode_packed`; 1: one part).
        """
        super().__init__()
        groups = list(obs_groups[obs_set])
        if sorted(groups) != sorted(INPUT_KEYS):
            raise ValueError(f"obs set {obs_set!r} must be {list(INPUT_KEYS)}, got {groups}")
        missing = [k for k in INPUT_KEYS if k not in obs.keys()]
        if missing:
            raise ValueError(f"observations lack {missing}")
        self.obs_groups = list(INPUT_KEYS)
        self.cfg = load_model_config(model) if trunk is None else trunk.cfg
        self.shared = trunk is not None
        self.buckets = buckets
        if trunk is None:
            self.trunk = IntentionGRUNet(self.cfg)
        else:
            # a reference, not a submodule: the actor owns (and the optimizer sees) it once
            object.__setattr__(self, "_shared_trunk", trunk)
            trunk.memo_enabled = True
        self.distribution: Any = None
        n_out = output_dim
        if distribution_cfg is not None:
            dist_class, dist_cfg = resolve_class(distribution_cfg)
            self.distribution = dist_class(output_dim, **dist_cfg)
            n_out = self.distribution.input_dim
        gain = ACTION_GAIN if distribution_cfg is not None else VALUE_GAIN
        self.head = make_head(self.cfg.gru_output, self.cfg.head_hidden, n_out, gain)

    @property
    def net(self) -> IntentionGRUNet:
        """The trunk (own or shared)."""
        return self._shared_trunk if self.shared else self.trunk  # type: ignore[return-value]

    def forward(
        self,
        obs: TensorDict,
        masks: torch.Tensor | None = None,
        hidden_state: torch.Tensor | None = None,
        stochastic_output: bool = False,
    ) -> torch.Tensor:
        """Actions (sampled if ``stochastic_output``, else the mean) or values."""
        out = self.head(self._features(obs, masks, hidden_state))
        if self.distribution is None:
            return out
        if stochastic_output:
            self.distribution.update(out)
            return self.distribution.sample()
        return self.distribution.deterministic_output(out)

    def _features(
        self, obs: TensorDict, masks: torch.Tensor | None, hidden_state: torch.Tensor | None
    ) -> torch.Tensor:
        net = self.net
        memo = net.memo
        if memo is not None and memo[0] is obs and memo[1] is masks:
            net.memo = None  # one-shot: the critic's call right after the actor's
            return memo[2]
        if masks is None:  # rollout: one step of every env, the state kept here
            x = encode_packed(net, obs, 1)
            y, net.hidden_state = net.gru(x[None], net.hidden_state)
            feat = net.output_linear(y[0])
        else:  # update: padded trajectories [T, N], states at their starts
            if hidden_state is None:
                raise ValueError("IntentionGRU update needs the trajectories' start states")
            x = torch.zeros(*masks.shape, net.input_size, device=masks.device)
            x[masks] = encode_packed(net, obs[masks], self.buckets)
            y, _ = net.gru(x, hidden_state)
            feat = net.output_linear(unpad_trajectories(y, masks))
        net.memo = (obs, masks, feat) if net.memo_enabled else None
        return feat

    def reset(self, dones: torch.Tensor | None = None, hidden_state: Any = None) -> None:
        """Zero the state of finished envs, or set / clear the whole state."""
        net = self.net
        net.memo = None
        if dones is None:
            net.hidden_state = hidden_state
        elif net.hidden_state is not None:
            net.hidden_state[..., dones == 1, :] = 0.0

    def get_hidden_state(self) -> torch.Tensor | None:
        """The rollout's GRU state ``(1, B, gru_hidden)`` (``None`` before the first step)."""
        return self.net.hidden_state

    def detach_hidden_state(self, dones: torch.Tensor | None = None) -> None:
        """Detach the GRU state from the graph."""
        if self.net.hidden_state is not None:
            self.net.hidden_state = self.net.hidden_state.detach()

    def update_normalization(self, obs: TensorDict) -> None:
        """No observation normalisation: inputs are metres and m/s of order 1-10."""

    @property
    def output_mean(self) -> torch.Tensor:
        """Mean of the last action distribution (m/s)."""
        return self.distribution.mean

    @property
    def output_std(self) -> torch.Tensor:
        """Standard deviation of the action distribution (m/s)."""
        return self.distribution.std

    @property
    def output_entropy(self) -> torch.Tensor:
        """Entropy of the last action distribution."""
        return self.distribution.entropy

    @property
    def output_distribution_params(self) -> tuple[torch.Tensor, ...]:
        """Parameters of the last action distribution."""
        return self.distribution.params

    def get_output_log_prob(self, outputs: torch.Tensor) -> torch.Tensor:
        """Log-probability of ``outputs`` under the last distribution."""
        return self.distribution.log_prob(outputs)

    def get_kl_divergence(
        self, old_params: tuple[torch.Tensor, ...], new_params: tuple[torch.Tensor, ...]
    ) -> torch.Tensor:
        """KL divergence between two parameterisations of the distribution."""
        return self.distribution.kl_divergence(old_params, new_params)

    def as_jit(self) -> nn.Module:
        """Not supported: export with :func:`crowdbench.training.export.export_onnx`."""
        raise NotImplementedError("use crowdbench.training.export.export_onnx")

    def as_onnx(self, verbose: bool = False) -> nn.Module:
        """Not supported: export with :func:`crowdbench.training.export.export_onnx`."""
        raise NotImplementedError("use crowdbench.training.export.export_onnx")

    def to_policy(self) -> IntentionGRUPolicy:
        """A copy of the actor as the shippable inference policy (CPU)."""
        if self.distribution is None:
            raise ValueError("the critic is not a policy")
        policy = IntentionGRUPolicy(self.cfg)
        state = {f"trunk.{k}": v for k, v in self.net.state_dict().items()}
        state.update({f"head.{k}": v for k, v in self.head.state_dict().items()})
        dist = self.distribution
        log_std = dist.log_std_param if hasattr(dist, "log_std_param") else dist.std_param.log()
        state["log_std"] = log_std
        policy.load_state_dict({k: v.detach().cpu() for k, v in state.items()})
        return policy.eval()


def encode_packed(net: IntentionGRUNet, obs: TensorDict, buckets: int) -> torch.Tensor:
    """``net.encode`` of a flat batch, the slots trimmed to what each part of it uses.

    Empty neighbour slots never change the output (nearest first, masked), so the batch is
    sorted by the number of sensed humans, cut into ``buckets`` parts, and each part is encoded
    with only as many slots as its most crowded row needs: the same result for less work (a
    high-density batch senses about 13 of its 20 slots on average).
    """
    counts = obs["neighbor_mask"].sum(dim=1).long()
    n = counts.shape[0]
    if buckets <= 1 or n < 2 * buckets:
        k = max(int(counts.max()), 0) if n else 0
        return net.encode(*(obs[key][:, :k] if key != "robot" else obs[key] for key in INPUT_KEYS))
    order = torch.argsort(counts)
    out = torch.empty(n, net.input_size, device=counts.device)
    for idx in torch.chunk(order, buckets):
        part = obs[idx]
        k = int(counts[idx[-1]])
        args = (part[key][:, :k] if key != "robot" else part[key] for key in INPUT_KEYS)
        out[idx] = net.encode(*args)
    return out


class CrowdPPO(PPO):
    """rsl-rl's PPO with keyword settings for the optimizer and a shared actor-critic trunk."""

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
        if optimizer_cfg:
            params = list(self.optimizer.param_groups[0]["params"])  # type: ignore[has-type]
            self.optimizer = resolve_optimizer(optimizer)(  # type: ignore[operator]
                params, lr=self.learning_rate, **optimizer_cfg
            )

    def update(self) -> dict[str, float]:
        """PPO's update, on :attr:`update_threads` torch threads where set.

        The rollout's forwards are small (one step of the envs) and run best on one thread;
        the update's mini-batches are large enough to use a second core while the env is idle.
        """
        rollout_threads = torch.get_num_threads()
        torch.set_num_threads(self.update_threads or rollout_threads)
        try:
            return super().update()  # type: ignore[no-any-return]
        finally:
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


class CrowdRunner(OnPolicyRunner):
    """rsl-rl's on-policy loop with per-iteration callbacks and resumable, atomic checkpoints.

    Attributes:
        iterations_done: PPO iterations completed over every session of the run.
        env_steps: environment steps collected over every session.
        wall_time: training wall time over every session (s).
        print_every: print rsl-rl's console block every this many iterations (0: never).
    """

    def __init__(
        self,
        env: VecEnv,
        train_cfg: dict,
        log_dir: str | None = None,
        device: str = "cpu",
        print_every: int = 10,
    ) -> None:
        super().__init__(env, train_cfg, log_dir, device)
        self.callbacks: list[IterationCallback] = []
        self.iterations_done = 0
        self.env_steps = 0
        self.wall_time = 0.0
        self.print_every = print_every
        self._writer_ready = False

    def learn(self, num_learning_iterations: int, init_at_random_ep_len: bool = False) -> None:
        """Run ``num_learning_iterations`` PPO iterations (rsl-rl's loop, plus the callbacks)."""
        obs = self.env.get_observations().to(self.device)
        self.alg.train_mode()
        if not self._writer_ready:
            self.logger.init_logging_writer()
            self._writer_ready = True
        steps_per_env = self.cfg["num_steps_per_env"]
        start_it = self.iterations_done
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
                collect_time = time.time() - start
                start = time.time()
                self.alg.compute_returns(obs)
            loss_dict = self.alg.update()
            learn_time = time.time() - start
            self.current_learning_iteration = it
            self.iterations_done = it + 1
            self.env_steps += steps_per_env * self.env.num_envs
            self.wall_time += collect_time + learn_time
            quiet = not self.print_every or (it + 1) % self.print_every
            with contextlib.redirect_stdout(io.StringIO()) if quiet else contextlib.nullcontext():
                self.logger.log(
                    it=it,
                    start_it=start_it,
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
        """Write the training state (models, optimizer, env counters, RNG) atomically."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        state = self.alg.save()
        state["iter"] = self.iterations_done
        state["infos"] = infos
        state["env_steps"] = self.env_steps
        state["wall_time"] = self.wall_time
        state["torch_rng"] = torch.get_rng_state()
        if hasattr(self.env, "state_dict"):
            state["env_state"] = self.env.state_dict()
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
