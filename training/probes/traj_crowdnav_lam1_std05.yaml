# Probe of the learned-baselines sweep for IntentionGRU_Traj (planners/checkpoints/README.md,
# "Reward sweep"): the chosen base reward (CrowdNav++'s scale) plus the curvature term,
# w_smooth 0.2 (published) and lam_c = 1, from scratch: everything else, seeds included, as
# probe crowdnav_lr3e4_std05, so the two differ by the curvature term alone. It answers
# whether _Traj can train from scratch at this scale (at the published scale it collapsed to
# colliding, docs/definitions.md §5) or needs a warm start from the base policy.
# High density, 1.5e6 steps; judged by the deterministic policy on seed 500
# (training/evaluate_snapshots.py), never by training return or the leaderboard seeds.
# Launch: crowdbench train training/probes/traj_crowdnav_lam1_std05.yaml --out runs/probes/traj_crowdnav_lam1_std05
name: probe_traj_crowdnav_lam1_std05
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
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.25, discomfort_offset: -0.625, discomfort_slope: 2.5, progress: 2.0,
         w_smooth: 0.2, curvature_scale: 1.0}
seed: 0
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds
num_envs: 16
total_steps: 1500000
torch_threads: 1
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 500000
print_every: 50
ppo:
  learning_rate: 3.0e-4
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
