# Probe (draw 6, torch seed 5, of parallel_p2.yaml, to 1e6 steps): a confirmation, on seeds
# not drawn before, of what five draws in each count showed at 1e6 steps: every two-process
# draw above every one-process draw (held-out F 0.220 against 0.190, exact permutation p = 0.008).
# intention_gru_high.yaml's recipe (reward, model, 16 envs, seeds, rates) for its first 1e6 steps,
# in 2 process(es); parallel_p1_seed5.yaml and parallel_p2_seed5.yaml differ in processes alone.
# Judged by the deterministic policies on held-out seed 502
# (training/evaluate_snapshots.py CONFIG --out RUN --seed 502 --episodes 200).
# Launch: crowdbench train training/probes/parallel_p2_seed5.yaml --out runs/probes/parallel_p2_seed5
# Result, held out (seed 502, 200 episodes; success / collision / timeout): at 1e6
# 30.5 / 57.5 / 12.0 %, M_cdr 0.249, F 0.171 (planners/checkpoints/README.md, "Four draws more, to 1e6").
# Extended to 2e6 (2026-12-25, sixteenth session) in a copy of its folder:
#   crowdbench train THIS --out runs/probes/NAME_2e6 --steps 2000000 (NAME_2e6 a copy of the 1e6 run).
#   Stated before the runs: collisions at 2e6 higher in two processes (five draws: 44.9 against
#   36.3 %, p = 0.10), tested one-sided on the four draws of seeds 5-8; all nine pooled, two-sided.
#   Result at 2e6 (last.pt), held out as at 1e6: 68.0 / 22.5 / 9.5 %, M_cdr 0.290, F 0.306
#   (planners/checkpoints/README.md, "On to 2e6: the four fresh draws").
name: parallel_p2_seed5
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
reward: {collision: -20.0, goal: 10.0, discomfort_distance: 0.25, discomfort_offset: -0.625,
         discomfort_slope: 2.5, progress: 2.0}
seed: 5                    # torch: initial weights and action samples
env_seed: 1000             # training episodes (1000, k); boards: seeds 0-9; held out: 500-523
num_envs: 16               # docs/definitions.md §6
total_steps: 1000000        # a confirmation at 1e6, where five draws parted
torch_threads: 1
update_threads: 1
processes: 2                # the only difference between the two probes
checkpoint_minutes: 5
snapshot_steps: 1000000    # the 1e6 policy too, as the other draws were judged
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
