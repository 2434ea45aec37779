"""``crowdbench planners``: every registered planner with its parameters."""

from __future__ import annotations

import argparse
import json
from typing import Any


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``crowdbench planners`` to an ``add_subparsers()`` object; return its parser."""
    pl: argparse.ArgumentParser = sub.add_parser(
        "planners", help="list registered planners and their parameters"
    )
    pl.add_argument("--json", action="store_true", help="machine-readable output")
    return pl


def run(args: argparse.Namespace) -> int:
    """Run ``crowdbench planners``: one entry per registered name, loadable or not."""
    from crowdbench.registry import UnknownPlannerError, available, resolve

    rows: list[dict[str, Any]] = []
    for name, target in available().items():
        try:
            cls = resolve(name)
            rows.append(
                {
                    "name": name,
                    "target": target,
                    "doc": (cls.__doc__ or "").strip().splitlines()[0],
                    "params": cls.describe_params(),
                }
            )
        except UnknownPlannerError as exc:
            rows.append(
                {"name": name, "target": target, "doc": f"(cannot load: {exc})", "params": []}
            )
    if args.json:
        print(json.dumps(rows, indent=1, default=str))
        return 0
    for row in rows:
        print(f"{row['name']}  ({row['target']})\n    {row['doc']}")
        for p in row["params"]:
            unit = f" {p['unit']}" if p["unit"] else ""
            print(f"    {p['name']}: {p['type']} = {p['default']!r}{unit}  - {p['doc']}")
    return 0
