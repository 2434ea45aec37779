# Probe: the same last stage as traj_high_disc05_stage.yaml, for intention_gru: the shipped
# intention_gru_high.pt's training state (base_high_stdfloor_seed1.yaml's run at 10,000,320
# steps) trained 1e6 steps more at 1e-5, its action std raised from the floor (0.25 m/s) to
# 0.5 m/s as the shipped _Traj stage raised it, with CrowdNav++'s discomfort rule at 0.5 m
# (the metric's) instead of 0.25 m; no curvature term.
# Why: SPEC 5 asks both learned baselines to share one base reward, so a 0.5 m zone adopted for
# _Traj's last stage is adopted for intention_gru's too, and is measured for both. Judged
# against its start, the shipped intention_gru_high.pt (F 0.627 over seeds 502-513).
# Judged by the deterministic policy on held-out seeds 502-503 (2 x 500, every 2.5e5), the best
# on 504-513 (10 x 500); never the leaderboard seeds 0-9.
# Launch: crowdbench train training/probes/base_high_disc05_stage.yaml --out runs/probes/base_high_disc05_stage
# (its start on a fresh machine: git checkout 1046420 -- training/resume/probe_base_high_stdfloor_seed1,
# python training/resume.py restore probe_base_high_stdfloor_seed1 runs/probes/base_high_stdfloor_seed1,
# then cp its checkpoints/last.pt to checkpoints/step_10000320.pt there).
# Result (1e6 steps, 2,907 s, 2,061 s to the shipped snapshot; two runs at a time): seeds
# 502-503, 2 x 500 (success / collision %, M_cdr, F) every 2.5e5: 90.5 / 8.9, 0.223, 0.605; 89.6 / 9.0, 0.233,
# 0.606; 91.9 / 7.4, 0.219, 0.678; 90.7 / 8.7, 0.229, 0.629 (its start, the shipped
# intention_gru_high.pt then: 90.0 / 9.4, 0.221, 0.569). Seeds 504-513, 10 x 500, +7.5e5 (the
# best): 92.2 / 7.2 %, M_cdr 0.214, F 0.688 ± 0.025 (its start 0.638). Mean F over 502-513:
# 0.686 against 0.627: SHIPPED as planners/checkpoints/intention_gru_high.pt (--export-from
# step_750240.pt). The run is finished; no resume state is kept.
name: probe_base_high_disc05_stage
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
# CrowdNav++'s scale with its discomfort rule at 0.5 m: (d - 0.5) 10 dt = -1.25 + 2.5 d within 0.5 m
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.5, discomfort_offset: -1.25,
         discomfort_slope: 2.5, progress: 2.0}
min_std: 0.25             # m/s: the base run's floor, kept
warm_start_std: 0.5        # m/s: raised after the warm start, as the shipped _Traj stage raised it
# Warm start: the shipped intention_gru_high.pt's training state (base_high_stdfloor_seed1.yaml's
# run at its end, 10,000,320 steps: actor and critic, the optimizer afresh, as every warm start
# is); its steps count.
init_from: runs/probes/base_high_stdfloor_seed1/checkpoints/step_10000320.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1000000       # probe: a last stage, judged every 2.5e5 steps
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 250000
print_every: 50
ppo:                       # docs/definitions.md §6, with the probes' learning rate
  learning_rate: 3.0e-4
  # From 7e6 steps of the policy's training on (its warm starts counted, so from this run's
  # first step): 1e-5, the rate of the shipped _Traj stage.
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
