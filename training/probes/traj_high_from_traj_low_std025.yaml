# Probe: traj_high_from_traj_low.yaml (the smooth low-density _Traj policy trained on high density by
# the lam_c 1 fork's recipe) with its std raised from 0.10 to the 0.25 m/s floor only, not to 0.5
# (issue 15). That run, within the budget, ended 90.5 / 9.0 % with M_cdr 0.183 on held-out seeds
# 502-503 (F 0.610; the shipped _traj(high) 0.739 there, M_cdr 0.229), still climbing, after its first
# 2.5e5 steps had cost it safety (76.1 / 23.8 % -> 64.6 / 29.7 %, M_cdr 0.200 -> 0.287) as every
# fine-tune raised to 0.5 m/s has: the std raise is the suspect. Everything else as that run: the
# same start, torch seed, reward, floor and 1,249,920 steps (the lineage's budget: 14,000,640 +
# 1,249,920 = 15,250,560).
# Judged by the fixed rule (docs/definitions.md section 6) as a challenger to the shipped
# intention_gru_traj(high): the deterministic policy on held-out seeds 502-503 (2 x 500) of
# high_density every 2.5e5 steps, the best on 504-523 (20 x 500) beside the shipped policy, by
# training/compare.py --smoothness. Never the leaderboard seeds 0-9.
# Start state, on a fresh clone (kept in git at 5bf0312):
#   git checkout 5bf0312 -- training/resume/probe_budget_traj_low
#   python training/resume.py restore probe_budget_traj_low runs/probes/budget_traj_low
#   git rm -rq --cached training/resume/probe_budget_traj_low && rm -r training/resume/probe_budget_traj_low
# Launch: crowdbench train training/probes/traj_high_from_traj_low_std025.yaml --out runs/probes/traj_high_from_traj_low_std025
# Result (2026-12-24, beside the extension of traj_high_from_traj_low.yaml): on 502-503 +2.5e5 73.1 /
# 22.8 %, M_cdr 0.269; +5e5 81.4 / 17.8, 0.193, F 0.368; +7.5e5 87.6 / 11.4, 0.178, 0.503; +1e6 89.7 /
# 9.4, 0.175, 0.593; its end 89.5 / 9.7, 0.179, 0.579: where the 0.5 m/s run ended (0.610). Nothing
# shipped (1,743 s).
name: probe_traj_high_from_traj_low_std025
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
# CrowdNav++'s scale with its discomfort rule at 0.5 m: (d - 0.5) 10 dt = -1.25 + 2.5 d within 0.5 m
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.5, discomfort_offset: -1.25,
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 1.0}
min_std: 0.25             # m/s: the base lineage's floor, kept
warm_start_std: 0.25       # m/s: the std raised to the floor only (it is learned from there)
init_from: runs/probes/budget_traj_low/checkpoints/step_1500000.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1249920       # the lineage's budget: 14,000,640 + 1,249,920 = 15,250,560
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # From 7e6 steps of the policy's training on (its warm starts counted, 14.0e6: so from
  # this run's first step): 1e-5, the rate of the fork and of the start's own run.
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
