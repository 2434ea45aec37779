"""Training the learned baselines (docs/definitions.md §5-6) with rsl-rl PPO.

* :mod:`crowdbench.training.vec_env`: :class:`CrowdVecEnv`, B crowd worlds as an rsl-rl
  ``VecEnv`` (the crowd of every world driven by one batched planner call per group);
* :mod:`crowdbench.training.rsl`: the IntentionGRU model as an rsl-rl model, PPO with the
  optimizer's settings, and a runner with callbacks and resumable atomic checkpoints;
* :mod:`crowdbench.training.train`: :func:`train` from a YAML config (``training/*.yaml``),
  the ``crowdbench train`` command, the export of shippable checkpoints;
* :mod:`crowdbench.training.curves`: the learning-curve figure from a run's progress log;
* :mod:`crowdbench.training.export`: ONNX export with the GRU state as input and output.

The network itself lives beside its planner, in :mod:`planners.intention_gru.model`.
"""
