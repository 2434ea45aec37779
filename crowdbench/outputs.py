"""Output folders: the folder a command writes into, created, or one line saying why not.

``crowdbench run --out``, ``leaderboard --out`` and the figures of ``render`` all go through
:func:`out_folder`, so that a bad path is the same one-line error (exit code 2) everywhere.
"""

from __future__ import annotations

from pathlib import Path

from crowdbench.config import ConfigError


def out_folder(out: str | Path, source: str = "--out") -> Path:
    """``out`` as a folder, created with its parents; :class:`ConfigError` if it cannot be."""
    if not str(out).strip():
        raise ConfigError(f"{source}: empty path (give a folder)")
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ConfigError(f"{source} {path}: exists and is not a folder") from None
    except NotADirectoryError:
        raise ConfigError(f"{source} {path}: lies under a file, not a folder") from None
    except OSError as exc:
        raise ConfigError(f"{source} {path}: cannot create it: {exc.strerror}") from None
    return path
