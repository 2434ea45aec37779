# Probe (control): the shipped intention_gru_traj_high.pt trained on under its own reward
# Why: the shipped intention_gru_traj_high.pt's F (0.446 on high_density, target 0.681) loses
# most to safety and to comfort: 14.7 % of its steps within 0.5 m of a human (the metric's M_dr,
# SPEC 3) and a mean closest distance of about 0.33 m, where CrowdNav++'s reward (the base
# reward of both learned baselines) charges discomfort only within 0.25 m. This pair measures
# what a discomfort zone as wide as the metric's buys: two fine-tunes of the shipped policy on
# high_density at the fixed 4e-5, the same start (its actor; the critic head fresh), torch
# seed and training episodes, one reward term apart. A probe of "another reward" (the issue's
# fallback list), not a baseline: SPEC 5 asks both learned baselines to share the base reward.
# Judged by the deterministic policy on held-out seeds 502-503 of high_density.
# Launch: crowdbench train training/probes/traj_high_discomfort_control.yaml \
#           --out runs/probes/traj_high_discomfort_control
name: probe_traj_high_discomfort_control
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
init_from: planners/checkpoints/intention_gru_traj_high.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1000000       # probe: a fine-tune, judged every 2.5e5 steps
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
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
