# IntentionGRU_Traj: base reward plus the curvature term (w_smooth 0.2),
# trained on the low-density suite.
# Launch: crowdbench train training/intention_gru_traj_low.yaml --out runs/train/intention_gru_traj_low
# (resumable: the same command continues a stopped run). Then copy
# runs/train/intention_gru_traj_low/intention_gru_traj_low.pt and .json into planners/checkpoints/.
name: intention_gru_traj_low
planner: intention_gru_traj
scenario: low_density
model: cpu                 # planners/configs/intention_gru_cpu.yaml (~78k parameters)
reward: {w_smooth: 0.2}
# Warm start from IntentionGRU's weights: trained from scratch, the curvature penalty of a
# random policy's jerky steps (-0.2 a step) outweighs the -0.25 of a collision, and PPO
# settles on colliding at once (measured: collision rate 0.98 after 7e5 steps). The source
# checkpoint and its steps are recorded in the exported JSON.
init_from: runs/train/intention_gru_low/checkpoints/last.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9
num_envs: 16               # docs/definitions.md §6. Measured (bench/train.py): 64 envs x 2 mini-batches is
                           # 1.4-1.9x faster per step but makes 4x fewer updates per step;
                           # 64 x 8 (the same updates per step) is only 2-8 % faster
total_steps: 10000000      # CrowdNav++: 1e7 suffices for a holonomic robot (published: 2e7)
torch_threads: 1           # 2 threads collapse when another process holds a core
checkpoint_minutes: 5
print_every: 50
ppo:                       # docs/definitions.md §6 (CrowdNav++'s published values)
  learning_rate: 4.0e-5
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
