# Probe: a _Traj fine-tune of the shipped intention_gru_high.pt's training state (its run,
# base_high_stdfloor_seed1.yaml, at its end, 10,000,320 steps: actor and critic), the curvature
# term added (w_smooth 0.2, lam_c 1), the run's floor (min_std 0.25) kept and the std raised to
# 0.5 m/s after the warm start. Why: the floored base policy is above every _Traj policy (F
# 0.638 on seeds 504-513 against the shipped _traj(high)'s 0.594), and its quarter-rate
# fine-tune at the floor's std (traj_high_from_floor.yaml) only came level with the shipped
# _Traj policy; the action-std probe found that a fine-tune at a raised std (0.3 or 0.5 m/s)
# improves past its start where one at the shrunken std falls back.
# Judged every 5e5 steps by the deterministic policy on held-out seeds 502-503 (2 x 500),
# the best on 504-513 (10 x 500); never the leaderboard seeds 0-9.
# This arm: the base run's late rate, 4e-5. Its twin traj_high_floor_std05_lr1e5.yaml: 1e-5.
# Launch: crowdbench train training/probes/traj_high_floor_std05.yaml --out runs/probes/traj_high_floor_std05
# (to start it on a fresh machine: git checkout 1046420 -- training/resume/probe_base_high_stdfloor_seed1,
# python training/resume.py restore probe_base_high_stdfloor_seed1 runs/probes/base_high_stdfloor_seed1,
# whose last.pt is the state at 10,000,320, and cp it to checkpoints/step_10000320.pt there).
# Result: stopped at 1,230,240 steps (2,633 s, two runs sharing the cores), falling. Seeds
# 502-503, 2 x 500 (success / collision %, M_cdr, F): +5e5 87.1 / 12.9, 0.180, 0.456; +1e6
# 86.0 / 13.9, 0.183, 0.424 (its start 90.0 / 9.4, 0.221, 0.569), where the 1e-5 twin was at
# 0.590 and 0.550: at the full late rate the raised std costs safety it does not win back
# within 1e6 steps. Not shipped; no resume state is kept.
name: probe_traj_high_floor_std05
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
min_std: 0.25             # m/s: the base run's floor, kept
warm_start_std: 0.5        # m/s: the std raised after the warm start (it is learned from there)
# Warm start: the shipped base policy's training state; its steps count (recorded as init_steps).
init_from: runs/probes/base_high_stdfloor_seed1/checkpoints/step_10000320.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 2000000       # probe: a fine-tune, judged every 5e5 steps (snapshots every 2.5e5)
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # From 7e6 steps of the policy's training on (a warm start's counted, so from this run's
  # first step): 4e-5, the rate the shipped base run used from there (the
  # action-std probe's rate).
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
