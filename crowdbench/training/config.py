"""A training run's config: :class:`TrainConfig` (``training/*.yaml``) and its rsl-rl form.

Every key of a training config is declared here, with its unit and doc; an unknown key is an
error naming the file. :func:`rsl_config` turns a config into rsl-rl's runner config, the
models' part coming from the planner's :class:`crowdbench.training.learner.Learner`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Literal

from crowdbench.config import (
    FILE_NAME,
    ConfigError,
    build,
    param,
    read_yaml,
    to_dict,
)
from crowdbench.scenario import Scenario, resolve_scenario
from crowdbench.training.learner import learner_of


@dataclasses.dataclass(frozen=True)
class PPOConfig:
    """PPO hyperparameters: CrowdNav++'s published ones by default (docs/definitions.md §6)."""

    learning_rate: float = param(4e-5, gt=0.0, doc="optimizer learning rate")
    optimizer: Literal["rmsprop", "adam", "adamw", "sgd"] = param(
        "rmsprop", doc="torch optimizer (rsl-rl's names)"
    )
    rmsprop_alpha: float = param(0.99, gt=0.0, lt=1.0, doc="RMSProp smoothing constant alpha")
    optimizer_eps: float = param(1e-5, gt=0.0, doc="optimizer eps (RMSProp, Adam)")
    gamma: float = param(0.99, gt=0.0, le=1.0, doc="discount factor (per 0.25 s step)")
    lam: float = param(0.95, ge=0.0, le=1.0, doc="GAE lambda")
    max_grad_norm: float = param(0.5, gt=0.0, doc="gradient clipping norm")
    num_steps_per_env: int = param(30, ge=1, doc="rollout steps per env per iteration")
    num_learning_epochs: int = param(5, ge=1, doc="PPO epochs per iteration")
    num_mini_batches: int = param(2, ge=1, doc="mini-batches per epoch (split over envs)")
    clip_param: float = param(0.2, gt=0.0, doc="PPO ratio clip")
    value_loss_coef: float = param(0.5, ge=0.0, doc="value loss coefficient")
    entropy_coef: float = param(0.0, ge=0.0, doc="entropy bonus coefficient")
    use_clipped_value_loss: bool = param(True, doc="clip the value update like the ratio")
    schedule: Literal["fixed", "adaptive"] = param(
        "fixed", doc="learning-rate schedule (adaptive: rsl-rl's KL-based)"
    )
    desired_kl: float = param(0.01, gt=0.0, doc="target KL of the adaptive schedule")
    learning_rate_steps: dict[int, float] = param(
        factory=dict,
        unit="env steps: rate",
        doc="later fixed rates: from each count of env steps on (of the policy's whole "
        "training, a warm start's init_steps included), its rate; {} keeps learning_rate",
    )

    def __post_init__(self) -> None:
        for steps, rate in self.learning_rate_steps.items():
            if steps < 1 or not rate > 0:
                raise ValueError(
                    f"learning_rate_steps: {steps}: {rate}: expected steps >= 1 and a rate > 0"
                )
        if self.learning_rate_steps and self.schedule != "fixed":
            raise ValueError("learning_rate_steps needs schedule: fixed")


def learning_rate_at(ppo: dict[str, Any], steps: int) -> float:
    """The learning rate of ``ppo`` (a :class:`PPOConfig` as a dict) after ``steps`` env steps."""
    rate = float(ppo.get("learning_rate", PPOConfig.learning_rate))
    changes = sorted((int(k), float(v)) for k, v in (ppo.get("learning_rate_steps") or {}).items())
    for start, later in changes:
        if start <= steps:
            rate = later
    return rate


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """One training run of a learned planner's policy (``training/*.yaml``)."""

    name: str = param(
        doc="run name: the exported checkpoint is NAME.pt (a plain file name)", pattern=FILE_NAME
    )
    planner: str = param(
        "intention_gru", doc="registered trainable planner (it names a Learner) the run is for"
    )
    scenario: str = param("high_density", doc="training suite: shipped name or YAML path")
    model: str | dict[str, Any] = param(
        "cpu", doc="model size: cpu | published | a YAML path | a mapping of sizes"
    )
    reward: dict[str, Any] = param(
        factory=dict, doc="overrides of the suite's reward (e.g. w_smooth: 0.2 for _Traj)"
    )
    seed: int = param(0, ge=0, doc="torch seed (initial weights, action sampling)")
    env_seed: int = param(1000, ge=0, doc="training episodes are (env_seed, k)")
    num_envs: int = param(16, ge=1, le=4096, doc="worlds stepped together")
    total_steps: int = param(20_000_000, ge=1, doc="environment steps of the whole run")
    share_trunk: bool = param(True, doc="actor and critic share the trunk (CrowdNav++)")
    checkpoint_minutes: float = param(5.0, unit="min", gt=0.0, doc="wall time between checkpoints")
    snapshot_steps: int = param(
        0,
        ge=0,
        unit="env steps",
        doc="also keep the training state each time the run passes a multiple of this many "
        "steps, as checkpoints/step_<steps>.pt (0: never): a policy from before a late "
        "collapse stays at hand",
    )
    print_every: int = param(20, ge=0, doc="iterations between console summaries (0: never)")
    torch_threads: int = param(
        1,
        ge=0,
        doc="torch intra-op threads (0: torch's default; 2 collapse when a core is busy)",
    )
    update_threads: int = param(
        0,
        ge=0,
        doc="torch threads for the PPO update alone (0: torch_threads); 2 use both cores of "
        "an otherwise idle 2-core machine while the env waits",
    )
    processes: int = param(
        1,
        ge=1,
        le=64,
        doc="training processes, one core each: each steps num_envs / processes of the worlds "
        "and PPO averages their gradients (crowdbench.training.parallel; on 2 vCPUs, 2 gave "
        "x1.04-1.34 env-steps/s at 16-64 worlds: bench/train.py)",
    )
    ppo: PPOConfig = param(factory=PPOConfig, doc="PPO hyperparameters")
    critic_warmup_steps: int = param(
        0,
        ge=0,
        unit="env steps",
        doc="for this many env steps of the run (a warm start's not counted) the PPO updates "
        "train the critic's head alone, the actor (trunk, action head, std) held as it began: "
        "a fresh critic learns a warm-started policy's values before its gradients reach the "
        "trunk the actor reads (0: both from the first update on)",
    )
    init_from: str | None = param(
        None,
        doc="start from the actor and critic weights of another run's training checkpoint "
        "(its checkpoints/last.pt), or from the actor of a planner's policy checkpoint (a "
        "shipped NAME.pt; the critic starts fresh); its steps are recorded, not counted in "
        "total_steps",
    )
    warm_start_std: float | None = param(
        None,
        gt=0.0,
        unit="m/s",
        doc="after a warm start (init_from), set the action std of every action dimension to "
        "this, where the source's was (null: keep the source's); it is still learned from "
        "there. PPO shrinks the std over a run; a fine-tune at the shrunken std explores "
        "too little to improve (planners/checkpoints/README.md, the action-std probe)",
    )

    min_std: float | None = param(
        None,
        gt=0.0,
        unit="m/s",
        doc="a floor on the actor's Gaussian std in every action dimension for the whole run "
        "(rsl-rl's std_range): the std is learned down to this and then held at it (a clamp "
        "passes no gradient, so a std at the floor stays there); the one sampled from and "
        "scored is never below it (null: no floor). PPO shrinks the std over a run, 0.5 -> 0.135 "
        "m/s in the shipped ones, and a fine-tune explores more once it is raised again "
        "(planners/checkpoints/README.md, the action-std probe); the policy a planner plays is "
        "the mean action, which the floor does not touch",
    )

    def __post_init__(self) -> None:
        if self.warm_start_std is not None and self.init_from is None:
            raise ValueError("warm_start_std needs init_from: a run from scratch has init_std")
        if (
            self.min_std is not None
            and self.warm_start_std is not None
            and self.warm_start_std < self.min_std
        ):
            raise ValueError(
                f"warm_start_std {self.warm_start_std:g} m/s is below min_std {self.min_std:g} "
                "m/s: the floor would replace it"
            )


def load_config(path: str | Path) -> TrainConfig:
    """Read and validate a training config YAML."""
    return build(TrainConfig, read_yaml(path, "training config"), str(path))


def training_scenario(cfg: TrainConfig) -> Scenario:
    """The training suite with the config's reward overrides applied (validated)."""
    spec = resolve_scenario(cfg.scenario)
    if not cfg.reward:
        return spec
    reward = {**spec.to_dict()["reward"], **cfg.reward}
    return spec.replace(reward=reward)


def rsl_config(cfg: TrainConfig) -> dict[str, Any]:
    """The rsl-rl runner config of a training config."""
    p = cfg.ppo
    learner = learner_of(cfg.planner)
    model = to_dict(learner.model_config(cfg.model))
    keys = list(learner.input_keys)
    optimizer_cfg: dict[str, Any] = {"eps": p.optimizer_eps}
    if p.optimizer == "rmsprop":
        optimizer_cfg["alpha"] = p.rmsprop_alpha
    if p.optimizer == "sgd":
        optimizer_cfg = {}
    return {
        "num_steps_per_env": p.num_steps_per_env,
        "save_interval": 10**12,  # checkpoints are ours (wall clock): see train()
        "run_name": cfg.name,
        "logger": "tensorboard",
        "check_for_nan": True,
        "obs_groups": {"actor": keys, "critic": list(keys)},
        "algorithm": {
            "class_name": "crowdbench.training.rsl:CrowdPPO",
            "optimizer": p.optimizer,
            "optimizer_cfg": optimizer_cfg,
            "update_threads": cfg.update_threads,
            "learning_rate": p.learning_rate,
            "gamma": p.gamma,
            "lam": p.lam,
            "max_grad_norm": p.max_grad_norm,
            "num_learning_epochs": p.num_learning_epochs,
            "num_mini_batches": p.num_mini_batches,
            "clip_param": p.clip_param,
            "value_loss_coef": p.value_loss_coef,
            "entropy_coef": p.entropy_coef,
            "use_clipped_value_loss": p.use_clipped_value_loss,
            "schedule": p.schedule,
            "desired_kl": p.desired_kl,
        },
        **_with_std_floor(learner.rsl_models(model, cfg.share_trunk), cfg.min_std, cfg.planner),
    }


def _with_std_floor(
    models: dict[str, dict[str, Any]], min_std: float | None, planner: str
) -> dict[str, dict[str, Any]]:
    """The learner's rsl-rl model configs, the actor's std clamped to ``[min_std, 1e6]``."""
    if min_std is None:
        return models
    dist = models["actor"].get("distribution_cfg")
    if dist is None:
        raise ConfigError(f"min_std: planner {planner!r}'s actor has no Gaussian to floor")
    actor = {**models["actor"], "distribution_cfg": {**dist, "std_range": [min_std, 1.0e6]}}
    return {**models, "actor": actor}


OPERATIONAL_KEYS = frozenset(
    {
        "total_steps",
        "checkpoint_minutes",
        "snapshot_steps",
        "print_every",
        "torch_threads",
        "update_threads",
        "processes",
    }
)
"""Keys a resumed run may change: how long and how it runs, not what it learns."""


def resume_mismatch(saved: dict[str, Any], cfg: TrainConfig, steps: int = 0) -> list[str]:
    """The keys (outside :data:`OPERATIONAL_KEYS`) where a run folder's saved config differs.

    ``saved`` is the run's ``config.yaml``; an empty list means the run may resume under
    ``cfg``. ``steps`` is how far the policy has trained (a warm start's steps included): a
    ``ppo.learning_rate_steps`` that gives the rates the saved one gave up to there is no
    difference (a later rate change, added mid-run, leaves what was trained as it was).
    """
    now = to_dict(cfg)
    keys = (set(saved) | set(now)) - OPERATIONAL_KEYS
    differ = sorted(k for k in keys if saved.get(k) != now.get(k))
    old_ppo, new_ppo = saved.get("ppo") or {}, now["ppo"]
    if "ppo" in differ and _same_past(old_ppo, new_ppo, steps):
        differ.remove("ppo")
    return differ


def _same_past(old: dict[str, Any], new: dict[str, Any], steps: int) -> bool:
    """Whether two PPO configs differ only in rates for iterations from ``steps`` on.

    An iteration takes the rate of the step count it starts at: those trained so far all
    started before ``steps``.
    """
    rest = [{k: v for k, v in p.items() if k != "learning_rate_steps"} for p in (old, new)]
    if rest[0] != rest[1]:
        return False
    starts = {0} | {int(k) for p in (old, new) for k in (p.get("learning_rate_steps") or {})}
    return all(learning_rate_at(old, s) == learning_rate_at(new, s) for s in starts if s < steps)
