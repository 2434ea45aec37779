# IntentionGRU at CrowdNav++'s published size (Liu et al., ICRA 2023, selfAttn_merge_SRNN):
# edge MLP 12 -> 128 -> 512, 8-head self-attention at 512, linear to 256; robot node 256;
# robot-human attention 64; GRU 128 (inputs 2 x 64), linear to 256; heads two 256 tanh layers.
# About 1.7M parameters: meant for a machine with a GPU (see bench/train.py for CPU figures).
name: published
edge_hidden: 128
attn_dim: 512
attn_heads: 8
spatial_dim: 256
robot_dim: 256
rh_attn_dim: 64
gru_embed: 64
gru_hidden: 128
gru_output: 256
head_hidden: 256
pred_steps: 5        # predicted future positions per human (12 values per edge)
pred_dt: 0.25        # s
pad_value: 15.0      # m, empty edge slots
init_std: 1.0        # m/s, initial std of the Gaussian action
