"""Keep a training run's resume state in git between sessions, and put it back.

A run that spans sessions keeps in the repository only what resuming and its curves need:
its training state (``checkpoints/last.pt``), its config and warm-start record, and its
progress log thinned to at most ``--rows`` iterations and gzipped: a few hundred kB, where the
full log and snapshots stay in the ignored ``runs/``.

    python training/resume.py keep runs/train/intention_gru_high        # -> training/resume/NAME/
    python training/resume.py restore intention_gru_high runs/train/intention_gru_high

then ``crowdbench train CONFIG --out RUN`` continues from the restored state. The run's name
is its config's ``name``.

Snapshots (``checkpoints/step_<steps>.pt``) are not kept unless named: ``keep RUN --snapshot
step_5000160.pt`` keeps that one's weights alone (actor, critic and counters, about half a
training state: what a warm start, an export or ``training/evaluate_snapshots.py`` needs), and
``restore`` puts it back. The others' held-out scores stay in ``evaluations.jsonl``
(``training/evaluate_snapshots.py`` writes it), which is kept with the run.
"""

from __future__ import annotations

import argparse
import gzip
import json
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path

import yaml

RESUME_ROOT = Path(__file__).resolve().parent / "resume"
STATE = Path("checkpoints") / "last.pt"
PROGRESS = "progress.jsonl"
# copied as they are
KEPT_FILES = ("config.yaml", "init_from.json", "evaluations.jsonl", "amended.jsonl")
SNAPSHOTS = "snapshots"  # kept snapshots' weights, under training/resume/NAME/
WEIGHT_KEYS = ("iter", "actor_state_dict", "critic_state_dict", "env_steps", "wall_time")
DEFAULT_ROWS = 2000  # iterations kept of the progress log: enough for its curves


def thin(lines: Sequence[str], rows: int) -> list[str]:
    """Every ``k``-th iteration's line (``k`` the least keeping at most ``rows``), and the last.

    Lines that are not JSON (a torn last line) are dropped.
    """
    good = []
    for line in lines:
        try:
            json.loads(line)
        except ValueError:
            continue
        good.append(line)
    if len(good) <= rows:
        return good
    step = -(-len(good) // max(rows - 1, 1))  # ceil: rows - 1 picks, then the last line
    kept = good[::step]
    if kept[-1] is not good[-1]:
        kept.append(good[-1])
    return kept


def run_name(run: Path) -> str:
    """The run's name: its config's ``name``."""
    config = run / "config.yaml"
    if not config.is_file():
        raise SystemExit(f"{run}: no config.yaml: not a training run folder")
    name = yaml.safe_load(config.read_text()).get("name")
    if not isinstance(name, str) or not name or "/" in name or name.startswith("."):
        raise SystemExit(f"{config}: name {name!r} is not a plain file name")
    return name


def keep(
    run: Path,
    rows: int = DEFAULT_ROWS,
    root: Path = RESUME_ROOT,
    snapshots: Sequence[str] = (),
) -> Path:
    """Copy ``run``'s resume state and thinned, gzipped progress log to ``root/NAME/``.

    ``snapshots``: file names under ``RUN/checkpoints/`` whose weights are kept too.
    """
    state = run / STATE
    if not state.is_file():
        raise SystemExit(f"{run}: no {STATE} to keep")
    wanted = [run / "checkpoints" / name for name in snapshots]
    missing = [str(p) for p in wanted if not p.is_file()]
    if missing:
        raise SystemExit(f"no such snapshot: {', '.join(missing)}")
    dest = root / run_name(run)
    dest.mkdir(parents=True, exist_ok=True)
    if wanted:
        import torch  # only here: keeping a state alone needs no torch
    for path in wanted:
        full = torch.load(path, weights_only=True, map_location="cpu")
        (dest / SNAPSHOTS).mkdir(exist_ok=True)
        weights = {k: full[k] for k in WEIGHT_KEYS if k in full}
        torch.save(weights, dest / SNAPSHOTS / path.name)
    shutil.copy2(state, dest / "last.pt")
    for name in KEPT_FILES:
        if (run / name).is_file():
            shutil.copy2(run / name, dest / name)
    progress = run / PROGRESS
    lines = progress.read_text().splitlines() if progress.is_file() else []
    with gzip.open(dest / f"{PROGRESS}.gz", "wt") as f:
        f.writelines(line + "\n" for line in thin(lines, rows))
    return dest


def restore(name: str, run: Path, root: Path = RESUME_ROOT) -> Path:
    """Put ``root/NAME/``'s state and log back into ``run`` (refusing to overwrite a state)."""
    src = root / name
    if not (src / "last.pt").is_file():
        known = sorted(p.name for p in root.iterdir()) if root.is_dir() else []
        raise SystemExit(f"no kept state {src} (kept: {', '.join(known) or 'none'})")
    if (run / STATE).exists():
        raise SystemExit(f"{run / STATE} exists: restore into a run folder without a state")
    (run / STATE).parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(src / "last.pt", run / STATE)
    for f in KEPT_FILES:
        if (src / f).is_file():
            shutil.copy2(src / f, run / f)
    for snap in sorted((src / SNAPSHOTS).glob("*.pt")):
        shutil.copy2(snap, run / STATE.parent / snap.name)
    log = src / f"{PROGRESS}.gz"
    if log.is_file():
        with gzip.open(log, "rt") as f:
            (run / PROGRESS).write_text(f.read())
    return run


def main(argv: Sequence[str] | None = None) -> int:
    """``keep RUN`` or ``restore NAME RUN``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    k = sub.add_parser("keep", help="copy RUN's resume state into training/resume/NAME/")
    k.add_argument("run", type=Path)
    k.add_argument("--rows", type=int, default=DEFAULT_ROWS, help="progress rows kept (2000)")
    k.add_argument(
        "--snapshot",
        action="append",
        default=[],
        help="also keep this snapshot's weights (a file name under RUN/checkpoints/; repeatable)",
    )
    r = sub.add_parser("restore", help="put training/resume/NAME/ back into RUN")
    r.add_argument("name")
    r.add_argument("run", type=Path)
    args = parser.parse_args(argv)
    if args.command == "keep":
        if args.rows < 2:
            parser.error("--rows must be at least 2")
        print(keep(args.run, args.rows, snapshots=args.snapshot))
    else:
        print(restore(args.name, args.run))
    return 0


if __name__ == "__main__":
    sys.exit(main())
