# Probe: the shipped intention_gru_traj_high.pt trained on under its own reward, its action std
# set to 0.05 m/s at the start (warm_start_std) where it had 0.135 m/s
# (planners/checkpoints/README.md, "Probe: the action std of a _Traj fine-tune"). Why: the
# fine-tunes of the shipped policies barely smoothed their deterministic paths (M_cdr 0.249 ->
# 0.241 in 1.5e6 steps at lam_c 1; a larger lam_c made them jerkier) while the curvature term
# cost about -0.07 a step, read then as the term taxing the exploration noise more than the mean
# path (SPEC 5 says to size the term against the noise: a smaller lam_c, a smaller initial std,
# or a warm start). Measured here: at 0.05 m/s the term still costs -0.045 a step at first, so
# the mean path pays about half of it.
# The sweep had not probed the std. This pair brackets the shipped std, 0.05 and 0.3 m/s;
# everything else (start, torch seed, training episodes, reward, rate) is
# traj_high_discomfort_control.yaml's, whose run is the control at the source's std.
# Judged by the deterministic policy on held-out seeds 502-503 of high_density, the best on
# 504-513 (training/evaluate_snapshots.py --seeds), never the leaderboard seeds 0-9.
# Result (seeds 502-503, 2 x 500 episodes; success / collision / timeout, M_cdr, F): 76.6 /
# 17.2 / 6.2, 0.269, 0.353 at +2.5e5, falling to 46.0 / 40.0 / 14.0, 0.336, 0.216 at +1e6
# (start: 86.1 / 12.6 / 1.3, 0.199, 0.455). Too little exploration: the curvature term rose
# from -0.045 to -0.092 a step. Not shipped; finished (1e6 steps), nothing kept in git.
# Launch: crowdbench train training/probes/traj_high_std005.yaml \
#           --out runs/probes/traj_high_std005
name: probe_traj_high_std005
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
init_from: planners/checkpoints/intention_gru_traj_high.pt
warm_start_std: 0.05       # m/s, the source's 0.135 replaced (then learned)
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 1000000       # probe: a fine-tune, judged every 2.5e5 steps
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
