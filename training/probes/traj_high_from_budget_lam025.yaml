# Probe: the fork of traj_high_from_budget.yaml (torch seed 0) at a smaller curvature scale, lam_c 0.25
# (issue 15; SPEC 5 leaves lam_c to the sweep, which had probed 1 and 3). At lam_c 1 the fork, against
# its own start (budget_base_high.yaml at +3e6), bought 2.7 points of M_cdr for 0.9 points of
# collisions on seeds 504-523: F -0.023, 0.028 lost through F_saf and 0.007 gained through F_traj and
# F_comf; at lam_c 3 the earlier probes smoothed more and lost more safety. This probe and its twin
# (lam_c 0.5) measure the trade below 1: everything else as the lam_c 1 fork, the same
# start, torch seed and 1,500,000 steps (the lineage's budget: 13,750,560 + 1,500,000 = 15,250,560).
# Judged by the fixed rule (docs/definitions.md section 6): the deterministic policy on held-out
# seeds 502-503 (2 x 500) every 5e5 steps, the best on 504-523 (20 x 500) beside the shipped
# policy, by training/compare.py; it replaces it only two standard errors of the paired
# difference above it. Never the leaderboard seeds 0-9.
# Start state, on a fresh clone (the +3e6 snapshot's actor and critic, kept in git at 5bf0312):
#   git checkout 5bf0312 -- training/resume/probe_budget_base_high
#   python training/resume.py restore probe_budget_base_high runs/probes/budget_base_high
#   git rm -rq --cached training/resume/probe_budget_base_high && rm -r training/resume/probe_budget_base_high
# Result (2026-12-24, 3,406 s): on 502-503 F 0.739, 0.717, 0.626 at +5e5, +1e6, +1.5e6 (M_cdr 0.229,
# 0.224, 0.213; its start: 0.730, 0.230). Its best, +5e5, on 504-523: F 0.720 against the shipped
# _traj(high)'s 0.693, paired +0.027 (standard error 0.006): it replaces it (shipped as
# intention_gru_traj_high.pt); against its start (0.718, M_cdr 0.229) +0.002 (0.008), M_cdr -0.0007
# (0.0010): as smooth as its base policy (planners/checkpoints/README.md, "Run: the same fork at a
# smaller curvature scale").
# Launch: crowdbench train training/probes/traj_high_from_budget_lam025.yaml --out runs/probes/traj_high_from_budget_lam025
# Extension past the budget, toward the published 2e7 for every lineage (2026-12-24): this run is the
# shipped intention_gru_traj_high.pt's lineage, so it goes on as the other four did (each budget run's
# config, "Extension past the budget"), from its end state at +1,500,000: crowdbench train
# training/probes/traj_high_from_budget_lam025.yaml --out runs/probes/traj_high_from_budget_lam025
# --steps 6249440 (13,750,560 + 6,249,440 = 20,000,000). Finished at 20,000,160 on 2026-12-24 with
# nothing to ship (planners/checkpoints/README.md, "Runs: every lineage on to the published 2e7";
# curves: training/curves/traj_high_from_budget_lam025.png); its state at 15,907,200 is in git at
# 77764df (training/resume/probe_traj_high_from_budget_lam025).
name: probe_traj_high_from_budget_lam025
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
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 0.25}
min_std: 0.25             # m/s: the base lineage's floor, kept
warm_start_std: 0.5        # m/s: the std raised after the warm start (it is learned from there)
init_from: runs/probes/budget_base_high/checkpoints/step_3000000.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1500000       # the lineage's budget: 13,750,560 + 1,500,000 = 15,250,560
torch_threads: 1           # two probes share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # From 7e6 steps of the policy's training on (its warm starts counted, 13.75e6: so from
  # this run's first step): 1e-5, the rate of the run it forks.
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
