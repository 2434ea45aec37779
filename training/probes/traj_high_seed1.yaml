# Replicate of intention_gru_traj_high.yaml (the shipped intention_gru_traj_high.pt's run) on
# base_high_seed1.yaml's run: the _Traj fork of the seed-1 base run, made exactly as the shipped
# one forks intention_gru_high (its 5e6-step snapshot, the curvature term added: w_smooth 0.2,
# lam_c 1, 5e6 more steps under the same schedule), at torch seed 1. Why: the shipped _traj(high)
# misses its F target (0.446 against 0.681 on high_density), every lever tried on it has ended
# at or below it, and it comes from one training seed: this is the recipe's second draw, the one
# fork of the seed-1 pair that could ship beside the shipped base policy (the same reward).
# Launch: crowdbench train training/probes/traj_high_seed1.yaml --out runs/probes/traj_high_seed1
# once base_high_seed1 has passed 5e6 steps.
# Result: level with the shipped run to +4e6 (82 % / 18 %, F 0.336 on held-out seed 500), then
# fell where the shipped run jumped: 56 % / 33 % / 11 % timeouts at +5e6 (F 0.250, the shipped
# policy 0.631 there). Nothing exported (planners/checkpoints/README.md).
name: probe_traj_high_seed1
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
# Warm start: base_high_seed1's state at 5e6 steps (its snapshot); those steps count in the
# budget, so the fork totals 1e7 as the shipped one does.
init_from: runs/probes/base_high_seed1/checkpoints/step_5000160.pt
seed: 1                    # torch: initial weights and action samples (seed 0: the replicated run)
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 5000000       # + the 5,000,160 of the warm start: the issue's least budget, 1e7
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 1000000    # states kept to choose the shipped one on held-out seed 500
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # Added at 6.1-6.7e6 steps (the held-out success of intention_gru_high sat at 43-50 % from
  # 3e6 to 6.4e6 steps, its 4e6 snapshot at 28 %: the rate that made the probes learn fast
  # keeps the late policy moving): from 7e6 steps of the policy's training on (a warm
  # start's counted), CrowdNav++'s own rate (arguments.py: lr 4e-5), for all four runs.
  learning_rate_steps: {7000000: 4.0e-5}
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
