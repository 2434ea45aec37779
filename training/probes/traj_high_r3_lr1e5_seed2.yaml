# Replicate of traj_high_r3_lr1e5.yaml (a second round of the 1e-5 recipe from the shipped
# intention_gru_traj_high.pt) at torch seed 2: same start, std 0.3, rate 1e-5, other action
# samples. Why: of the recipe's draws so far one gained (the shipped policy's, seed 0 from the
# bde5c30 policy) and the others did not; more draws from the shipped policy, each scored on
# held-out seeds, say how often a draw gains and may find one that does. 3.75e5 steps: every
# gain so far came by +2.5e5.
# Its start: mkdir -p runs/starts && git show a7aa0b0:planners/checkpoints/intention_gru_traj_high.pt \
#              > runs/starts/intention_gru_traj_high_a7aa0b0.pt
# Judged by the deterministic policy on held-out seeds 502-503 of high_density, the best on
# 504-513, never the leaderboard seeds.
# Result (seeds 502-503, 2 x 500 episodes; F at +1.25e5, +2.5e5, +3.75e5): 0.439, 0.397, 0.398
# (85.1 / 13.7, M_cdr 0.250); the start 0.579. Below its start at every snapshot. Not shipped;
# finished (3.75e5 steps, 588 s), nothing kept in git.
# Launch: crowdbench train training/probes/traj_high_r3_lr1e5_seed2.yaml \
#           --out runs/probes/traj_high_r3_lr1e5_seed2
name: probe_traj_high_r3_lr1e5_seed2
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
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.25, discomfort_offset: -0.625,
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 1.0}
init_from: runs/starts/intention_gru_traj_high_a7aa0b0.pt
warm_start_std: 0.3       # m/s, the source's own (0.30) set again (then learned)
seed: 2                    # torch: action samples (the weights are the start's)
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 375000        # probe: every gain so far came by +2.5e5; judged every 1.25e5
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 125000
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # From 7e6 steps of the policy's training on (a warm start's counted, so from this run's
  # first step): 1e-5, a quarter of the 4e-5 (CrowdNav++'s arguments.py rate) that the four
  # shipped runs and every earlier fine-tune use from there.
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
