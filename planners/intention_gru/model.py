"""The IntentionGRU network: CrowdNav++'s attention-based interaction graph.

The learned baseline of docs/definitions.md §6.

Liu, Chang, Huang, Sun & Driggs-Campbell, "Intention aware robot crowd navigation with
attention-based interaction graph", ICRA 2023 (code: ``CrowdNav_Prediction_AttnGraph``,
model ``selfAttn_merge_SRNN``). One control step of one robot:

1. spatial edges: each sensed human's position relative to the robot now and at
   ``pred_steps`` future steps of ``pred_dt`` predicted at constant velocity,
   ``p_j + v_j * i * pred_dt`` for ``i = 0..pred_steps`` (``2 (pred_steps + 1) = 12`` values,
   m); slots nearest first (the observation's order), empty slots filled with ``pad_value``;
2. human-human attention: an MLP ``12 -> edge_hidden -> attn_dim`` embeds each edge, then
   multi-head self-attention over the sensed humans (empty slots masked), then a linear layer
   to ``spatial_dim``;
3. the robot node: ``ROBOT_FEATURES`` values (:func:`robot_features`) through a linear layer
   to ``robot_dim``;
4. robot-human attention: the robot node queries the humans' features (keys and query of
   ``rh_attn_dim``), softmax over the sensed humans, a weighted sum of their features;
5. a GRU over time on ``[relu(W_r robot), relu(W_h attended)]`` (``2 gru_embed`` inputs,
   ``gru_hidden`` state), then a linear layer to ``gru_output``;
6. actor and critic heads: two ``head_hidden`` tanh layers each; the actor gives the mean of
   a 2-D Gaussian over the desired velocity ``(vx, vy)`` (m/s, world frame; the env clips it
   to ``v_max``), the critic a value.

Deviations from the published code, all of which keep the architecture and sizes:

* the extra ``q/k/v`` linear layers before ``torch.nn.MultiheadAttention`` are folded into the
  attention's own input projection (two linear maps in a row are one linear map): this is
  the ~1.7M-parameter count the issue quotes for the ``published`` size;
* robot-human attention scores are scaled by ``1 / sqrt(rh_attn_dim)``; CrowdNav++ multiplies
  them by ``n_slots / sqrt(rh_attn_dim)``, which makes the network depend on the number of
  slots, and this one must run with any number ``K`` of neighbour slots (train on low
  density, test on high);
* when nobody is sensed, a dummy edge at ``pad_value`` (always appended as slot ``K``) is
  attended, as CrowdNav++ attends its first (padded) human; otherwise the dummy is masked.

Sensed humans beyond the ``K`` slots, empty slots and the dummy never change the output: the
network gives the same action for the same sensed humans whatever ``K`` is.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from crowdbench.config import ConfigError, build, param, read_yaml, to_dict

ROBOT_FEATURES = 9
"""Length of the robot node: see :func:`robot_features`."""
INPUT_KEYS = ("robot", "neighbor_position", "neighbor_velocity", "neighbor_mask")
"""The policy's inputs, in order (also the rsl-rl observation groups and the ONNX inputs)."""
CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"


@dataclasses.dataclass(frozen=True)
class ModelConfig:
    """Sizes of one IntentionGRU network (``planners/configs/intention_gru_<name>.yaml``)."""

    name: str = param("custom", doc="size name, recorded in checkpoints")
    edge_hidden: int = param(128, ge=1, doc="hidden width of the spatial-edge MLP")
    attn_dim: int = param(512, ge=1, doc="width of the human-human self-attention")
    attn_heads: int = param(8, ge=1, doc="heads of the human-human self-attention")
    spatial_dim: int = param(256, ge=1, doc="humans' features after the self-attention")
    robot_dim: int = param(256, ge=1, doc="width of the robot node")
    rh_attn_dim: int = param(64, ge=1, doc="key/query width of the robot-human attention")
    gru_embed: int = param(64, ge=1, doc="each of the GRU's two input embeddings")
    gru_hidden: int = param(128, ge=1, doc="GRU state size")
    gru_output: int = param(256, ge=1, doc="linear layer after the GRU")
    head_hidden: int = param(256, ge=1, doc="width of the two tanh layers of each head")
    pred_steps: int = param(5, ge=0, le=100, doc="predicted future positions per human")
    pred_dt: float = param(0.25, unit="s", gt=0.0, doc="time between predicted positions")
    pad_value: float = param(
        15.0, unit="m", doc="value of empty edge slots (CrowdNav++'s: beyond any sensing range)"
    )
    init_std: float = param(1.0, unit="m/s", gt=0.0, doc="initial std of the Gaussian action")

    def __post_init__(self) -> None:
        if self.attn_dim % self.attn_heads:
            raise ValueError(
                f"attn_dim {self.attn_dim} is not a multiple of attn_heads {self.attn_heads}"
            )

    @property
    def edge_features(self) -> int:
        """Values per spatial edge: ``2 (pred_steps + 1)``."""
        return 2 * (self.pred_steps + 1)


def load_model_config(model: str | Path | Mapping[str, Any] | ModelConfig) -> ModelConfig:
    """A :class:`ModelConfig` from a shipped size name (``cpu``), a YAML path or a mapping."""
    if isinstance(model, ModelConfig):
        return model
    if isinstance(model, Mapping):
        return build(ModelConfig, dict(model), "<model config>")
    path = Path(model)
    if not path.suffix:
        shipped = CONFIG_DIR / f"intention_gru_{model}.yaml"
        if not shipped.exists():
            names = sorted(p.stem.removeprefix("intention_gru_") for p in CONFIG_DIR.glob("*.yaml"))
            raise ConfigError(f"{model}: no such model size (shipped: {', '.join(names)})")
        path = shipped
    return build(ModelConfig, read_yaml(path, "model config"), str(path))


def robot_features(obs: Mapping[str, np.ndarray]) -> np.ndarray:
    """The robot node ``(N, 9)`` float32 from stacked observations (m, m/s).

    ``(px, py, gx - px, gy - py, |g - p|, vx, vy, radius, v_max)``: CrowdNav++'s robot node
    (position, goal, radius, preferred speed) and temporal edge (velocity), with the goal
    given relative to the robot.
    """
    pos = obs["position"].astype(np.float32)
    to_goal = obs["goal"].astype(np.float32) - pos
    dist = np.sqrt((to_goal * to_goal).sum(axis=1, keepdims=True))
    return np.concatenate(
        [pos, to_goal, dist, obs["velocity"], obs["radius"], obs["v_max"]], axis=1, dtype=np.float32
    )


def policy_inputs(
    obs: Mapping[str, np.ndarray], max_neighbors: int | None = None
) -> dict[str, np.ndarray]:
    """The network's inputs (:data:`INPUT_KEYS`) from stacked observations, float32.

    Args:
        obs: observations of ``N`` robots (see :mod:`crowdbench.observation`).
        max_neighbors: keep the nearest ``K`` neighbour slots (default: all of them).
    """
    k = obs["neighbor_mask"].shape[1] if max_neighbors is None else max_neighbors
    return {
        "robot": robot_features(obs),
        "neighbor_position": np.ascontiguousarray(obs["neighbor_position"][:, :k], np.float32),
        "neighbor_velocity": np.ascontiguousarray(obs["neighbor_velocity"][:, :k], np.float32),
        "neighbor_mask": np.ascontiguousarray(obs["neighbor_mask"][:, :k], np.float32),
    }


def _init(layer: nn.Linear, gain: float) -> nn.Linear:
    # orthogonal weights, zero bias (CrowdNav++'s init_)
    nn.init.orthogonal_(layer.weight, gain)
    nn.init.zeros_(layer.bias)
    return layer


def _relu_linear(n_in: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(_init(nn.Linear(n_in, n_out), math.sqrt(2)), nn.ReLU())


class MaskedSelfAttention(nn.Module):
    """Multi-head self-attention over ``K`` slots whose keys may be masked out."""

    def __init__(self, dim: int, heads: int) -> None:
        super().__init__()
        self.heads = heads
        self.in_proj = _init(nn.Linear(dim, 3 * dim), 1.0)
        self.out_proj = _init(nn.Linear(dim, dim), 1.0)

    def forward(self, x: torch.Tensor, attend: torch.Tensor) -> torch.Tensor:
        """``x`` ``(M, K, D)``, ``attend`` ``(M, K)`` bool (keys to attend to) -> ``(M, K, D)``."""
        m, k, d = x.shape
        q, key, v = (
            self.in_proj(x).view(m, k, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4)
        )
        # softmax(q k^T / sqrt(d_head)) over the attended keys
        scores = q @ key.transpose(-1, -2) * (1.0 / math.sqrt(d // self.heads))
        scores = scores.masked_fill(~attend[:, None, None, :], -1e9)
        z = torch.softmax(scores, dim=-1) @ v  # (M, H, K, d_head)
        return self.out_proj(z.transpose(1, 2).reshape(m, k, d))


class IntentionGRUNet(nn.Module):
    """The trunk: per-step graph encoder and GRU, shared by the actor and critic heads.

    Attributes:
        hidden_state: the GRU state ``(1, N, gru_hidden)`` of the rollout, kept here so that
            an actor and a critic sharing the trunk share it (``None``: zeros).
        memo, memo_enabled: the last batch's features, reused once by a model sharing the
            trunk (see :mod:`crowdbench.training.rsl`).
    """

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.edge_embed = nn.Sequential(
            *_relu_linear(cfg.edge_features, cfg.edge_hidden),
            *_relu_linear(cfg.edge_hidden, cfg.attn_dim),
        )
        self.hh_attn = MaskedSelfAttention(cfg.attn_dim, cfg.attn_heads)
        self.spatial_linear = _relu_linear(cfg.attn_dim, cfg.spatial_dim)
        self.robot_linear = _relu_linear(ROBOT_FEATURES, cfg.robot_dim)
        self.rh_query = _init(nn.Linear(cfg.robot_dim, cfg.rh_attn_dim), 1.0)
        self.rh_key = _init(nn.Linear(cfg.spatial_dim, cfg.rh_attn_dim), 1.0)
        self.robot_embed = _relu_linear(cfg.robot_dim, cfg.gru_embed)
        self.edge_summary = _relu_linear(cfg.spatial_dim, cfg.gru_embed)
        self.gru = nn.GRU(2 * cfg.gru_embed, cfg.gru_hidden)
        for name, p in self.gru.named_parameters():
            (nn.init.orthogonal_ if name.startswith("weight") else nn.init.zeros_)(p)
        self.output_linear = _init(nn.Linear(cfg.gru_hidden, cfg.gru_output), math.sqrt(2))
        self.register_buffer(
            "horizon",
            torch.arange(cfg.pred_steps + 1, dtype=torch.float32) * cfg.pred_dt,
            persistent=False,
        )
        self.hidden_state: torch.Tensor | None = None
        self.memo: tuple[Any, Any, torch.Tensor] | None = None
        self.memo_enabled = False

    @property
    def input_size(self) -> int:
        """Width of the GRU input."""
        return 2 * self.cfg.gru_embed

    def encode(
        self,
        robot: torch.Tensor,
        neighbor_position: torch.Tensor,
        neighbor_velocity: torch.Tensor,
        neighbor_mask: torch.Tensor,
    ) -> torch.Tensor:
        """GRU inputs ``(M, 2 gru_embed)`` of ``M`` robot-steps.

        Args:
            robot: ``(M, 9)`` robot nodes (:func:`robot_features`).
            neighbor_position: ``(M, K, 2)`` sensed humans relative to the robot (m).
            neighbor_velocity: ``(M, K, 2)`` their velocities (m/s).
            neighbor_mask: ``(M, K)`` 1 for a sensed human, 0 for an empty slot.
        """
        cfg = self.cfg
        m = robot.shape[0]
        # constant-velocity intention, docs/definitions.md §6: p + v i pred_dt, i = 0..pred_steps
        horizon: torch.Tensor = self.horizon  # type: ignore[assignment]
        edges = (
            neighbor_position[:, :, None, :]
            + neighbor_velocity[:, :, None, :] * horizon[None, None, :, None]
        )
        edges = edges.reshape(m, -1, cfg.edge_features)
        valid = neighbor_mask > 0.5
        edges = torch.where(valid[:, :, None], edges, torch.full_like(edges, cfg.pad_value))
        # slot K: the dummy edge, attended only when nobody is sensed
        dummy = robot.new_full((m, 1, cfg.edge_features), cfg.pad_value)
        edges = torch.cat([edges, dummy], dim=1)
        attend = torch.cat([valid, ~valid.any(dim=1, keepdim=True)], dim=1)
        e = self.edge_embed(edges)
        s = self.spatial_linear(self.hh_attn(e, attend))  # (M, K+1, spatial_dim)
        r = self.robot_linear(robot)  # (M, robot_dim)
        # robot-human attention: softmax_j(q(r) . k(s_j) / sqrt(d)) over the attended humans
        scores = (self.rh_key(s) @ self.rh_query(r)[:, :, None])[:, :, 0]
        scores = scores * (1.0 / math.sqrt(cfg.rh_attn_dim))
        weights = torch.softmax(scores.masked_fill(~attend, -1e9), dim=1)
        attended = (weights[:, :, None] * s).sum(dim=1)
        return torch.cat([self.robot_embed(r), self.edge_summary(attended)], dim=1)

    def step(
        self,
        robot: torch.Tensor,
        neighbor_position: torch.Tensor,
        neighbor_velocity: torch.Tensor,
        neighbor_mask: torch.Tensor,
        hidden: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """One step of ``N`` robots: features ``(N, gru_output)`` and the new state ``(N, H)``."""
        x = self.encode(robot, neighbor_position, neighbor_velocity, neighbor_mask)
        y, h = self.gru(x[None], hidden[None])
        return self.output_linear(y[0]), h[0]


def make_head(n_in: int, hidden: int, n_out: int, out_gain: float) -> nn.Sequential:
    """Two ``hidden`` tanh layers and a linear output (CrowdNav++'s actor and critic heads)."""
    return nn.Sequential(
        _init(nn.Linear(n_in, hidden), math.sqrt(2)),
        nn.Tanh(),
        _init(nn.Linear(hidden, hidden), math.sqrt(2)),
        nn.Tanh(),
        _init(nn.Linear(hidden, n_out), out_gain),
    )


ACTION_GAIN = 0.01  # small initial action means: PPO starts from the isotropic Gaussian
VALUE_GAIN = 1.0


class IntentionGRUPolicy(nn.Module):
    """The inference policy: trunk, actor head and the Gaussian's log-std (what ships).

    ``forward`` takes the :data:`INPUT_KEYS` tensors and the GRU state ``(N, gru_hidden)``
    and returns the action mean ``(N, 2)`` (m/s) and the next state.
    """

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.trunk = IntentionGRUNet(cfg)
        self.head = make_head(cfg.gru_output, cfg.head_hidden, 2, ACTION_GAIN)
        self.log_std = nn.Parameter(torch.full((2,), math.log(cfg.init_std)))

    def forward(
        self,
        robot: torch.Tensor,
        neighbor_position: torch.Tensor,
        neighbor_velocity: torch.Tensor,
        neighbor_mask: torch.Tensor,
        hidden: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Action mean ``(N, 2)`` (m/s) and next GRU state ``(N, gru_hidden)``."""
        feat, h = self.trunk.step(
            robot, neighbor_position, neighbor_velocity, neighbor_mask, hidden
        )
        return self.head(feat), h


CHECKPOINT_FORMAT = 1


def save_policy(
    policy: IntentionGRUPolicy, path: str | Path, meta: Mapping[str, Any] | None = None
) -> Path:
    """Write a shippable checkpoint: the state dict, the model config and ``meta``.

    The file holds only tensors, strings and numbers, so that it loads with
    ``torch.load(weights_only=True)``; it is written to a temporary file and renamed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    blob = {
        "format": CHECKPOINT_FORMAT,
        "kind": "intention_gru",
        "model_config": to_dict(policy.cfg),
        "state_dict": {k: v.detach().cpu().clone() for k, v in policy.state_dict().items()},
        "meta": dict(meta or {}),
    }
    tmp = path.with_name(path.name + ".tmp")
    torch.save(blob, tmp)
    tmp.replace(path)
    return path


def load_policy(path: str | Path) -> tuple[IntentionGRUPolicy, dict[str, Any]]:
    """Read a checkpoint written by :func:`save_policy` (``weights_only=True``: no pickle code).

    Returns the policy (eval mode, CPU) and the checkpoint's ``meta``.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such IntentionGRU checkpoint")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the same user error
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"{path}: not a readable torch checkpoint ({first})") from None
    if not isinstance(blob, dict) or blob.get("kind") != "intention_gru":
        raise ConfigError(
            f"{path}: not an IntentionGRU policy checkpoint (a training checkpoint? export it "
            "with crowdbench train CONFIG --out RUN --export-from STATE)"
        )
    if blob.get("format") != CHECKPOINT_FORMAT:
        raise ConfigError(
            f"{path}: checkpoint format {blob.get('format')}, expected {CHECKPOINT_FORMAT}"
        )
    cfg = build(ModelConfig, blob["model_config"], str(path))
    policy = IntentionGRUPolicy(cfg)
    try:
        policy.load_state_dict(blob["state_dict"])
    except (RuntimeError, KeyError, TypeError) as exc:
        first = str(exc).strip().splitlines()[0]
        raise ConfigError(f"{path}: weights do not fit the model config ({first})") from None
    policy.eval()
    return policy, dict(blob.get("meta", {}))


def count_parameters(module: nn.Module) -> int:
    """Number of trainable values of ``module``."""
    return sum(p.numel() for p in module.parameters() if p.requires_grad)
