# Probe (nothing ships from it): the shipped intention_gru_traj_high.pt's training state (the lam_c 0.25
# fork of the curriculum at +1,000,320, 18,501,120 lineage steps) trained on with a time cost of
# 0.2 per step (reward.time_cost, not a published term), everything else as its run
# (traj_high_from_curriculum_lam025.yaml). Issue 15: on low_density 177 of the policy's 180
# collisions with humans are with a human the flow placed onto the robot, and it spends 6.7 s an
# episode 3.3-5.5 m from (1, 1), where the flow places them (orca 4.7 s): does a cost on time give
# a faster crossing that meets fewer placements, and at what price at high density?
# Judged on seeds 502-503 (2 x 500) of high_density (training/evaluate_snapshots.py) and of
# low_density (crowdbench run with the exported snapshot), with crowdbench collisions --ceiling.
# Start state: runs/probes/traj_high_from_curriculum_lam025/checkpoints/step_1000320.pt (this
# machine's; its chain is training/lineages.yaml's intention_gru_traj_high).
# Launch: crowdbench train training/probes/traj_high_time02.yaml --out runs/probes/traj_high_time02
name: probe_traj_high_time02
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
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 0.25,
         time_cost: 0.2}
min_std: 0.25             # m/s: the base lineage's floor, kept
init_from: runs/probes/traj_high_from_curriculum_lam025/checkpoints/step_1000320.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1000320       # of the 1,499,040 the lineage has left of 2e7 (18,501,120 at the start)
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
