# Probe: the first round's recipe (traj_high_std03.yaml: std 0.3 m/s, the shipped reward) from
# the shipped intention_gru_traj_high.pt, at a quarter of the rate: 1e-5 where every fine-tune
# so far ran at 4e-5. Why: every fine-tune first falls below its start (held-out F 0.36-0.40 at
# +2.5e5-5e5 from 0.455-0.525) and then climbs back, to above its start in one draw of three
# (planners/checkpoints/README.md, "Probe: a second raise of the std"); a smaller step may keep
# what the start has while the raised std explores, or only learn slower: this says which.
# Its start is the intention_gru_traj_high.pt shipped at bde5c30, which init_from names: make it
# with
#   mkdir -p runs/starts && git show bde5c30:planners/checkpoints/intention_gru_traj_high.pt \
#     > runs/starts/intention_gru_traj_high_bde5c30.pt
# Everything else is traj_high_r2_std04.yaml's but where said. Judged by the deterministic policy
# on held-out seeds 502-503 of high_density, the best on 504-513, never the leaderboard seeds.
# Result (seeds 502-503, 2 x 500 episodes; F at +2.5e5 ... +1.5e6): 0.579 (+2.5e5: 89.8 / 9.2,
# M_cdr 0.209), 0.433, 0.408, 0.392, 0.426, 0.428; the start 0.525. Its +2.5e5 on 504-513:
# 90.3 / 8.8, M_cdr 0.213, F 0.594 +- 0.046 (the start 0.544 +- 0.044), over 502-513 0.592
# against 0.541; on low_density seeds 502-503 F 0.825, M_cdr 0.155 (the start 0.755, 0.130;
# intention_gru(high) 0.745, 0.203). Shipped as planners/checkpoints/intention_gru_traj_high.pt
# (its step_250080.pt). Finished (1.5e6 steps, 1,710 s), nothing kept in git.
# Launch: crowdbench train training/probes/traj_high_r2_lr1e5.yaml \
#           --out runs/probes/traj_high_r2_lr1e5
name: probe_traj_high_r2_lr1e5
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
init_from: runs/starts/intention_gru_traj_high_bde5c30.pt
warm_start_std: 0.3       # m/s, the source's 0.250 replaced (then learned)
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1500000       # probe: a fine-tune, judged every 2.5e5 steps
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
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
