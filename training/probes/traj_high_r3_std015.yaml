# Probe: the 1e-5 fine-tune from the shipped intention_gru_traj_high.pt with the action std
# halved, 0.3 -> 0.15 m/s. Why: the policies are judged by their mean action, and every
# fine-tune at std 0.3 that did not gain ends 0.39-0.50 on held-out F while its training
# episodes still succeed in about 0.86-0.90: the noise the updates are made for is not the
# noise-free policy that is scored. At 0.05 m/s (traj_high_std005.yaml, rate 4e-5) there was
# too little exploration; 0.15 is between, about the 0.135 PPO had left the first policy with.
# Everything else is traj_high_r3_lr1e5.yaml's (start, torch seed, training episodes, rate).
# Its start: mkdir -p runs/starts && git show a7aa0b0:planners/checkpoints/intention_gru_traj_high.pt \
#              > runs/starts/intention_gru_traj_high_a7aa0b0.pt
# Judged by the deterministic policy on held-out seeds 502-503 of high_density, the best on
# 504-513, never the leaderboard seeds.
# Result (seeds 502-503, 2 x 500 episodes; F at +1.25e5 ... +5e5): 0.453, 0.531 (88.6 / 10.2,
# M_cdr 0.212), 0.493, 0.430; the start 0.579 (89.8 / 9.2, 0.209). The halved std kept M_cdr at
# the start's (0.20-0.22, where the std 0.3 draws went to 0.22-0.27) but not its safety (10-13 %
# collisions), and it dipped and fell as the std 0.3 draws did. Not shipped; finished (5e5
# steps, 599 s), nothing kept in git.
# Launch: crowdbench train training/probes/traj_high_r3_std015.yaml \
#           --out runs/probes/traj_high_r3_std015
name: probe_traj_high_r3_std015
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
warm_start_std: 0.15      # m/s, the source's 0.30 halved (then learned)
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 500000        # probe: every gain so far came by +2.5e5; judged every 1.25e5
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
