"""Training learned planners (docs/definitions.md §5-6) with rsl-rl PPO: the core, model-agnostic.

* :mod:`crowdbench.training.learner`: :class:`Learner`, what a trainable planner plugin
  provides (its rsl-rl model classes, observation adapter, checkpoint writer, export), found
  from the planner's ``learner`` attribute;
* :mod:`crowdbench.training.vec_env`: :class:`CrowdVecEnv`, B crowd worlds as an rsl-rl
  ``VecEnv`` (the crowd of every world driven by one batched planner call per group);
* :mod:`crowdbench.training.rsl`: PPO with the optimizer's settings, and a runner with
  callbacks and resumable atomic checkpoints;
* :mod:`crowdbench.training.config`: :class:`TrainConfig`, every key of a training config
  (``training/*.yaml``), and its rsl-rl runner config;
* :mod:`crowdbench.training.train`: :func:`train` from a config, the ``crowdbench train``
  command, the export of shippable checkpoints;
* :mod:`crowdbench.training.curves`: the learning-curve figure from a run's progress log;
* :mod:`crowdbench.training.export`: ONNX export through the checkpoint's planner's learner.

The IntentionGRU network and its training adapter live beside its planner, in
:mod:`crowdbench_planners.intention_gru.model` and
:mod:`crowdbench_planners.intention_gru.training`.
"""
