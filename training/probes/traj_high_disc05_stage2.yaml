# Probe: a second draw of the 0.5 m stage for _Traj, from the policy the first one shipped.
# traj_high_disc05_stage.yaml trained the earlier _Traj policy's state 1e6 steps at 1e-5 with
# the 0.5 m discomfort zone and shipped its +7.5e5 snapshot (mean F over held-out seeds
# 502-513 0.652 against 0.637). What _traj(high) still lacks of its high-density target is
# 0.025 of F (0.656 against 0.681 on the board), about 0.7 points of collision. Here the
# shipped policy itself goes on under the same stage, at another torch seed (1): whether a
# second 1e6 steps of the stage, and another draw of its noise, buy that or not.
# Its start differs from the first stage's in one way: a shipped policy file holds the actor
# alone, so the critic's head starts fresh (critic_warmup_steps: the head alone for 6e4 steps;
# planners/checkpoints/README.md, "Probe: is the fresh critic what disturbs").
# Judged as the first stage: the deterministic policy on held-out seeds 502-503 (2 x 500,
# every 2.5e5), the best on 504-513 (10 x 500); shipped only if its mean F over 502-513 beats
# the shipped policy's 0.652. Never the leaderboard seeds 0-9.
# Launch: crowdbench train training/probes/traj_high_disc05_stage2.yaml --out runs/probes/traj_high_disc05_stage2
# Result: on 502-503 F 0.509, 0.618, 0.620, 0.633 at +2.5e5 ... +1e6 against its start's
# 0.671; extended to 2e6 (the same command with --steps 2000000; 4,422 s in all), 0.607,
# 0.691, 0.681, 0.708. +2e6 on 504-513: 92.9 / 7.0 %, F 0.695 against the shipped policy's
# 0.648: shipped as planners/checkpoints/intention_gru_traj_high.pt (--export-from
# step_2000160.pt, with --steps 2000000). On the high_density board 92.8 / 7.1 %, F 0.691
# (was 0.656). Gone on to 2.5e6 after that (--steps 2500000): +2.5e6 scores 0.732 on 502-503 and 0.701 on
# 504-513 (mean 0.706 over 502-513 against the shipped 0.697), shipped in its place
# (--export-from step_2500320.pt, with --steps 2500000); on the boards 91.7 / 8.0 %, F 0.653
# on high_density (below the +2e6 one's 0.691) and 0.779 on low_density (above its 0.770).
# Gone on to 3e6 (--steps 3000000; 5,785 s in all): +2.75e6 0.723 and +3e6 0.675 on
# 502-503, no new candidate; the run ends there (planners/checkpoints/README.md, "Run: a
# second draw of the stage"). Its 2.5e6 state: git checkout 1bec085 --
# training/resume/probe_traj_high_disc05_stage2.
name: probe_traj_high_disc05_stage2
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
# Warm start: the shipped _Traj policy (its actor; its std kept); its steps count. A policy
# file holds no critic: the critic's head starts fresh and trains alone for the first 6e4 steps.
# That file is now this run's own result: to train the run again from its real start, first
# put back the one it started from, git checkout b9c087c -- planners/checkpoints/intention_gru_traj_high.pt
# (sha256 de556c38...; 12,250,560 steps, as the shipped JSON's init_steps say).
init_from: planners/checkpoints/intention_gru_traj_high.pt
critic_warmup_steps: 60000
seed: 1                    # torch: initial weights and action samples (the first stage: 0)
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1000000       # probe: a last stage, judged every 2.5e5 steps
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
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
