# Probe: _Traj on high density from the smooth low-density _Traj policy, a curriculum low -> high
# (issue 15: "a curriculum (low density first) is fine if it is documented and counted").
# crowdbench curvature finds the high-density policies' jerks at full speed with no human within
# 0.5 m (15 % of such windows discontinuous), where intention_gru_traj(low) has trained them out
# (2.8 % on low_density, 2.2 % even on high_density; docs/definitions.md section 5, "Where the learned
# paths jerk"); but it collides in 24 % of high-density episodes. This run trains that policy on
# high_density by the lam_c 1 fork's recipe (traj_high_from_budget.yaml: the curvature term at lam_c 1,
# the 0.5 m zone, lr 1e-5, its std raised from 0.10 to 0.5 m/s above a 0.25 m/s floor), to see whether
# it learns the crowd's safety and keeps its smoothness. Its start is the shipped
# intention_gru_traj_low.pt's training state, budget_traj_low.yaml at +1.5e6 (actor and critic;
# 14,000,640 steps with its warm starts: 12,000,480 on high_density, 2,000,160 on low_density), and
# it runs the 1,249,920 steps its lineage has left of the budget's 15,250,560.
# Judged by the fixed rule (docs/definitions.md section 6) as a challenger to the shipped
# intention_gru_traj(high): the deterministic policy on held-out seeds 502-503 (2 x 500) of
# high_density every 2.5e5 steps, the best on 504-523 (20 x 500) beside the shipped policy, by
# training/compare.py --smoothness. Never the leaderboard seeds 0-9.
# Start state, on a fresh clone (kept in git at 5bf0312):
#   git checkout 5bf0312 -- training/resume/probe_budget_traj_low
#   python training/resume.py restore probe_budget_traj_low runs/probes/budget_traj_low
#   git rm -rq --cached training/resume/probe_budget_traj_low && rm -r training/resume/probe_budget_traj_low
# Launch: crowdbench train training/probes/traj_high_from_traj_low.yaml --out runs/probes/traj_high_from_traj_low
# Result (2026-12-24, 1,708 s beside one other run): on 502-503 (success / collision %, M_cdr, F) the
# start 76.1 / 23.8, 0.200, 0.312; +2.5e5 64.6 / 29.7, 0.287, 0.296; +5e5 78.7 / 19.6, 0.223, 0.348;
# +7.5e5 85.5 / 13.3, 0.186, 0.439; +1e6 89.2 / 9.9, 0.181, 0.570; the end (+1,249,920) 90.5 / 9.0,
# 0.183, 0.610 (the shipped _traj(high): 94.2 / 5.5, 0.229, 0.739): below the shipped policy,
# smoother than any high-density policy, still climbing. Its end state is kept as
# checkpoints/step_1249920.pt.
# Extension past the budget (a probe of what more steps give; shippable only once every lineage
# has as many): crowdbench train training/probes/traj_high_from_traj_low.yaml --out
# runs/probes/traj_high_from_traj_low --steps 5999360 (to 20,000,000 with its warm starts). Finished
# at 20,000,160 on 2026-12-24; its best, +5.25e6, ties the shipped policy on 504-523 and misses the
# _Traj tie-break (planners/checkpoints/README.md, "Runs: every lineage on to the published 2e7";
# curves: training/curves/traj_high_from_traj_low.png); its state with that snapshot's weights is in
# git at 98f6d9c (training/resume/probe_traj_high_from_traj_low).
name: probe_traj_high_from_traj_low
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
