# Probe: a _Traj fine-tune of the shipped intention_gru_high.pt's training state (its run,
# base_high_stdfloor_seed1.yaml, at its end, 10,000,320 steps: actor and critic), the curvature
# term added (w_smooth 0.2, lam_c 1), the run's floor (min_std 0.25) kept and the std raised to
# 0.5 m/s after the warm start. Why: the floored base policy is above every _Traj policy (F
# 0.638 on seeds 504-513 against the shipped _traj(high)'s 0.594), and its quarter-rate
# fine-tune at the floor's std (traj_high_from_floor.yaml) only came level with the shipped
# _Traj policy; the action-std probe found that a fine-tune at a raised std (0.3 or 0.5 m/s)
# improves past its start where one at the shrunken std falls back.
# Judged by the deterministic policy on held-out seeds 502-503 (2 x 500; planned every 5e5
# steps, every 2.5e5 scored), the best on 504-513 (10 x 500); never the leaderboard seeds 0-9.
# This arm: a quarter of the base run's late rate, 1e-5. Its twin traj_high_floor_std05.yaml: 4e-5.
# Launch: crowdbench train training/probes/traj_high_floor_std05_lr1e5.yaml --out runs/probes/traj_high_floor_std05_lr1e5
# (to start it on a fresh machine: git checkout 1046420 -- training/resume/probe_base_high_stdfloor_seed1,
# python training/resume.py restore probe_base_high_stdfloor_seed1 runs/probes/base_high_stdfloor_seed1,
# whose last.pt is the state at 10,000,320, and cp it to checkpoints/step_10000320.pt there).
# Result (2e6 steps, 4,309 s, two runs sharing the cores for the first 1.23e6): seeds 502-503,
# 2 x 500 (success / collision %, M_cdr, F) every 2.5e5: 89.7 / 10.1, 0.201, 0.545; 90.9 / 8.9,
# 0.201, 0.590; 90.6 / 9.3, 0.200, 0.578; 90.1 / 9.9, 0.195, 0.550; 91.7 / 8.1, 0.192, 0.634;
# 92.5 / 7.4, 0.195, 0.660; 90.4 / 9.4, 0.188, 0.572; 90.9 / 8.8, 0.185, 0.607 (its start 90.0 /
# 9.4, 0.221, 0.569; the _Traj policy shipped before 89.8 / 9.2, 0.209, 0.579). Seeds 504-513,
# 10 x 500: +1.5e6 (the best) 91.7 / 8.2 %, 0.184, F 0.632 ± 0.053; +5e5 91.2 / 8.7 %, 0.192,
# 0.604. Mean F over 502-513: 0.637 (+1.5e6), against 0.592 for the _Traj policy shipped before
# and 0.627 for its start: SHIPPED as planners/checkpoints/intention_gru_traj_high.pt
# (--export-from step_1500000.pt, 3,169 s). The run is finished; no resume state is kept.
name: probe_traj_high_floor_std05_lr1e5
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
  # first step): 1e-5, a quarter of the 4e-5 that the shipped base run used from there.
  learning_rate_steps: {7000000: 1.0e-5}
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
