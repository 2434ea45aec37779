# Probe: traj_high_from_budget_std005.yaml (the lam_c 1 _Traj fork with the action std held at 0.05 m/s)
# under rsl-rl's KL-adaptive rate instead of a fixed one (issue 15). The fixed-rate pair (4e-6 at 0.1,
# 2e-6 at 0.05 m/s: the fork's 1e-5 scaled with the std) did not move: over 7.5e5 steps the training
# episodes' curvature term stayed at -0.042 and -0.040 a step, and at +5e5 the deterministic policy
# was as smooth as its start on held-out seeds 502-503 (M_cdr 0.231 and 0.230; the start 0.230), so
# both were stopped there. Scaling the rate with the std had made each update's KL tiny. The
# adaptive rate holds each update's KL near 0.01 whatever the std; on a _Traj state at std 0.1 m/s
# it settled at 1.6-2e-5 and held the policy's safety over 3.45e6 steps ("Probes: a KL-adaptive
# rate from the states before the fall"). Everything else as the fixed-rate probe: the same start,
# torch seed, reward, std floor and 1,500,000 steps (the lineage's budget: 13,750,560 + 1,500,000 =
# 15,250,560). Its twin holds the std at 0.1 m/s.
# Judged by the fixed rule (docs/definitions.md section 6): the deterministic policy on held-out
# seeds 502-503 (2 x 500) every 5e5 steps, the best of the probes on 504-523 (20 x 500) beside the
# shipped policy, by training/compare.py --smoothness; it replaces it only two standard errors of the
# paired F difference above it, or level on F and smoother by two standard errors of M_cdr. Never the
# leaderboard seeds 0-9.
# Start state, on a fresh clone (the +3e6 snapshot's actor and critic, kept in git at 5bf0312):
#   git checkout 5bf0312 -- training/resume/probe_budget_base_high
#   python training/resume.py restore probe_budget_base_high runs/probes/budget_base_high
#   git rm -rq --cached training/resume/probe_budget_base_high && rm -r training/resume/probe_budget_base_high
# Launch: crowdbench train training/probes/traj_high_from_budget_std005_kl.yaml --out runs/probes/traj_high_from_budget_std005_kl
# Result (2026-12-24): the rate sat at its 1e-5 floor throughout; stopped at 783,360 steps, its path
# getting jerkier: +5e5 on 502-503 91.4 / 7.5 %, M_cdr 0.251, F 0.672 (its start: 0.230, 0.730).
# Nothing shipped (planners/checkpoints/README.md, "Probes: the _Traj fork at a small action std").
name: probe_traj_high_from_budget_std005_kl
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
  # rsl-rl's KL schedule (its default): the rate goes up or down by 1.5 after each update to hold
  # the update's KL near desired_kl, within [1e-5, 1e-2]; it starts at the fork's 1e-5.
  learning_rate: 1.0e-5
  schedule: adaptive
  desired_kl: 0.01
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
