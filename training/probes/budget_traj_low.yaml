# Budget: every shipped policy's lineage trained to the same 15,250,560 env steps, the most
# any lineage has had (intention_gru_traj(high): 12,250,560 of warm starts and 3,000,000 of
# its last stage, traj_high_disc05_stage2.yaml; issue 15, "the same budget for each";
# docs/definitions.md section 6). This run goes on from the shipped policy file
# (planners/checkpoints/intention_gru_traj_low.pt, 12,500,640 steps with its warm starts: traj_curriculum_low.yaml's +5e5) for the 2,749,920
# steps that its lineage lacks, under its last stage's reward and std rule, at 1e-5, the rate of
# the high-density stages, which plateaued where 4e-5 fell past 1e7 ("Extension toward 2e7").
# A policy file holds the actor alone: the critic's head starts fresh and trains alone for the
# first 6e4 steps, as traj_high_disc05_stage2.yaml's did.
# Judged by the fixed rule: the deterministic policy on held-out seeds 502-503 (2 x 500) every
# 5e5 steps, the best on 504-523 (20 x 500) beside the shipped policy; it replaces the shipped
# one only with a mean F two standard errors of the paired difference above it. Never the
# leaderboard seeds 0-9.
# The start file is the shipped policy at 3e13cb4: if this run's result is shipped, put the
# start back first with git show 3e13cb4:planners/checkpoints/intention_gru_traj_low.pt > planners/checkpoints/intention_gru_traj_low.pt
# Launch: crowdbench train training/probes/budget_traj_low.yaml --out runs/probes/budget_traj_low
# Extension past the budget, toward the published 2e7 for every lineage (2026-12-24, begun after
# the two high-density lineages' own, budget_base_high.yaml and traj_high_from_traj_low.yaml): from
# its end state at +2,749,920, crowdbench train training/probes/budget_traj_low.yaml --out runs/probes/budget_traj_low
# --steps 7499360 (12,500,640 + 7,499,360 = 20,000,000). Finished at 20,000,160 on 2026-12-24 with
# nothing to ship (planners/checkpoints/README.md, "Runs: every lineage on to the published 2e7";
# curves: training/curves/budget_traj_low.png); its state at 18,488,160 is in git at 983cb3e
# (training/resume/probe_budget_traj_low).
name: probe_budget_traj_low
planner: intention_gru_traj
scenario: low_density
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
  init_std: 0.5            # m/s (the warm start's std is kept)
# CrowdNav++: success +10, collision -20, discomfort (d - 0.25) 10 dt within 0.25 m, progress 2/m
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.25, discomfort_offset: -0.625,
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 1.0}
# no floor under the std: its curriculum had none
init_from: planners/checkpoints/intention_gru_traj_low.pt
critic_warmup_steps: 60000
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md section 6
total_steps: 2749920       # the lineage's steps to 15,250,560
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
print_every: 50
ppo:                       # docs/definitions.md section 6, with the probes' learning rate
  learning_rate: 3.0e-4
  # From 7e6 steps of the policy's training on (its warm starts counted, so from this run's
  # first step): 1e-5.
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
