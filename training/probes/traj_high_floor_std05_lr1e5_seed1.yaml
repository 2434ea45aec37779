# Probe: a replicate draw of traj_high_floor_std05_lr1e5.yaml (the recipe of the shipped
# intention_gru_traj_high.pt: the floored base policy's state at 10,000,320 steps, the curvature
# term added, std raised to 0.5 m/s, lr 1e-5), torch seed 1 in place of 0, everything else the
# same. Why: that run is one draw, and its snapshots spread by 0.09 in F on two seeds; a second
# draw says whether the recipe, not the draw, lifts a _Traj policy above its base (0.627 on seeds
# 502-513), and gives more snapshots to choose from by the same rule.
# Judged by the deterministic policy on held-out seeds 502-503 (2 x 500, every 2.5e5 steps), the
# best on 504-513 (10 x 500); it ships if its mean F over 502-513 beats the shipped 0.637.
# Launch: crowdbench train training/probes/traj_high_floor_std05_lr1e5_seed1.yaml --out runs/probes/traj_high_floor_std05_lr1e5_seed1
# (to start it on a fresh machine: git checkout 1046420 -- training/resume/probe_base_high_stdfloor_seed1,
# python training/resume.py restore probe_base_high_stdfloor_seed1 runs/probes/base_high_stdfloor_seed1,
# whose last.pt is the state at 10,000,320, and cp it to checkpoints/step_10000320.pt there).
# Result (2e6 steps, 5,393 s, beside the boards, bench/placement.py and CI): seeds 502-503, 2 x 500
# (success / collision %, M_cdr, F) every 2.5e5: 91.5 / 8.2, 0.212, 0.617; 91.2 / 8.5, 0.199,
# 0.612; 89.2 / 10.5, 0.199, 0.530; 90.1 / 9.7, 0.195, 0.560; 90.3 / 9.6, 0.190, 0.565; 88.9 /
# 11.0, 0.187, 0.513; 89.9 / 9.8, 0.195, 0.558; 90.9 / 8.9, 0.193, 0.596 (seed 0's run at the
# same snapshots: 0.545, 0.590, 0.578, 0.550, 0.634, 0.660, 0.572, 0.607; their start 0.569).
# Seeds 504-513, 10 x 500, the best (+2.5e5): 91.0 / 8.9 %, 0.205, F 0.594 ± 0.043; mean F over
# 502-513 0.598, below the shipped 0.637: NOT SHIPPED. The shipped policy's 1.25-1.5e6 peak was
# its draw's, not the recipe's: this draw stays at or below its start after 5e5 steps while its
# M_cdr falls the same way (0.212 -> 0.193). The run is finished; no resume state is kept.
name: probe_traj_high_floor_std05_lr1e5_seed1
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
# CrowdNav++: success +10, collision -20, discomfort (d - 0.25) 10 dt within 0.25 m, progress 2/m
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.25, discomfort_offset: -0.625,
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 1.0}
min_std: 0.25             # m/s: the base run's floor, kept
warm_start_std: 0.5        # m/s: the std raised after the warm start (it is learned from there)
# Warm start: the shipped base policy's training state; its steps count (recorded as init_steps).
init_from: runs/probes/base_high_stdfloor_seed1/checkpoints/step_10000320.pt
seed: 1                    # torch: action samples (the weights are the start's; seed 0: the replicated run)
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 2000000       # probe: a fine-tune, judged every 5e5 steps (snapshots every 2.5e5)
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # From 7e6 steps of the policy's training on (a warm start's counted, so from this run's
  # first step): 1e-5, a quarter of the 4e-5 that the shipped base run used from there.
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
