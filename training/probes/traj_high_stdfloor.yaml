# Probe run: the _Traj fork of base_high_stdfloor.yaml (the base recipe with a floor of 0.25 m/s
# under the action std, torch seed 0), made as intention_gru_traj_high.yaml forks
# intention_gru_high: from the base run's 5e6-step snapshot, the curvature term added (w_smooth
# 0.2, lam_c 1), 5e6 more steps under the same schedule, with the same floor (min_std 0.25). Why:
# what lifted the shipped _traj(high) after its run was raising its std again (0.135 -> 0.3 m/s,
# twice: planners/checkpoints/README.md, "Probe: the action std"), and such fine-tunes cannot hold
# it up (the std barely moves in them); a floor holds it over the whole _Traj run. Beside the same
# seed's unfloored fork, the shipped intention_gru_traj_high.yaml run (seed 0: +5e6 on seed 500, F
# 0.631, the 8f8cdd9 policy).
# Judged by the deterministic policy on held-out seeds (500, then 502-513), never the leaderboard
# seeds 0-9.
# Launch: crowdbench train training/probes/traj_high_stdfloor.yaml --out runs/probes/traj_high_stdfloor
# once base_high_stdfloor has passed 5e6 steps (on a fresh machine, first python
# training/resume.py restore probe_base_high_stdfloor runs/probes/base_high_stdfloor, which puts
# its 5e6 snapshot back; this run's own resume state: training/resume.py keep/restore
# probe_traj_high_stdfloor).
# Result (5e6 steps, 8,474 s over two sessions, two to four runs at a time; nothing shipped, so
# its resume state is gone; at 3.19e6: git checkout a59b87b -- training/resume/probe_traj_high_stdfloor):
# seed 500, 100 episodes (success / collision %, F) every 5e5 from +5e5: 56/38, 0.235; 63/33,
# 0.239; 59/30, 0.243; 61/28, 0.244; 78/22, 0.324; 81/19, 0.339; 92/8, 0.638; 92/8, 0.635; 91/9,
# 0.586; 81/17, 0.353 (the shipped run's fork: 0.344 at +3e6, 0.321 at +4e6, 0.631 at +5e6).
# Seeds 502-503, 2 x 500: +3.5e6 82.0 / 17.8 %, M_cdr 0.189, F 0.358; +4e6 83.4 / 16.4 %, 0.180,
# 0.376 (the shipped intention_gru_traj_high.pt: 0.579): seed 500 flattered it by 0.26-0.28.
name: probe_traj_high_stdfloor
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
min_std: 0.25             # m/s: the base run's floor, kept (the warm start's std is at it)
# Warm start: base_high_stdfloor's state at 5e6 steps (its snapshot); those steps count in the
# budget (recorded as init_steps), so base and _Traj each total 1e7.
init_from: runs/probes/base_high_stdfloor/checkpoints/step_5000160.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9 or 500
num_envs: 16               # docs/definitions.md §6
total_steps: 5000000       # + the 5,000,160 of the warm start: the issue's least budget, 1e7
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 500000     # states kept to choose on held-out seeds (the shipped fork's gain came late)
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
