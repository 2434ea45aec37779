# IntentionGRU scaled down for training on a 2-core CPU: the published architecture with
# every width divided by 4 to 8 (self-attention 64 wide with 2 heads, GRU 64, heads 64).
# About 78k parameters. Picked by measurement (network-only PPO ceiling, high density,
# 64 envs, 1 torch thread, 2 cores shared with other jobs): widths 32 / 64 / 128 gave about
# 4,200 / 2,400 / 560 env-steps/s; 64 is the widest that keeps the ceiling above the 2,000
# env-steps/s target, and the issue's suggested size.
name: cpu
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
pred_steps: 5        # predicted future positions per human (12 values per edge)
pred_dt: 0.25        # s
pad_value: 15.0      # m, empty edge slots
init_std: 1.0        # m/s, initial std of the Gaussian action
