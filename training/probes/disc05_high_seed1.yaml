# Replicate of disc05_high.yaml (the 0.5 m discomfort zone from scratch, torch seed 0) with
# torch seed 1, everything else the same: the other half of the pair with base_high_seed1.yaml
# (why: there). Launch: crowdbench train training/probes/disc05_high_seed1.yaml \
#           --out runs/probes/disc05_high_seed1
# Result (seed 500, 100 episodes; success / collision / timeout %, M_cdr, F at 8e6, 9e6, 1e7):
# 74 / 24 / 2, 0.241, 0.322; 80 / 18 / 2, 0.204, 0.380; 75 / 22 / 3, 0.235, 0.353 (seed 0:
# best 0.370 at 1e7; the shipped 0.25 m base 0.477). Finished (1e7 steps, 11,424 s over three
# sessions); its resume state is out of git (planners/checkpoints/README.md, "Replicates at
# torch seed 1").
name: probe_disc05_high_seed1
planner: intention_gru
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
# CrowdNav++: success +10, collision -20, discomfort (d - 0.25) 10 dt within 0.25 m, progress 2/m
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.5, discomfort_offset: -1.25,
         discomfort_slope: 2.5, progress: 2.0}
seed: 1                    # torch: initial weights and action samples (seed 0: disc05_high)
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 10000000      # the issue's least budget (published: 2e7)
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 1000000    # states kept to choose the shipped one on held-out seed 500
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
