# Probe: the second-round std fine-tune (traj_high_r2_std04.yaml) with the curvature scale lam_c
# at 3 where it is 1 (SPEC 5: lam_c is chosen by the sweep). Why: what _traj(high) still lacks of
# its F targets is mostly smoothness (M_cdr 0.18 on high_density, about 0.05 needed). The earlier
# lam_c 3 probe (traj_high_from_base_lam3.yaml) made the policy jerkier, but at a shrunken std;
# with room to explore, the std probe found, the term smooths the mean path. This pair, one term
# apart, says whether a larger lam_c does so faster.
# Its start is the intention_gru_traj_high.pt shipped at bde5c30 (itself the std 0.3 fine-tune,
# traj_high_std03.yaml), which init_from names: make it with
#   mkdir -p runs/starts && git show bde5c30:planners/checkpoints/intention_gru_traj_high.pt \
#     > runs/starts/intention_gru_traj_high_bde5c30.pt
# Its std had shrunk again, from 0.3 to 0.250 m/s over 1.75e6 steps; set to 0.4 m/s here (between
# the two arms that improved, 0.3 and 0.5). Everything else is traj_high_std03.yaml's but where
# said. Judged by the deterministic policy on held-out seeds 502-503 of high_density, the best on
# 504-513 (training/evaluate_snapshots.py --seeds), never the leaderboard seeds 0-9.
# Result (seeds 502-503, 2 x 500 episodes; F, M_cdr at +2.5e5 ... +2e6): 0.365 0.182, 0.381
# 0.166, 0.374 0.144, 0.413 0.157, 0.426 0.163, 0.365 0.168, 0.406 0.156, 0.424 0.152 (the start:
# 0.525, 0.182). Beside its lam_c 1 pair at the same snapshots, the larger lam_c smooths the path
# (M_cdr 0.003-0.031 lower, 0.018 on average) and pays in safety (14-18 % collisions against
# 11-18 %): its best F is 0.09 below the pair's. Not shipped; finished (2e6 steps), nothing kept
# in git.
# Launch: crowdbench train training/probes/traj_high_r2_std04_lam3.yaml \
#           --out runs/probes/traj_high_r2_std04_lam3
name: probe_traj_high_r2_std04_lam3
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
init_from: runs/starts/intention_gru_traj_high_bde5c30.pt
warm_start_std: 0.4       # m/s, the source's 0.250 replaced (then learned)
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 2000000       # probe: a fine-tune, judged every 2.5e5 steps
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # Added at 6.1-6.7e6 steps (the held-out success of intention_gru_high sat at 43-50 % from
  # 3e6 to 6.4e6 steps, its 4e6 snapshot at 28 %: the rate that made the probes learn fast
  # keeps the late policy moving): from 7e6 steps of the policy's training on (a warm
  # start's counted), CrowdNav++'s own rate (arguments.py: lr 4e-5), for all four runs.
  learning_rate_steps: {7000000: 4.0e-5}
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
