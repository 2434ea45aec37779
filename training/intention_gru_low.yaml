# IntentionGRU trained on the low-density suite (CrowdSim's crowd, docs/definitions.md §2).
# The shipped intention_gru_low.pt no longer comes from this run: it is the curriculum of
# training/probes/curriculum_low_policy.yaml (intention_gru_high.pt, then 1e6 steps on
# low_density), which beats this run's best on held-out episodes (planners/checkpoints/
# README.md, "Curriculum"); this run's figures stay there.
# Launch: crowdbench train training/intention_gru_low.yaml --out runs/train/intention_gru_low
# (resumable: the same command continues a stopped run; between sessions its state is kept
# with `python training/resume.py keep runs/train/intention_gru_low` and put back with
# `python training/resume.py restore intention_gru_low runs/train/intention_gru_low`).
# Then copy its NAME.pt, NAME.json and curves.png into planners/checkpoints/.
#
# Reward, learning rate and initial std from the sweep's first probes (planners/checkpoints/
# README.md, "Reward sweep"): at 1.5e6 steps from scratch, with lr 3e-4 and std 0.5, the
# published terms with c = 0.1 gave a deterministic policy with 23 % success / 74 % collision
# on 100 held-out episodes, CrowdNav++'s reward scale 42 % / 37 %. This run takes CrowdNav++'s
# scale (docs/definitions.md §5's fallback), the same reward as intention_gru_high (both
# densities train with one base reward).
name: intention_gru_low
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
env_seed: 1000             # training episodes (1000, k); boards: seeds 0-9; held out: 500-523
num_envs: 16               # docs/definitions.md §6
total_steps: 10000000      # the issue's least budget (published: 2e7)
torch_threads: 1           # two runs share the two cores
update_threads: 1
checkpoint_minutes: 5
snapshot_steps: 1000000    # states kept to choose the shipped one on held-out seeds 502-523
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
