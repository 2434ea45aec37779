# Probe: curriculum_low_policy_seed2.yaml (its control: same start, torch seed, training
# episodes) with a critic warm-up. Why: at +1.25e5 steps both replicates of the base curriculum
# timed out in 5-7 % of held-out episodes (0.7 % at their start, intention_gru_high.pt) and
# recovered by +2.5e5. A reading that fits: the fresh critic head's first updates move the
# shared trunk the actor reads. Here the first 6e4 steps train the critic's head alone, the
# actor held (critic_warmup_steps); if the reading is right, the +1.25e5 snapshot keeps its
# start's timeouts. Judged on seeds 502-503 of low_density beside the control's snapshots.
# Launch: crowdbench train training/probes/curriculum_low_policy_seed2_warmup.yaml \
#           --out runs/probes/curriculum_low_policy_seed2_warmup
name: probe_curriculum_low_policy_seed2_warmup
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
total_steps: 250000         # the disturbance's span: judged at 1.25e5 and 2.5e5
critic_warmup_steps: 60000 # the critic's head alone for the first 125 iterations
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
