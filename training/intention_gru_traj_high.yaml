# IntentionGRU_Traj: base reward plus the curvature term (w_smooth 0.2),
# trained on the high-density suite.
# Launch: crowdbench train training/intention_gru_traj_high.yaml --out runs/train/intention_gru_traj_high
# (resumable: the same command continues a stopped run). Then copy
# runs/train/intention_gru_traj_high/intention_gru_traj_high.pt and .json into planners/checkpoints/.
name: intention_gru_traj_high
planner: intention_gru_traj
scenario: high_density
model: cpu                 # planners/configs/intention_gru_cpu.yaml (~78k parameters)
reward: {w_smooth: 0.2}
# Warm start from the high-density IntentionGRU (launch it once that run succeeds in some
# episodes; its steps are recorded in the exported JSON). Measured: from scratch, the
# curvature penalty of a random policy's jerky steps (-0.2 a step) outweighs the -0.25 of a
# collision, and PPO settles on colliding at once (collision rate 0.98 after 7e5 steps);
# started from the final low-density IntentionGRU_Traj, success rose to 19 % by 4.3e5 steps,
# then collapsed to rushing and colliding (success 1 %, collision 99 %, return up from 3.2 to
# 4.5 by 1.5e6 steps): a crash after some progress pays almost as much as a detour that the
# curvature term taxes.
init_from: runs/train/intention_gru_high/checkpoints/last.pt
seed: 0                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k): never the evaluation seeds 0-9
num_envs: 16               # docs/definitions.md §6. Measured (bench/train.py): 64 envs x 2 mini-batches is
                           # 1.4-1.9x faster per step but makes 4x fewer updates per step;
                           # 64 x 8 (the same updates per step) is only 2-8 % faster
total_steps: 20000000      # the published budget. Measured: at 1e7 steps this run had just
                           # collapsed again (training success 10-15 % until 9.2e6 steps, then
                           # 0.4 %, collisions 99 %; it recovered from a first collapse at 7e5),
                           # so it goes on to 2e7 rather than ship a policy that only crashes
torch_threads: 1           # 2 threads collapse when another process holds a core
update_threads: 2          # alone on the machine: 1,200 -> 1,330 env-steps/s measured (set 1 beside other jobs)
checkpoint_minutes: 5
snapshot_steps: 1000000    # keep the state every 1e6 steps: it has collapsed twice late in a run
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
