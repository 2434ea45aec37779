"""What made a result: the package version and the commit of crowdbench's checkout.

Every record of a results file and every scenario manifest carries :func:`code_version`, so
that a leaderboard can refuse results of different code (``crowdbench leaderboard
--allow-mixed``) and ``crowdbench verify`` can say which code replayed them.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from crowdbench.version import __version__

# the paths of the checkout whose uncommitted changes make a results file "+dirty"
RESULT_SOURCES = ("crowdbench", "planners", "scenarios", "pyproject.toml")


def short_commit(commit: str) -> str:
    """A commit as boards and messages print it: 12 hex digits, keeping a ``+dirty`` mark.

    Cutting ``abc...+dirty`` to its first 12 characters would drop the mark and make results
    of uncommitted changes read as a clean commit's.
    """
    dirty = commit.endswith("+dirty")
    return commit.removesuffix("+dirty")[:12] + ("+dirty" if dirty else "")


def code_version(root: Path | None = None) -> dict[str, str]:
    """The package version and, where the code is a git checkout of crowdbench, its commit.

    ``+dirty`` marks uncommitted changes to what makes results: the package, the planners (and
    their checkpoints), the suites and the pinned dependencies (:data:`RESULT_SOURCES`). Other
    tracked files (training logs being written, README, tests) do not change an episode. An
    installed wheel lies in ``site-packages``, whose folder may sit inside some other git
    repository: only a folder holding crowdbench's own ``pyproject.toml`` is asked.
    """
    root = root or Path(__file__).resolve().parent.parent
    commit = "unknown"
    if not _is_checkout(root):
        return {"version": __version__, "commit": commit}
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
        if out.returncode == 0:
            commit = out.stdout.strip()
            dirty = subprocess.run(
                ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "--"]
                + list(RESULT_SOURCES),
                capture_output=True,
                text=True,
                timeout=5,
            )
            if dirty.stdout.strip():
                commit += "+dirty"
    except (OSError, subprocess.SubprocessError):
        pass
    return {"version": __version__, "commit": commit}


def _is_checkout(root: Path) -> bool:
    """Whether ``root`` is crowdbench's source tree: its ``pyproject.toml`` names crowdbench."""
    try:
        text = (root / "pyproject.toml").read_text()
    except OSError:
        return False
    return re.search(r'^name\s*=\s*"crowdbench"\s*$', text, re.MULTILINE) is not None
