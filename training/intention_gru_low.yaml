# IntentionGRU: docs/definitions.md §5's base reward,
# trained on the low-density suite.
# Launch: crowdbench train training/intention_gru_low.yaml --out runs/train/intention_gru_low
# (resumable: the same command continues a stopped run). Then copy
# runs/train/intention_gru_low/intention_gru_low.pt and .json into planners/checkpoints/.
name: intention_gru_low
planner: intention_gru
scenario: low_density
model: cpu                 # planners/configs/intention_gru_cpu.yaml (~78k parameters)
reward: {}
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
