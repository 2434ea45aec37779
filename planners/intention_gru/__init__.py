"""The ``intention_gru`` and ``intention_gru_traj`` planners: trained IntentionGRU policies.

Both are :class:`IntentionGRU` (the network of :mod:`crowdbench_planners.intention_gru.model`)
loaded with different checkpoints: IntentionGRU was trained with docs/definitions.md §5's base
reward, IntentionGRU_Traj with the curvature term added (``w_smooth`` 0.2). Each comes trained on
the low- and on the high-density suite; ``density`` picks which (default: high). The shipped
checkpoints are ``planners/checkpoints/<name>_<density>.pt``, state dicts loaded with
``torch.load(weights_only=True)`` (never unpickled code), each with a JSON beside it saying how
it was trained.

As a planner it drives any number of robots in one batch (one forward pass a step), keeps each
row's GRU state between steps, and forgets it in :meth:`IntentionGRU.reset` and
:meth:`IntentionGRU.reset_agents`. ``training_scenario`` names the suite its checkpoint was
trained on, for the leaderboard's grouping, and ``training_run`` the model config and the steps
(those of a warm start apart) that made it, for the leaderboard's "Trained on" column.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, ClassVar, Literal

import numpy as np
import torch

from crowdbench.config import param
from crowdbench.planner import Observation, Planner, Sensing

from .model import INPUT_KEYS, load_policy, policy_inputs

CHECKPOINT_DIR = Path(__file__).resolve().parent.parent / "checkpoints"


@dataclasses.dataclass(frozen=True)
class IntentionGRUParams:
    """Parameters of a trained IntentionGRU policy."""

    checkpoint: str | None = param(
        None, doc="policy checkpoint (.pt); null: the shipped one for `density`"
    )
    density: Literal["low", "high"] = param(
        "high", doc="training density of the shipped checkpoint: 'low' or 'high'"
    )
    deterministic: bool = param(True, doc="act with the Gaussian's mean (false: sample it)")
    seed: int = param(0, ge=0, doc="seed of the action samples when not deterministic")
    max_neighbors: int | None = param(
        None, ge=0, doc="neighbour slots observed (null: the scenario's robot setting)"
    )
    torch_threads: int = param(
        1, ge=0, doc="torch intra-op threads set when acting (0: leave torch's setting)"
    )


class IntentionGRU(Planner):
    """CrowdNav++'s attention-graph GRU policy, trained with PPO (docs/definitions.md §6)."""

    Params = IntentionGRUParams
    checkpoint_stem: ClassVar[str] = "intention_gru"
    learner: ClassVar[str | None] = "crowdbench_planners.intention_gru.training:LEARNER"

    def __init__(self, **params: Any) -> None:
        super().__init__(**params)
        p = self.params
        path = Path(p.checkpoint) if p.checkpoint else self.shipped_checkpoint(p.density)
        if not path.is_file():
            raise FileNotFoundError(
                f"{type(self).__name__}: no checkpoint at {path}; train one with "
                f"`crowdbench train training/{self.checkpoint_stem}_{p.density}.yaml` and copy "
                f"its NAME.pt there, or pass checkpoint=PATH"
            )
        self.checkpoint = path
        self.policy, self.meta = load_policy(path)
        self.training_scenario: str = str(
            self.meta.get("training_scenario", f"{p.density}_density")
        )
        self.training_run: dict[str, Any] = {
            "model": self.policy.cfg.name,
            "steps": int(self.meta.get("steps", 0)),
            "init_steps": int(self.meta.get("init_steps", 0)),
        }
        init_suite = self.meta.get("init_scenario")
        if init_suite and init_suite != self.training_scenario:  # a curriculum: say from where
            self.training_run["init_scenario"] = str(init_suite)
        if not self.trained_on_current_suite():
            # the suite's definition changed since (its hash differs): say so on the leaderboard
            self.training_run["earlier_crowd"] = True
        self.hidden = torch.zeros(0, self.policy.cfg.gru_hidden)
        self._generator = torch.Generator().manual_seed(p.seed)

    def provenance(self) -> tuple[str | None, dict[str, Any] | None]:
        """The suite the checkpoint was trained on, and its model, steps and warm start."""
        return self.training_scenario, self.training_run

    def trained_on_current_suite(self) -> bool:
        """Whether the checkpoint was trained on the training suite as it is defined now.

        A checkpoint records its suite's hash (:meth:`Scenario.digest`); a shipped suite
        whose definition changed since gives another hash. A suite that no longer exists, or a
        checkpoint without a hash, counts as trained on another definition.
        """
        from crowdbench.config import ConfigError
        from crowdbench.scenario import resolve_scenario

        recorded = self.meta.get("scenario_hash")
        try:
            current = resolve_scenario(self.training_scenario).digest()
        except ConfigError:
            return False
        return recorded == current

    @classmethod
    def shipped_checkpoint(cls, density: str) -> Path:
        """The shipped checkpoint of this planner trained on ``density``."""
        return CHECKPOINT_DIR / f"{cls.checkpoint_stem}_{density}.pt"

    def sensing(self) -> Sensing:
        """The robot's sensing range; ``max_neighbors`` slots if set."""
        return Sensing(max_neighbors=self.params.max_neighbors, max_obstacles=0)

    def reset(self, n_agents: int, dt: float) -> None:
        """New episode for ``n_agents`` rows: every GRU state to zero."""
        super().reset(n_agents, dt)
        self.hidden = torch.zeros(n_agents, self.policy.cfg.gru_hidden)
        self._generator.manual_seed(self.params.seed)

    def reset_agents(self, rows: np.ndarray) -> None:
        """Zero the GRU state of ``rows`` (their episodes restarted)."""
        with torch.inference_mode():  # the state is an inference tensor once acted on
            self.hidden[torch.as_tensor(np.asarray(rows, dtype=np.int64))] = 0.0

    def act(self, obs: Observation) -> np.ndarray:
        """Desired velocities ``(N, 2)`` (m/s, world frame): one forward pass for all rows."""
        n = obs["position"].shape[0]
        if self.hidden.shape[0] != n:
            raise ValueError(
                f"{type(self).__name__}: {n} rows but reset() was called for {self.hidden.shape[0]}"
            )
        threads = self.params.torch_threads
        if threads and torch.get_num_threads() != threads:
            torch.set_num_threads(threads)
        inputs = policy_inputs(obs, self.params.max_neighbors)
        with torch.inference_mode():  # no autograd bookkeeping: ~15 % off a batch-1 forward
            mean, self.hidden = self.policy(
                *(torch.from_numpy(inputs[k]) for k in INPUT_KEYS), self.hidden
            )
            action = mean
            if not self.params.deterministic:
                noise = torch.randn(mean.shape, generator=self._generator)
                action = mean + noise * self.policy.log_std.exp()
        return action.numpy().astype(np.float64)


class IntentionGRUTraj(IntentionGRU):
    """IntentionGRU_Traj: the same network trained with the curvature reward (w_smooth 0.2)."""

    checkpoint_stem: ClassVar[str] = "intention_gru_traj"
