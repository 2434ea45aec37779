"""``crowdbench export``: a learned planner's checkpoint as ONNX, by the planner's own exporter.

A shipped checkpoint records the planner it is for (``meta.planner``, written by
``crowdbench train``); its :class:`crowdbench.training.learner.Learner` does the export, so
the core knows no network.
"""

from __future__ import annotations

from pathlib import Path

import torch

from crowdbench.config import ConfigError
from crowdbench.training.learner import learner_of


def checkpoint_planner(checkpoint: str | Path) -> str:
    """The planner a shipped checkpoint is for (``meta.planner``, else its ``kind``)."""
    path = Path(checkpoint)
    if not path.is_file():
        raise ConfigError(f"{path}: no such checkpoint")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is the same user error
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"{path}: not a readable torch checkpoint ({first})") from None
    meta = blob.get("meta") if isinstance(blob, dict) else None
    name = (meta or {}).get("planner") or (blob.get("kind") if isinstance(blob, dict) else None)
    if not isinstance(name, str):
        raise ConfigError(f"{path}: not a planner checkpoint (it names no planner)")
    return name


def export_onnx(checkpoint: str | Path, out_path: str | Path) -> Path:
    """Write the policy of ``checkpoint`` (a shipped ``.pt``) as ONNX to ``out_path``."""
    planner = checkpoint_planner(checkpoint)
    export = learner_of(planner).export_onnx
    if export is None:
        raise ConfigError(f"{checkpoint}: planner {planner!r} has no ONNX export")
    return export(checkpoint, out_path)
