# Run: _Traj as a fork of the shipped intention_gru(high)'s lineage, within the budget (issue 15).
# The shipped _traj(high) forked from the base lineage at 1e7 steps (base_high_stdfloor_seed1.yaml;
# then traj_high_floor_std05_lr1e5.yaml and the 0.5 m stage's draws), and misses both F targets
# (0.653 against 0.681 on high_density, 0.779 against 0.897 on low_density) while the base
# policy since shipped is safer (F 0.708 on high_density; 0.718 against _traj(high)'s 0.693 on
# held-out seeds 504-523). Its own lineage has the whole budget, and more draws of its last stage
# only spread about its level ("Run: a third draw"). What the budget still allows: the recipe that
# made the shipped _Traj policy (the curvature term on a base training state, lr 1e-5, the std
# raised to 0.5 m/s above the 0.25 m/s floor, the 0.5 m zone) forked from the base lineage where
# its shipped policy was chosen, budget_base_high.yaml at +3e6 (13,750,560 steps with its warm
# starts: actor and critic; the optimizer starts afresh, as in every warm start), for the
# 1,500,000 steps that bring this lineage to the budget's 15,250,560. Two draws at once: this one
# (torch seed 1) and traj_high_from_budget.yaml (seed 0).
# Judged by the fixed rule (docs/definitions.md section 6): the deterministic policy on held-out
# seeds 502-503 (2 x 500) every 2.5e5 steps, the best of both draws on 504-523 (20 x 500) beside
# the shipped policy, by training/compare.py; it replaces it only two standard errors of the
# paired difference above it. Never the leaderboard seeds 0-9.
# Start state, on a fresh clone (the +3e6 snapshot's actor and critic, kept in git at 5bf0312):
#   git checkout 5bf0312 -- training/resume/probe_budget_base_high
#   python training/resume.py restore probe_budget_base_high runs/probes/budget_base_high
#   git rm -rq --cached training/resume/probe_budget_base_high && rm -r training/resume/probe_budget_base_high
# Launch: crowdbench train training/probes/traj_high_from_budget_seed1.yaml --out runs/probes/traj_high_from_budget_seed1
# Result (2026-12-24, 2,641 s): on 502-503 F 0.719, 0.715, 0.720, 0.712, 0.709, 0.680 at +2.5e5 ... +1.5e6
# (its start: 0.730; the shipped _traj(high): 0.732). Its best, +7.5e5, on 504-523: F 0.695 against the
# shipped _traj(high)'s 0.693, paired +0.002 (standard error 0.010), M_cdr 0.202 against 0.208, and
# against its start (0.718, M_cdr 0.229) -0.023 (0.0065): it does not replace it (planners/checkpoints/
# README.md, "Run: _Traj forked from the shipped base policy's budget run").
name: probe_traj_high_from_budget_seed1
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
warm_start_std: 0.5        # m/s: the std raised after the warm start (it is learned from there)
init_from: runs/probes/budget_base_high/checkpoints/step_3000000.pt
seed: 1                    # torch: the second draw (the first, traj_high_from_budget.yaml: 0)
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1500000       # the lineage's budget: 13,750,560 + 1,500,000 = 15,250,560
torch_threads: 1           # two draws share the two cores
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
