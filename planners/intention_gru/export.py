"""ONNX export of an IntentionGRU policy, with the GRU state as an explicit input and output.

The ONNX graph computes one control step of ``N`` robots with ``K`` neighbour slots (both
dynamic):

========================= ============== ===============================================
name                      shape          meaning (unit)
========================= ============== ===============================================
in ``robot``              (N, 9)         robot node (see ``robot_features``; m, m/s)
in ``neighbor_position``  (N, K, 2)      sensed humans relative to the robot (m)
in ``neighbor_velocity``  (N, K, 2)      their velocities, world frame (m/s)
in ``neighbor_mask``      (N, K)         1 for a sensed human, 0 for an empty slot
in ``h_in``               (N, H)         GRU state (zeros at an episode's start)
out ``action``            (N, 2)         mean desired velocity (m/s; clip to ``v_max``)
out ``h_out``             (N, H)         GRU state for the next step
========================= ============== ===============================================

``H`` is the model's ``gru_hidden``; the inputs are float32.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import torch

from .model import INPUT_KEYS, ROBOT_FEATURES, load_policy

OPSET = 18
OUTPUT_NAMES = ["action", "h_out"]


def export_onnx(checkpoint: str | Path, out_path: str | Path) -> Path:
    """Write the policy of ``checkpoint`` (a shipped ``.pt``) as ONNX to ``out_path``."""
    policy, _ = load_policy(checkpoint)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    n, k, h = 2, 3, policy.cfg.gru_hidden
    mask = torch.ones(n, k)
    mask[1, 1:] = 0.0
    dummy = (
        torch.zeros(n, ROBOT_FEATURES),
        torch.randn(n, k, 2),
        torch.randn(n, k, 2),
        mask,
        torch.zeros(n, h),
    )
    batch, slots = torch.export.Dim("N", min=1), torch.export.Dim("K", min=1)
    shapes = (
        {0: batch},
        {0: batch, 1: slots},
        {0: batch, 1: slots},
        {0: batch, 1: slots},
        {0: batch},
    )
    with torch.no_grad(), warnings.catch_warnings():
        # the exporter's own deprecation chatter (torch 2.13), not ours to act on
        warnings.simplefilter("ignore", FutureWarning)
        warnings.simplefilter("ignore", UserWarning)
        program = torch.onnx.export(
            policy,
            dummy,
            input_names=[*INPUT_KEYS, "h_in"],
            output_names=OUTPUT_NAMES,
            dynamic_shapes=shapes,
            opset_version=OPSET,
            dynamo=True,
            verbose=False,
        )
    assert program is not None
    program.save(str(out_path))
    return out_path
