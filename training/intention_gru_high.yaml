# IntentionGRU: docs/definitions.md §5's base reward,
# trained on the high-density suite.
# Launch: crowdbench train training/intention_gru_high.yaml --out runs/train/intention_gru_high
# (resumable: the same command continues a stopped run). Then copy
# runs/train/intention_gru_high/intention_gru_high.pt and .json into planners/checkpoints/.
name: intention_gru_high
planner: intention_gru
scenario: high_density
model: cpu                 # planners/configs/intention_gru_cpu.yaml (~78k parameters)
reward: {}
# Curriculum: start from the low-density IntentionGRU's weights. From scratch at high density
# PPO settled within 1.5e5 steps on rushing toward the goal and colliding (the -0.25 of a
# collision is small next to the progress made first) and stayed there: success 1 % and
# collision 99 % after 1.04e6 steps. The source and its steps are recorded in the JSON.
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
