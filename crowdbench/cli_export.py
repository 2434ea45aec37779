"""``crowdbench export``: a trained policy written for use outside Python (ONNX)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench export`` to an ``add_subparsers()`` object; return its parser."""
    ex: argparse.ArgumentParser = sub.add_parser(
        "export", help="write a trained policy for use outside Python"
    )
    ex.add_argument("checkpoint", help="policy checkpoint (.pt) written by crowdbench train")
    ex.add_argument(
        "--onnx",
        action="store_true",
        help="write ONNX (the one format, and the default: the flag may be left out)",
    )
    ex.add_argument("--out", help="output file (default: CHECKPOINT with .onnx)")
    return ex


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench export`` (torch is imported only now)."""
    from crowdbench.training.export import export_onnx

    out = args.out or str(Path(args.checkpoint).with_suffix(".onnx"))
    print(f"wrote {export_onnx(args.checkpoint, out)}")
    return 0
