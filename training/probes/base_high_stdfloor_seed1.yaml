# Replicate of base_high_stdfloor.yaml (the base recipe with a 0.25 m/s floor under the action
# std) at torch seed 1: the initial weights and action samples of base_high_seed1.yaml, the
# recipe's second draw without a floor (76 / 22 % on held-out seed 500 at 9e6, where seed 0
# made 89 / 11 %). Why: the recipe's two draws differ by 13 points of success, so one floored
# draw against one unfloored one would not tell the floor from the seed; this pair, each beside
# the unfloored run of its seed, does. Run side by side with base_high_stdfloor.yaml.
# Judged by the deterministic policy on held-out seeds (500, then 502-513), never the
# leaderboard seeds 0-9.
# Launch: crowdbench train training/probes/base_high_stdfloor_seed1.yaml \
#           --out runs/probes/base_high_stdfloor_seed1
# (resumable across sessions: python training/resume.py keep runs/probes/base_high_stdfloor_seed1,
# then python training/resume.py restore probe_base_high_stdfloor_seed1 runs/probes/base_high_stdfloor_seed1)
# Result (1e7 steps, 11,149 s over two sessions, two to four runs at a time; its resume state,
# the 5e6 snapshot and the 1e7 state as last.pt, was in
# training/resume/probe_base_high_stdfloor_seed1/ until the run shipped (to put it back: git
# checkout 1046420 -- training/resume/probe_base_high_stdfloor_seed1): the std
# reached the floor at about 2.5e6. Seed 500, 100 episodes (success / collision / timeout %, F)
# at 1e6-1e7: 30/42/28, 0.167; 45/46/9, 0.210; 59/35/6, 0.249; 49/48/3, 0.196; 68/26/6, 0.259;
# 59/34/7, 0.233; 65/31/4, 0.264; 90/10/0, 0.531; 91/9/0, 0.583; 93/7/0, 0.671 (the unfloored
# seed 1: 0.132 and 0.123 at 6-7e6, its best 0.338 at 1e7). Seeds 502-503, 2 x 500: 9e6
# 87.3 / 12.6 %, M_cdr 0.200, F 0.453; 1e7 90.0 / 9.4 %, 0.221, 0.569 (the shipped
# intention_gru_high.pt then: 87.9 / 11.4 %, 0.249, 0.471). Seeds 504-513, 10 x 500, at 1e7:
# 92.0 / 7.8 %, 0.215, F 0.638 (0.627 over 502-513, the earlier policy's 0.447): SHIPPED as
# intention_gru_high.pt (leaderboard high_density 91.0 / 8.7 %, F 0.603; planners/checkpoints/
# README.md, "Run: a floor under the action std").
name: probe_base_high_stdfloor_seed1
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
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.25, discomfort_offset: -0.625,
         discomfort_slope: 2.5, progress: 2.0}
min_std: 0.25             # m/s: the floor (the std starts at init_std 0.5, is learned down to it, then held)
seed: 1                    # torch: initial weights and action samples (base_high_seed1.yaml's)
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
