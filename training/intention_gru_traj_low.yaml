# IntentionGRU_Traj trained on the low-density suite: the base reward (CrowdNav++'s scale,
# docs/definitions.md §5) plus the curvature term, w_smooth 0.2 (published) and lam_c 1.
# The shipped intention_gru_traj_low.pt no longer comes from this run: it is the curriculum of
# training/probes/traj_curriculum_low.yaml (its high-density state, then 5e5 steps on low_density),
# which beats this run's best on held-out episodes (planners/checkpoints/README.md,
# "Curriculum"); this run's figures stay there.
# Launch: crowdbench train training/intention_gru_traj_low.yaml --out runs/train/intention_gru_traj_low
# once intention_gru_low has passed 5e6 steps (resumable as the base runs are, see
# training/resume.py). Then copy its NAME.pt, NAME.json and curves.png into planners/checkpoints/.
#
# Why a warm start and lam_c 1 (planners/checkpoints/README.md, "Reward sweep"): at this
# reward scale the probe traj_crowdnav_lam1_std05 trained from scratch without the collapse
# seen at the published scale (45 % success / 49 % collision, M_cdr 0.276 at 1.5e6 steps,
# against the base probe's 42 % / 37 %, M_cdr 0.368), so the term is sized well enough; the
# warm start spends half the compute of a second 1e7-step run from scratch for the same
# recorded budget, and starts _Traj from a policy that already navigates.
name: intention_gru_traj_low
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
# Warm start: the base run's state at 5e6 steps (its snapshot); those steps count in the
# budget (recorded as init_steps), so base and _Traj each total 1e7.
init_from: runs/train/intention_gru_low/checkpoints/step_5000160.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k); boards: seeds 0-9; held out: 500-523
num_envs: 16               # docs/definitions.md §6
total_steps: 5000000       # + the 5,000,160 of the warm start: the issue's least budget, 1e7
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
