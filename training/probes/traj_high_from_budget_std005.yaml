# Probe: the lam_c 1 fork of traj_high_from_budget.yaml with the action std held at 0.05 m/s (issue 15).
# Every _Traj fine-tune so far ran with the std at or above the lineage's 0.25 m/s floor (0.5 after the
# warm start). At 0.25-0.5 m/s the noise alone turns a step's heading by 0.25-0.5 rad at 1 m/s, so
# nearly every training window is penalised whatever the mean path does; the deterministic policy,
# which the boards play, is 22 % discontinuous on high_density, none of it in free space (0.02 with no
# humans): the jerks are its reactions to the crowd. SPEC 5 names a smaller std as one way to size the
# term against the noise. The one earlier probe of a small std (traj_high_std005.yaml: 0.05 m/s at a
# fixed 4e-5) fell apart; at a fixed rate a step moves a Gaussian policy by a KL that grows as
# (lr / std)^2 under RMSprop ("Extension toward 2e7 steps"), 400 times the fork's there. So here the
# rate is the fork's 1e-5 scaled by std / 0.25, 2.0e-6: an update's KL is the fork's once its std had
# come down to the floor, four times its first updates' (std 0.5), with a term that sees the mean
# path's own jerks (the start's own std is 0.47 m/s). Everything else as the lam_c 1 fork: the same
# start, torch seed, reward and 1,500,000 steps (the lineage's budget: 13,750,560 + 1,500,000 =
# 15,250,560). Its twin holds the std at 0.1 m/s.
# Judged by the fixed rule (docs/definitions.md section 6): the deterministic policy on held-out
# seeds 502-503 (2 x 500) every 5e5 steps, the best of both probes on 504-523 (20 x 500) beside the
# shipped policy, by training/compare.py --smoothness; it replaces it only two standard errors of the
# paired F difference above it, or level on F and smoother by two standard errors of M_cdr. Never the
# leaderboard seeds 0-9.
# Start state, on a fresh clone (the +3e6 snapshot's actor and critic, kept in git at 5bf0312):
#   git checkout 5bf0312 -- training/resume/probe_budget_base_high
#   python training/resume.py restore probe_budget_base_high runs/probes/budget_base_high
#   git rm -rq --cached training/resume/probe_budget_base_high && rm -r training/resume/probe_budget_base_high
# Launch: crowdbench train training/probes/traj_high_from_budget_std005.yaml --out runs/probes/traj_high_from_budget_std005
# Result (2026-12-24): stopped at 747,360 steps, the term not moving (-0.04 a step in the training
# episodes throughout); at +5e5 on 502-503 M_cdr 0.230, F 0.716 (its start: 0.230, 0.730). Followed by
# traj_high_from_budget_std005_kl.yaml, the same under the KL-adaptive rate.
name: probe_traj_high_from_budget_std005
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
min_std: 0.05              # m/s: held at the warm-start std (the lineage's floor was 0.25)
warm_start_std: 0.05       # m/s: the std after the warm start (learned from there, never below min_std)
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
  # this run's first step): 1e-5 x 0.05 / 0.25, the fork's 1e-5 scaled with the std so that an
  # update moves the policy by the same KL (see the header).
  learning_rate_steps: {7000000: 2.0e-6}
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
