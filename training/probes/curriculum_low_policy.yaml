# Probe: the curriculum of curriculum_low.yaml from the shipped intention_gru_high.pt (its 9e6
# state, the one the high-density board ranks, 4.5 % collision on the low-density board),
# where curriculum_low started from that run's 1.1e7 state (the only one kept with a critic;
# its +5e5 snapshot, shipped as intention_gru_low.pt, collides in 6.6 % on the board, F 0.543
# against orca's 0.602). A shipped policy holds the actor alone: the critic head starts fresh
# (init_critic in init_from.json), on the shared trunk. Everything else as curriculum_low.yaml.
# Judged by the deterministic policy on seed 500 of low_density (training/evaluate_snapshots.py).
# Chosen: its 1,000,320-step end is the shipped intention_gru_low.pt, on seeds 502-513 among
# its snapshots and those of its replicates curriculum_low_policy_seed1/_seed2.yaml
# (planners/checkpoints/README.md, "Choosing on more seeds"); its 250,080-step snapshot,
# chosen on seed 500 alone, was shipped at c09d209.
# Its init_from is planners/checkpoints/intention_gru_high.pt as it was at 37d6297 (training/
# intention_gru_high.yaml's run at 9e6), a file that holds another policy now: to run this
# stage alone, git show 37d6297:planners/checkpoints/intention_gru_high.pt > start.pt and set
# init_from: start.pt; python training/lineage.py run intention_gru_low trains the whole chain.
# Launch: crowdbench train training/probes/curriculum_low_policy.yaml \
#           --out runs/probes/curriculum_low_policy
name: probe_curriculum_low_policy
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
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1000000        # probe: a fine-tune, judged every 2.5e5 steps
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
