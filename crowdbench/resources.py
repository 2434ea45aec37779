"""Files that ship with crowdbench, found through ``importlib.resources``.

The suites are kept in the repository's top-level ``scenarios/`` and installed as the package
``crowdbench.suites`` (pyproject.toml's ``package-dir``), so that a wheel installed anywhere and
an editable checkout answer the same lookup, from any working directory. The planners' own
files (checkpoints, model configs) belong to the ``crowdbench_planners`` package (the
repository's ``planners/``), which finds them itself: ``crowdbench`` never imports it.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

SUITES_PACKAGE = "crowdbench.suites"
SUITE_SUFFIX = ".yaml"


def suites_dir() -> Path:
    """The directory of the shipped suite files (``scenarios/`` of a checkout).

    Raises:
        RuntimeError: where crowdbench is imported from an archive (a zipped egg or a zipapp)
            rather than from files, since the suites are read by path.
    """
    root = importlib.resources.files(SUITES_PACKAGE)
    if not isinstance(root, Path):
        raise RuntimeError(
            f"crowdbench's suites are inside an archive ({root}): install crowdbench as files "
            "(pip install does)"
        )
    return root


def shipped_suites() -> dict[str, Path]:
    """The shipped suites by file stem (``"low_density"``), in name order."""
    return {p.stem: p for p in sorted(suites_dir().glob(f"*{SUITE_SUFFIX}"))}
