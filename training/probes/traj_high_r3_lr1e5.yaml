# Probe: a second round of traj_high_r2_lr1e5.yaml's recipe (std 0.3 m/s, rate 1e-5, the
# shipped reward), from the policy that recipe made (intention_gru_traj_high.pt shipped at
# a7aa0b0, 1.2e7 steps). Why: the recipe's one round lifted held-out F 0.525 -> 0.579 (seeds
# 502-503) in its first 2.5e5 steps; a second round says whether the gain adds up or that was
# the ceiling of this reward and model. Snapshots every 1.25e5 steps (the gain came early).
# Its start: mkdir -p runs/starts && git show a7aa0b0:planners/checkpoints/intention_gru_traj_high.pt \
#              > runs/starts/intention_gru_traj_high_a7aa0b0.pt
# Judged by the deterministic policy on held-out seeds 502-503 of high_density, the best on
# 504-513, never the leaderboard seeds.
# Result (seeds 502-503, 2 x 500 episodes; F at +1.25e5 ... +1e6): 0.576 (90.1 / 8.9, M_cdr
# 0.219), 0.547, 0.497, 0.529, 0.392, 0.503, 0.498, 0.569; the start 0.579 (89.8 / 9.2, 0.209).
# No snapshot above its start: the second round does not add to the first. Not shipped;
# finished (1e6 steps, 852 s), nothing kept in git.
# Launch: crowdbench train training/probes/traj_high_r3_lr1e5.yaml \
#           --out runs/probes/traj_high_r3_lr1e5
name: probe_traj_high_r3_lr1e5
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
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1000000       # probe: judged every 1.25e5 steps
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
