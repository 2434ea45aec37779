# Probe: a last stage with a discomfort zone as wide as the metric's, for _Traj. The shipped
# intention_gru_traj_high.pt's training state (traj_high_floor_std05_lr1e5.yaml's run at
# 1,500,000 of its own steps: actor, critic, optimizer; its action std 0.47 m/s, kept) trained
# 1e6 steps more at its rate, 1e-5, with CrowdNav++'s discomfort rule, (d - d_disc) 10 dt, at
# d_disc = 0.5 m (the metric's, SPEC 3) instead of 0.25 m; everything else as its run.
# Why: what _traj(high) lacks of its F targets is safety first (7.9 % collision on the board;
# with its paths as they are the published 0.681 needs about 6.9 %) and comfort (F_comf ~0.37);
# the paired fine-tune of "Probe: a discomfort zone as wide as the metric's" (planners/
# checkpoints/README.md) measured the 0.5 m zone at 6.1 points fewer collisions and +0.12 F
# over its 0.25 m control, at 4e-5 from an earlier policy. Its control here is the shipped
# run's own continuation (its +1.75e6 and +2e6 snapshots, 0.572 and 0.607 on seeds 502-503).
# SPEC 5 asks one base reward for both baselines: base_high_disc05_stage.yaml is the same
# stage for intention_gru, run beside it.
# Judged by the deterministic policy on held-out seeds 502-503 (2 x 500, every 2.5e5), the best
# on 504-513 (10 x 500); never the leaderboard seeds 0-9.
# Launch: crowdbench train training/probes/traj_high_disc05_stage.yaml --out runs/probes/traj_high_disc05_stage
# (its start, traj_high_floor_std05_lr1e5.yaml's state at 1.5e6, is not in git: a fresh machine
# makes a new draw of it by running that config, whose header says how, to its step_1500000.pt;
# the same draw only where training repeats bit for bit, which across CPUs it need not).
# Result (1e6 steps, 2,926 s, 2,075 s to the shipped snapshot; two runs at a time): seeds
# 502-503, 2 x 500 (success / collision %, M_cdr, F) every 2.5e5: 90.7 / 8.8, 0.197, 0.618; 91.8 / 7.7,
# 0.202, 0.663; 92.0 / 7.5, 0.190, 0.671; 91.2 / 8.3, 0.193, 0.642 (its start, the shipped
# _Traj policy then: 92.5 / 7.4, 0.195, 0.660). Seeds 504-513, 10 x 500, +7.5e5 (the best):
# 91.5 / 8.3 %, M_cdr 0.181, F 0.648 ± 0.044 (its start 0.632). Mean F over 502-513: 0.652
# against 0.637: SHIPPED as planners/checkpoints/intention_gru_traj_high.pt (--export-from
# step_750240.pt). The run is finished; no resume state is kept.
name: probe_traj_high_disc05_stage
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
# CrowdNav++'s scale with its discomfort rule at 0.5 m: (d - 0.5) 10 dt = -1.25 + 2.5 d within 0.5 m
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.5, discomfort_offset: -1.25,
         discomfort_slope: 2.5, progress: 2.0, w_smooth: 0.2, curvature_scale: 1.0}
min_std: 0.25             # m/s: the base run's floor, kept
# Warm start: the shipped _Traj policy's training state (its std, 0.47 m/s, kept); its steps count.
init_from: runs/probes/traj_high_floor_std05_lr1e5/checkpoints/step_1500000.pt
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
  # first step): 1e-5, the rate of the run it continues.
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
