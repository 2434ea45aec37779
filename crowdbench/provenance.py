"""What made a result: the package version and the commit of the code that played it.

Every record of a results file and every scenario manifest carries :func:`code_version`, so
that a leaderboard can refuse results of different code (``crowdbench leaderboard
--allow-mixed``) and ``crowdbench verify`` can say which code replayed them.

The commit comes from git where crowdbench runs from its own checkout, and from the file
:data:`BUILD_COMMIT_FILE` where it runs from a wheel: ``build_hooks.py`` (the build's
``build_py`` and ``sdist`` commands) writes the checkout's commit there when the wheel or the
sdist is built, so that results made with an installed wheel say which code made them. An
sdist has no git to show edits made after it was unpacked, so it also carries the digests of
its result sources (:data:`BUILD_SOURCES_FILE`), and a wheel built from an edited one records
its commit with ``+dirty`` (:func:`sdist_commit`).

This module imports nothing of crowdbench at load time: the build loads it by its path, in a
build environment that has neither crowdbench nor its dependencies.
"""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
from pathlib import Path

# the paths of the checkout whose uncommitted changes make a results file "+dirty"
RESULT_SOURCES = ("crowdbench", "planners", "scenarios", "pyproject.toml")
# written into the built package, beside this module: one line, the commit it was built from
BUILD_COMMIT_FILE = "_build_commit.txt"
# written at the top of an sdist's tree: the SHA-256 of each file of RESULT_SOURCES in it
BUILD_SOURCES_FILE = "_build_sources.json"
UNKNOWN = "unknown"


def short_commit(commit: str) -> str:
    """A commit as boards and messages print it: 12 hex digits, keeping a ``+dirty`` mark.

    Cutting ``abc...+dirty`` to its first 12 characters would drop the mark and make results
    of uncommitted changes read as a clean commit's.
    """
    dirty = commit.endswith("+dirty")
    return commit.removesuffix("+dirty")[:12] + ("+dirty" if dirty else "")


def code_version(root: Path | None = None) -> dict[str, str]:
    """The package version and the commit of the code: its checkout's, or its build's.

    ``root`` is the folder above the package (the checkout's top, or ``site-packages``).
    """
    from crowdbench.version import __version__

    root = root or Path(__file__).resolve().parent.parent
    commit = checkout_commit(root) or built_commit(root / "crowdbench")
    return {"version": __version__, "commit": commit or UNKNOWN}


def checkout_commit(root: Path) -> str | None:
    """The commit of crowdbench's checkout at ``root``; None where ``root`` is not one.

    ``+dirty`` marks uncommitted changes to what makes results: the package, the planners (and
    their checkpoints), the suites and the pinned dependencies (:data:`RESULT_SOURCES`). Other
    tracked files (training logs being written, README, tests) do not change an episode.

    ``root`` must hold crowdbench's own ``pyproject.toml``, and that file must be in git: at
    the top of crowdbench's own work tree, or tracked by the repository around it (a copy of
    crowdbench committed into a lab's repository, whose commit then pins it). An installed
    wheel lies in ``site-packages``, and an unpacked sdist in some folder, either of which may
    sit inside some other git repository that does not track it: that commit is not ours.
    """
    if not _names_crowdbench(root):
        return None
    try:
        top = _git(root, "rev-parse", "--show-toplevel")
        if top is None:
            return None
        if Path(top).resolve() != root.resolve() and not _tracked(root, "pyproject.toml"):
            return None
        commit = _git(root, "rev-parse", "HEAD")
        if commit is None:
            return None
        dirty = _git(root, "status", "--porcelain", "--untracked-files=no", "--", *RESULT_SOURCES)
    except (OSError, subprocess.SubprocessError):
        return None
    return commit + ("+dirty" if dirty else "")


def built_commit(package: Path) -> str | None:
    """The commit the build wrote into ``package`` (:data:`BUILD_COMMIT_FILE`), if any."""
    try:
        commit = (package / BUILD_COMMIT_FILE).read_text().strip()
    except OSError:
        return None
    return commit or None


def sdist_commit(root: Path) -> str | None:
    """The commit an unpacked sdist at ``root`` carries, ``+dirty`` if its sources were edited.

    Edited: a file of :data:`RESULT_SOURCES` changed, added or removed since the sdist was
    made (:data:`BUILD_SOURCES_FILE`). An sdist made before the digests were written carries
    none, and its commit is taken as it is. None where ``root`` is no unpacked sdist.
    """
    commit = built_commit(root / "crowdbench")
    if commit is None:
        return None
    try:
        recorded = json.loads((root / BUILD_SOURCES_FILE).read_text())
    except (OSError, ValueError):
        return commit
    if recorded != source_digests(root) and not commit.endswith("+dirty"):
        commit += "+dirty"
    return commit


def source_digests(root: Path) -> dict[str, str]:
    """The SHA-256 of every file of :data:`RESULT_SOURCES` under ``root``, by its POSIX path.

    Bytecode and the build's own files (:data:`BUILD_COMMIT_FILE`) are left out.
    """
    digests = {}
    for name in RESULT_SOURCES:
        top = root / name
        for path in [top] if top.is_file() else sorted(top.rglob("*")):
            if not path.is_file() or "__pycache__" in path.parts or path.suffix == ".pyc":
                continue
            if path.name in (BUILD_COMMIT_FILE, BUILD_SOURCES_FILE):
                continue
            digests[path.relative_to(root).as_posix()] = hashlib.sha256(
                path.read_bytes()
            ).hexdigest()
    return digests


def _git(root: Path, *args: str) -> str | None:
    """``git -C root ARGS``'s output, stripped; None where git fails."""
    out = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=5)
    return out.stdout.strip() if out.returncode == 0 else None


def _tracked(root: Path, name: str) -> bool:
    """Whether git tracks ``root / name`` in the repository around ``root``."""
    return _git(root, "ls-files", "--error-unmatch", "--", name) is not None


def _names_crowdbench(root: Path) -> bool:
    """Whether ``root``'s ``pyproject.toml`` is crowdbench's."""
    try:
        text = (root / "pyproject.toml").read_text()
    except OSError:
        return False
    return re.search(r'^name\s*=\s*"crowdbench"\s*$', text, re.MULTILINE) is not None
