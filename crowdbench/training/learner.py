"""What a learned planner plugin gives ``crowdbench train``: its :class:`Learner`.

The training core (the VecEnv, PPO, the runner, checkpoints, export) knows no network. A
planner that can be trained names its learner in a class attribute, as a ``"module:attribute"``
string, so that importing the planner never imports the training stack::

    class MyPolicy(Planner):
        learner = "my_package.training:LEARNER"

and ``my_package/training.py`` builds a :class:`Learner`: the rsl-rl model class and the config
of its actor and critic (chosen by ``class_name``, as rsl-rl chooses its models), the
observation groups the model reads and the adapter that makes them from the robots'
observations, and how a trained actor is saved as the planner's checkpoint and exported.
``crowdbench train`` finds it from the config's ``planner``: :func:`learner_of`.
"""

from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from crowdbench.config import ConfigError

Inputs = Callable[[Mapping[str, np.ndarray], int], dict[str, np.ndarray]]
"""``(observations of N robots, neighbour slots K) -> {group: (N, ...) float32 array}``."""


@dataclasses.dataclass(frozen=True)
class Learner:
    """How a learned planner is trained, saved and exported (see the module docstring).

    Attributes:
        input_keys: the observation groups the model reads, in its argument order.
        inputs: makes those groups from stacked robot observations
            (:mod:`crowdbench.observation`'s keys) with ``K`` neighbour slots: the VecEnv
            calls it every step, so the model sees in training what the planner computes when
            it acts.
        model_config: a model size name, a YAML path or a mapping -> the model's config
            (a dataclass of :mod:`crowdbench.config` fields; it must have ``init_std``, the
            initial action std in m/s).
        rsl_models: ``(model config as a dict, share_trunk) -> {"actor": cfg, "critic": cfg}``,
            rsl-rl model configs with their ``class_name``. The actor's model must provide
            ``to_policy()`` (the shippable inference module) and ``cfg`` (its model config);
            with ``share_trunk`` the actor must have a ``trunk`` the critic is handed.
        save_policy: ``(policy, path, meta) -> path``: writes the planner's checkpoint.
        export_onnx: ``(checkpoint, out_path) -> out_path``, or ``None`` where the planner
            has no ONNX export.
        load_policy: ``path -> (policy, meta)``: reads the planner's checkpoint, so that a run
            can start from a shipped policy (``init_from: NAME.pt``; the actor's model must
            then provide ``from_policy(policy)``, the inverse of ``to_policy()``), or ``None``
            where runs start only from training states.
    """

    input_keys: tuple[str, ...]
    inputs: Inputs
    model_config: Callable[[Any], Any]
    rsl_models: Callable[[dict[str, Any], bool], dict[str, dict[str, Any]]]
    save_policy: Callable[[Any, Path, Mapping[str, Any]], Path]
    export_onnx: Callable[[str | Path, str | Path], Path] | None = None
    load_policy: Callable[[Path], tuple[Any, dict[str, Any]]] | None = None


def learner_of(planner: str) -> Learner:
    """The :class:`Learner` of the registered planner ``planner``.

    Raises:
        ConfigError: the planner is unknown, names no learner, or its learner cannot be
            imported or is not a :class:`Learner`.
    """
    from crowdbench.registry import UnknownPlannerError, resolve

    try:
        cls = resolve(planner)
    except UnknownPlannerError as exc:
        raise ConfigError(f"planner: {exc}") from None
    where = getattr(cls, "learner", None)
    if not where:
        raise ConfigError(
            f"planner {planner!r} cannot be trained: its class names no `learner` "
            "(see crowdbench.training.learner)"
        )
    module, _, attribute = str(where).partition(":")
    try:
        found = getattr(importlib.import_module(module), attribute)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f"planner {planner!r}: learner {where!r} not found: {exc}") from None
    if not isinstance(found, Learner):
        raise ConfigError(f"planner {planner!r}: {where!r} is not a crowdbench Learner")
    return found


def observation_groups(obs: Mapping[str, np.ndarray], max_neighbors: int) -> dict[str, np.ndarray]:
    """Every observation array as a float32 group, neighbour arrays cut to ``K`` slots.

    What the VecEnv emits for a learner-less run (a user's own model reading the raw
    observation).
    """
    out = {}
    for key, value in obs.items():
        arr = np.asarray(value)
        if key.startswith("neighbor_"):
            arr = arr[:, :max_neighbors]
        out[key] = np.ascontiguousarray(arr, np.float32)
    return out
