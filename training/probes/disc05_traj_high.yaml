# Probe run: the _Traj fork of disc05_high (the 0.5 m discomfort zone from scratch, high
# density), made exactly as intention_gru_traj_high.yaml forks intention_gru_high: from the
# base run's 5e6-step snapshot, the curvature term added (w_smooth 0.2, lam_c 1), 5e6 more
# steps under the same schedule. Why: the shipped _traj(high) misses its F target (0.446
# against 0.681 on high_density) mostly on safety and comfort, and the 0.5 m zone measurably
# helped a fine-tune of it (traj_high_discomfort05.yaml against its control); this is the
# pair's test on runs trained with the zone, as the shipped ones were with theirs.
# Result: its best snapshot (+5e6) 79.3 % / 19.3 % on held-out seeds 502-503, F 0.366 against
# the shipped intention_gru_traj_high.pt's 0.455: not adopted (planners/checkpoints/README.md,
# "Run: the 0.5 m zone from scratch").
# Launch: crowdbench train training/probes/disc05_traj_high.yaml --out runs/probes/disc05_traj_high
# once disc05_high has passed 5e6 steps.
name: probe_disc05_traj_high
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
# disc05_high's reward (CrowdNav++'s scale, its discomfort rule (d - d_disc) 10 dt at d_disc
# 0.5 m) plus the curvature term as intention_gru_traj_high.yaml has it: w_smooth 0.2, lam_c 1
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.5, discomfort_offset: -1.25,
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 1.0}
# Warm start: disc05_high's state at 5e6 steps (its snapshot), as intention_gru_traj_high
# forks from intention_gru_high's; those steps count in the budget, so each totals 1e7.
init_from: runs/probes/disc05_high/checkpoints/step_5000160.pt
seed: 0                    # torch: initial weights and action samples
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
