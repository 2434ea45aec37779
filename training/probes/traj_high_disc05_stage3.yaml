# Run: a third draw of _Traj's 0.5 m stage, within the budget (issue 15). The shipped
# _traj(high) is the second draw (traj_high_disc05_stage2.yaml, torch seed 1) at +2.5e6 of 3e6;
# it misses both F targets (0.653 against 0.681 on high_density, 0.779 against 0.897 on
# low_density), its stage has plateaued, and its lineage has the whole budget (15,250,560). The
# one lever the sweep left that fits the budget is another draw of the same stage from the same
# start: torch seed 2, the same 3e6 steps, so this lineage also ends at 15,250,560. It measures
# how much of the second draw's result is its draw.
# Judged by the fixed rule (docs/definitions.md section 6): the deterministic policy on held-out
# seeds 502-503 (2 x 500) every 5e5 steps, the best on 504-523 (20 x 500) beside the shipped
# policy, by training/compare.py; it replaces it only two standard errors of the paired
# difference above it. Never the leaderboard seeds 0-9.
# Launch: crowdbench train training/probes/traj_high_disc05_stage3.yaml --out runs/probes/traj_high_disc05_stage3
# Result (2026-12-24, 5,991 s): on 502-503 F 0.501, 0.638, 0.679, 0.679, 0.693, 0.676 at +5e5 ... +3e6
# (the shipped second draw: 0.732 there); its best, +2.5e6, on 504-523: F 0.665 against the shipped
# policy's 0.693, paired -0.028 (standard error 0.013), M_cdr 0.193 against 0.208: it does not
# replace it (planners/checkpoints/README.md, "Run: a third draw").
name: probe_traj_high_disc05_stage3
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
min_std: 0.25             # m/s: the base run's floor, kept
# Warm start: the second draw's start, the _Traj policy shipped at b9c087c (its actor; its std
# kept; 12,250,560 steps, which count). Put it where this path says first:
#   mkdir -p runs/starts && git show b9c087c:planners/checkpoints/intention_gru_traj_high.pt \
#     > runs/starts/intention_gru_traj_high_b9c087c.pt     (sha256 de556c38...)
# A policy file holds no critic: the critic's head starts fresh and trains alone for 6e4 steps.
init_from: runs/starts/intention_gru_traj_high_b9c087c.pt
critic_warmup_steps: 60000
seed: 2                    # torch: the first draw 0, the second (shipped) 1
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 3000000       # the lineage's budget: 12,250,560 + 3e6 = 15,250,560
torch_threads: 1           # beside the boards or the scoring: one core each
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 500000
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # From 7e6 steps of the policy's training on (its warm starts counted, 12.25e6: so from
  # this run's first step): 1e-5, the rate of the stage it continues.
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
