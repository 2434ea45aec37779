# Probe: traj_high_r3_lr1e5.yaml (the 1e-5 fine-tune, std 0.3 m/s, from the shipped
# intention_gru_traj_high.pt) with the curvature term's lam_c 3 where the shipped reward has 1.
# Why: what _traj(high) lacks of its F targets is now smoothness and comfort as much as safety
# (at 89.6 / 9.6 it has the published success and collision rates at high density; M_cdr 0.21
# where the published F implies about 0.05). At 4e-5 and std 0.4, lam_c 3
# (traj_high_r2_std04_lam3.yaml) lowered M_cdr by 0.018 on average but cost 1-5 points of
# collisions; at the quarter rate, which held the start's safety in the shipped draw, the trade
# may differ. traj_high_r3_lr1e5.yaml (same start, torch seed, episodes) is its control.
# Its start: mkdir -p runs/starts && git show a7aa0b0:planners/checkpoints/intention_gru_traj_high.pt \
#              > runs/starts/intention_gru_traj_high_a7aa0b0.pt
# Judged by the deterministic policy on held-out seeds 502-503 of high_density, the best on
# 504-513, never the leaderboard seeds.
# Result (seeds 502-503, 2 x 500 episodes; success / collision / timeout %, M_cdr, F at +1.25e5,
# +2.5e5, +3.75e5): 14.3 / 25.2 / 60.5, 0.123, 0.254; 0.9 / 25.1 / 74.0, 0.080, 0.278; 1.1 /
# 29.8 / 69.1, 0.093, 0.265 (the start 89.8 / 9.2 / 1.0, 0.209, 0.579). It collapsed within
# 1e5 steps even at the quarter rate: its training episodes' progress term went from +0.30 a
# step to -0.3 to -0.48 (the robot moving away from its goal at up to 0.95 m/s) by +1e5, timeouts
# from 0 to 50-100 %, while the curvature term fell from -0.17 to -0.05 a step. The return a
# step fell with it (+0.08 -> -0.5), so this is a collapse of the policy, not a better optimum of
# that reward; lam_c 3 is unsafe to fine-tune with. Not shipped; finished (3.75e5 steps, 531 s),
# nothing kept in git.
# Launch: crowdbench train training/probes/traj_high_r3_lr1e5_lam3.yaml \
#           --out runs/probes/traj_high_r3_lr1e5_lam3
name: probe_traj_high_r3_lr1e5_lam3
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
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 3.0}
init_from: runs/starts/intention_gru_traj_high_a7aa0b0.pt
warm_start_std: 0.3       # m/s, the source's own (0.30) set again (then learned)
seed: 0                    # torch: initial weights and action samples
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
