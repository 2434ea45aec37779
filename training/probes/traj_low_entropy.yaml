# Probe: does an entropy bonus stop the late fall of the low-density runs? (planners/
# checkpoints/README.md, "Probes"). The KL-adaptive rate did not: from this same state
# (intention_gru_traj_low at 6,000,000 steps of the run + 5,000,160 of its warm start; 500
# held-out episodes: 87.4 % / 12.4 %) the run fell under it about as under the fixed 4e-5,
# while the action std shrank (0.15 -> 0.125 m/s). This probe keeps the fixed 4e-5 (the
# control's) and adds rsl-rl's default entropy bonus, entropy_coef 0.01 (CrowdNav++'s is 0),
# which pushes the std up; everything else as training/intention_gru_traj_low.yaml.
# The optimizer starts afresh, as in every warm start (its RMSprop statistics too).
# Judged by the deterministic policy on seed 500 (training/evaluate_snapshots.py).
# Launch: crowdbench train training/probes/traj_low_entropy.yaml \
#           --out runs/probes/traj_low_entropy
name: probe_traj_low_entropy
init_from: runs/train/intention_gru_traj_low/checkpoints/step_6000000.pt
planner: intention_gru_traj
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
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 1.0}
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 9000000       # at most: 6e6 + 9e6 + the base run's 5e6 warm start = 2e7
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 500000     # states scored on held-out seed 500
print_every: 50
ppo:
  learning_rate: 4.0e-5    # fixed, as the control's from 7e6 steps on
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
  entropy_coef: 0.01       # the one change of this probe (rsl-rl's default)
