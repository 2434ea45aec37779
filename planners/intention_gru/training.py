"""How ``crowdbench train`` trains IntentionGRU: its rsl-rl model and its :data:`LEARNER`.

* :class:`IntentionGRUModel` is an rsl-rl model (``class_name`` in the ``actor`` / ``critic``
  config, called as ``cls(obs, obs_groups, obs_set, output_dim, **cfg)``) around
  :class:`crowdbench_planners.intention_gru.model.IntentionGRUNet`. In a rollout it sees one step
  ``(B, ...)`` and keeps the GRU state; in the update it sees rsl-rl's padded trajectories
  ``[T, N, ...]`` with their masks and start states, encodes only the valid steps and runs the
  GRU over the padded sequences.
* Actor and critic share one trunk, as in CrowdNav++ (``share_trunk``): the critic holds a
  reference to the actor's trunk without registering it, so the optimizer and the state dicts
  see each parameter once, and rsl-rl's consecutive ``actor(obs)``, ``critic(obs)`` calls on the
  same batch run the trunk once (a one-shot memo keyed by the batch object).
* :data:`LEARNER` is what the training core (:mod:`crowdbench.training.learner`) asks of a
  trainable planner: the observation groups
  (:data:`crowdbench_planners.intention_gru.model.INPUT_KEYS`, made by
  :func:`crowdbench_planners.intention_gru.model.policy_inputs`, the function the planner acts
  with), the actor and critic configs, the checkpoint writer and the ONNX export.
"""

from __future__ import annotations

from typing import Any

import torch
from rsl_rl.utils import resolve_class, unpad_trajectories
from tensordict import TensorDict
from torch import nn

from crowdbench.training.learner import Learner

from .export import export_onnx
from .model import (
    ACTION_GAIN,
    INPUT_KEYS,
    VALUE_GAIN,
    IntentionGRUNet,
    IntentionGRUPolicy,
    load_model_config,
    load_policy,
    make_head,
    policy_inputs,
    save_policy,
)

MODEL_CLASS = "crowdbench_planners.intention_gru.training:IntentionGRUModel"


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
                :data:`crowdbench_planners.intention_gru.model.INPUT_KEYS`.
            output_dim: 2 for the actor (desired velocity, m/s), 1 for the critic.
            model: a model size name, a YAML path or a mapping of
                :class:`crowdbench_planners.intention_gru.model.ModelConfig` fields.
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
        """Not supported: export with :func:`.export.export_onnx`."""
        raise NotImplementedError("use crowdbench_planners.intention_gru.export.export_onnx")

    def as_onnx(self, verbose: bool = False) -> nn.Module:
        """Not supported: export with :func:`.export.export_onnx`."""
        raise NotImplementedError("use crowdbench_planners.intention_gru.export.export_onnx")

    def to_policy(self) -> IntentionGRUPolicy:
        """A copy of the actor as the shippable inference policy (CPU)."""
        if self.distribution is None:
            raise ValueError("the critic is not a policy")
        policy = IntentionGRUPolicy(self.cfg)
        state = {f"trunk.{k}": v for k, v in self.net.state_dict().items()}
        state.update({f"head.{k}": v for k, v in self.head.state_dict().items()})
        dist = self.distribution
        # the std it samples with: the parameter clamped to the distribution's std_range
        # (a training config's min_std; the default range leaves every std as it is)
        if hasattr(dist, "log_std_param"):
            state["log_std"] = dist.log_std_param.clamp(*dist.log_std_range)
        else:
            state["log_std"] = dist.std_param.clamp(*dist.std_range).log()
        policy.load_state_dict({k: v.detach().cpu() for k, v in state.items()})
        return policy.eval()

    def from_policy(self, policy: IntentionGRUPolicy) -> None:
        """Load an inference policy's weights into this actor: :meth:`to_policy` reversed.

        The trunk, the action head and the Gaussian's log-std; the critic's head, which a
        shipped policy does not hold, keeps its own weights.

        Raises:
            ValueError: this model is the critic, or the policy's sizes are not this model's.
        """
        if self.distribution is None:
            raise ValueError("the critic is not a policy")
        state = policy.state_dict()
        net = {k[len("trunk.") :]: v for k, v in state.items() if k.startswith("trunk.")}
        head = {k[len("head.") :]: v for k, v in state.items() if k.startswith("head.")}
        try:
            self.net.load_state_dict(net)
            self.head.load_state_dict(head)
        except RuntimeError as exc:
            raise ValueError(str(exc).strip().splitlines()[0]) from None
        dist = self.distribution
        with torch.no_grad():
            if hasattr(dist, "log_std_param"):
                dist.log_std_param.copy_(state["log_std"])
            else:
                dist.std_param.copy_(state["log_std"].exp())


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


def rsl_models(model: dict[str, Any], share_trunk: bool) -> dict[str, dict[str, Any]]:
    """The rsl-rl ``actor`` and ``critic`` configs of a model config (as a dict)."""
    return {
        "actor": {
            "class_name": MODEL_CLASS,
            "model": model,
            "distribution_cfg": {
                "class_name": "rsl_rl.modules.distribution:GaussianDistribution",
                "init_std": model["init_std"],
                "std_type": "log",
            },
        },
        "critic": {"class_name": MODEL_CLASS, "model": model, "share_trunk": share_trunk},
    }


LEARNER = Learner(
    input_keys=INPUT_KEYS,
    inputs=policy_inputs,
    model_config=load_model_config,
    rsl_models=rsl_models,
    save_policy=save_policy,
    export_onnx=export_onnx,
    load_policy=load_policy,
)
