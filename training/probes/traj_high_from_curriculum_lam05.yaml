# Probe: the low -> high _Traj curriculum (traj_high_from_traj_low.yaml) forked at +3.5e6 with the
# curvature term at lam_c 0.5 instead of 1 (issue 15: a _traj(high) with the published M_cdr ordering).
# The curriculum is the one recipe measured that is much smoother than the base policy (M_cdr 0.17
# against 0.23 on held-out seeds), but from 17e6 steps on its collisions sat at 7-8 % on 502-503
# (the shipped _traj(high): 5.5 %), and on the fresh seeds 524-543 its best (+5.25e6) trailed the
# shipped policy by a paired F of 0.028 (standard error 0.013; 7.2 % collisions against 6.1 %). The
# term charges -0.2 lam_c for every discontinuous window, and a dodge makes some: at lam_c 1 it is a
# tax on evasion. This fork and its twin (lam_c 0.25, traj_high_from_curriculum_lam025.yaml) measure whether a smaller
# scale buys the safety back and keeps the smoothness the curriculum learnt on low density.
# Start: the curriculum's training state at +3,500,160 (actor, critic and the std it had there,
# 0.45 m/s: no warm_start_std), 17,500,800 lineage steps with its warm starts (12,000,480 on
# high_density, 2,000,160 on low_density, 3,500,160 on high_density again); it runs the 2,499,360
# its lineage has left of the published 2e7 (17,500,800 + 2,499,360 = 20,000,160).
# Judged by the fixed rule (docs/definitions.md section 6): the deterministic policy on held-out
# seeds 502-503 (2 x 500) of high_density every 5e5 steps, the best on 504-523 (20 x 500) beside
# the shipped intention_gru_traj(high), by training/compare.py --smoothness. Never the leaderboard
# seeds 0-9.
# Start state: runs/probes/traj_high_from_traj_low/checkpoints/step_3500160.pt, kept in git at
# c1681db (training/resume/probe_traj_high_from_traj_low/snapshots/): on a fresh clone, git checkout
# c1681db -- training/resume/probe_traj_high_from_traj_low, then python training/resume.py restore
# probe_traj_high_from_traj_low runs/probes/traj_high_from_traj_low.
# Launch: crowdbench train training/probes/traj_high_from_curriculum_lam05.yaml --out
# runs/probes/traj_high_from_curriculum_lam05
# Result (2026-12-24, 3,314 s beside its twin): on 502-503 (success / collision %, M_cdr, F) +5e5 92.5 / 7.0,
# 0.182, 0.701; +1e6 93.5 / 5.9, 0.177, 0.730 (its best); +1.5e6 91.9 / 7.1, 0.175, 0.705; +2e6 91.4 / 8.0,
# 0.175, 0.670; its end 92.1 / 7.4, 0.173, 0.690. On 504-523 its +1e6 scores F 0.703 against the
# shipped _traj(high)'s 0.720 (-0.017, SE 0.012) at M_cdr 0.175: it passes the symmetric tie-break
# only, below its lam_c 0.25 twin, which was shipped (planners/checkpoints/README.md, "Probes: the
# curriculum forked at a smaller curvature scale").
name: probe_traj_high_from_curriculum_lam05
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
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 0.5}
min_std: 0.25             # m/s: the base lineage's floor, kept
init_from: runs/probes/traj_high_from_traj_low/checkpoints/step_3500160.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 2499360       # the lineage's 2e7: 17,500,800 + 2,499,360 = 20,000,160
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # From 7e6 steps of the policy's training on (its warm starts counted, 17.5e6: so from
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
