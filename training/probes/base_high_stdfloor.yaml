# Probe: intention_gru_high.yaml (the shipped intention_gru_high.pt's run: torch seed 0, the same
# initial weights, training episodes, reward, model and rate schedule) with a floor of 0.25 m/s
# under the action std for the whole run (min_std, rsl-rl's std_range). Why: PPO shrank the
# std of every shipped run from 0.5 to 0.10-0.18 m/s, and the one thing that lifted a shipped
# policy afterwards was a fine-tune with the std raised again to 0.3 (planners/checkpoints/
# README.md, "Probe: the action std"; at 0.05 m/s it fell); in those fine-tunes the std barely
# moved (0.30 -> 0.24 over 2e6 steps at 4e-5, 0.30 -> 0.295 at 1e-5), so a floor can only act
# over a whole run. 0.25 m/s is the std those fine-tunes gained at; the shipped run's std fell
# to it at about 4.5e6 steps, so the floor binds from about there on. Compared with the two draws
# of the recipe without a floor: seed 0 (shipped, held-out seed 500: 89 / 11 %, F 0.477 at 9e6)
# and base_high_seed1.yaml (76 / 22 % at 9e6). If it does better, its 5e6 snapshot is the
# start of a _Traj fork, as intention_gru_traj_high.yaml is of the shipped run's.
# Judged by the deterministic policy on held-out seeds (500, then 502-513), never the
# leaderboard seeds 0-9.
# Launch: crowdbench train training/probes/base_high_stdfloor.yaml \
#           --out runs/probes/base_high_stdfloor
# (resumable across sessions: python training/resume.py keep runs/probes/base_high_stdfloor,
# then python training/resume.py restore probe_base_high_stdfloor runs/probes/base_high_stdfloor)
# Result (1e7 steps, 10,927 s over two sessions, two to four runs at a time; its resume state,
# with the 5e6 and 9e6 snapshots' weights, was in training/resume/probe_base_high_stdfloor/
# until the run's end was settled (to put it back: git checkout 1046420 --
# training/resume/probe_base_high_stdfloor): the std
# reached the floor at about 3.5e6. Seed 500, 100 episodes (success / collision / timeout %, F)
# at 1e6-1e7: 24/59/17, 0.155; 44/42/14, 0.194; 31/42/27, 0.151; 42/48/10, 0.198; 55/40/5,
# 0.250; 47/37/16, 0.187; 68/24/8, 0.276; 80/20/0, 0.323; 90/8/2, 0.627; 91/8/1, 0.628 (the
# unfloored seed 0: no low at 6-7e6 where it had 0.142; its best 0.477 at 9e6). Seeds 502-503,
# 2 x 500: 9e6 89.4 / 8.9 %, M_cdr 0.229, F 0.584; 1e7 88.5 / 10.5 %, 0.240, 0.516 (the shipped
# intention_gru_high.pt then: 87.9 / 11.4 %, 0.249, 0.471). Seeds 504-513, 10 x 500, at 9e6:
# 88.7 / 10.0 %, 0.226, F 0.541 (0.548 over 502-513): below the seed-1 run's 1e7 (0.627), which
# ships as intention_gru_high.pt (planners/checkpoints/README.md, "Run: a floor under the action
# std").
name: probe_base_high_stdfloor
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
seed: 0                    # torch: initial weights and action samples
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
