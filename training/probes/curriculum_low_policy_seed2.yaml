# Replicate of curriculum_low_policy.yaml (torch seed 0) with torch seed 2: the same start (the
# shipped intention_gru_high.pt, actor only, critic fresh), the same training episodes
# (env_seed 1000), another critic head and other action samples. Why: that probe's +2.5e5
# snapshot, shipped as intention_gru_low.pt, scored 3.8 % collision on held-out seed 500 and
# 5.2 % on the leaderboard (F 0.601, orca 0.602): these replicates measure how much of a
# curriculum's result is its seed, and give the choice among snapshots more candidates, judged
# on more held-out episodes (seeds 502-505 of low_density) than seed 500's 500.
# Launch: crowdbench train training/probes/curriculum_low_policy_seed2.yaml \
#           --out runs/probes/curriculum_low_policy_seed2
name: probe_curriculum_low_policy_seed2
init_from: planners/checkpoints/intention_gru_high.pt
planner: intention_gru
scenario: low_density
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
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.25, discomfort_offset: -0.625,
         discomfort_slope: 2.5, progress: 2.0}
seed: 2                    # torch: initial critic head and action samples (a replicate of curriculum_low_policy.yaml, seed 0)
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1000000        # replicate: 1e6 steps as seed 0's, judged every 1.25e5
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 125000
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
