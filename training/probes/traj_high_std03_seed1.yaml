# Probe (replicate): training/probes/traj_high_std03.yaml at torch seed 1, the recipe that made
# the shipped intention_gru_traj_high.pt (planners/checkpoints/README.md, "Probe: the action std
# of a _Traj fine-tune"). Why: that arm was one training seed; its gain over the start (held-out
# F 0.466 -> 0.544 on seeds 504-513) is the recipe's only if another draw of the fresh critic and
# of the action samples gives it too. Same start (the intention_gru_traj_high.pt shipped before,
# which this file's init_from names: make it with
#   mkdir -p runs/starts && git show 8f8cdd9:planners/checkpoints/intention_gru_traj_high.pt \
#     > runs/starts/intention_gru_traj_high_8f8cdd9.pt),
# training episodes, reward, rate and std (0.3 m/s); torch seed 1.
# Judged as the arm it replicates: every snapshot on held-out seeds 502-503 of high_density.
# Result (seeds 502-503, 2 x 500 episodes, F at +2.5e5 ... +2e6): 0.338, 0.439, 0.463, 0.431,
# 0.469 (+1.25e6: 87.0 / 12.3, M_cdr 0.182), 0.430, 0.397, 0.422; the start scores 0.455, seed
# 0's arm peaked at 0.525. Not shipped; finished (2e6 steps, 1,751 s), nothing kept in git.
# Launch: crowdbench train training/probes/traj_high_std03_seed1.yaml \
#           --out runs/probes/traj_high_std03_seed1
name: probe_traj_high_std03_seed1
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
init_from: runs/starts/intention_gru_traj_high_8f8cdd9.pt
warm_start_std: 0.3       # m/s, the source's 0.135 replaced (then learned)
seed: 1                    # torch: the fresh critic head's weights and the action samples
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
