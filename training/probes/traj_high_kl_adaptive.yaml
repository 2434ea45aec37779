# Probe: does a KL-adaptive learning rate stop the late fall of the _Traj runs?
# (planners/checkpoints/README.md, "Extension toward 2e7 steps"). Every run fell after about
# 1e7 steps at the fixed lr 4e-5 while its action std shrank (0.18 -> 0.12 m/s, 0.07 for the
# base runs); at a fixed rate a parameter step moves a Gaussian policy by a KL that grows as 1
# / std^2, so the late updates are the largest. intention_gru_traj_high fell to 77.6 % / 21.0
# % (500 episodes) by 8e6. This probe goes on from its last state before the fall (500
# episodes of seed 500: 84.4 % / 13.8 %, F 0.425), the state at 7,000,320 steps of the run (+
# 5,000,160 of its warm start), under rsl-rl's adaptive schedule, which keeps each update's KL
# near desired_kl; everything else as training/intention_gru_traj_high.yaml.
# The optimizer starts afresh, as in every warm start (its RMSprop statistics too).
# Judged by the deterministic policy on seed 500 (training/evaluate_snapshots.py).
# Launch: crowdbench train training/probes/traj_high_kl_adaptive.yaml \
#           --out runs/probes/traj_high_kl_adaptive
name: probe_traj_high_kl_adaptive
init_from: runs/train/intention_gru_traj_high/checkpoints/step_7000320.pt
planner: intention_gru_traj
scenario: high_density
model:                     # planners/configs/intention_gru_cpu.yaml with init_std 0.5
  name: cpu_std05
  edge_hidden: 32
  attn_dim: 64
  attn_heads: 2
  spatial_dim: 64
  robot_dim: 64
  rh_attn_dim: 32
  gru_embed: 32
  gru_hidden: 64
  gru_output: 64
  head_hidden: 64
  pred_steps: 5
  pred_dt: 0.25
  pad_value: 15.0
  init_std: 0.5            # m/s
# CrowdNav++: success +10, collision -20, discomfort (d - 0.25) 10 dt within 0.25 m, progress 2/m
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.25, discomfort_offset: -0.625,
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 1.0}
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 8000000       # at most: 7e6 + 8e6 + the base run's 5e6 warm start = 2e7
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 500000     # states scored on held-out seed 500
print_every: 50
ppo:
  # rsl-rl's KL schedule (its default), from CrowdNav++'s rate: the one change of this probe
  learning_rate: 4.0e-5
  schedule: adaptive
  desired_kl: 0.01
  optimizer: rmsprop
  rmsprop_alpha: 0.99
  optimizer_eps: 1.0e-5
  gamma: 0.99
  lam: 0.95
  max_grad_norm: 0.5
  num_steps_per_env: 30
  num_learning_epochs: 5
  num_mini_batches: 2
  clip_param: 0.2
  value_loss_coef: 0.5
  entropy_coef: 0.0
