"""Learning curves of training runs, from their ``progress.jsonl`` (one JSON line per iteration)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from crowdbench.scoring import Weights  # noqa: E402

SMOOTH_EPISODES = 500  # curves are means over about this many training episodes


def read_progress(logdir: str | Path) -> list[dict[str, Any]]:
    """The rows of ``logdir/progress.jsonl`` (a torn last line is skipped)."""
    path = Path(logdir)
    if path.is_dir():
        path = path / "progress.jsonl"
    return read_json_lines(path)


def read_json_lines(path: Path) -> list[dict[str, Any]]:
    """The JSON lines of a log that a run appends to; a torn line is skipped."""
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except ValueError:
            continue
    return rows


def policy_digest(path: Path) -> str:
    """The start (16 hex digits) of a policy file's sha256: how an evaluation line names it.

    ``training/evaluate_snapshots.py --policy`` records it, since a shipped file's name may
    later hold another policy; ``training/compare.py`` keeps the lines of the file as it is now.
    """
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def exported_steps(policy_file: Path) -> int | None:
    """The env steps an exported policy was trained for, from the JSON beside it."""
    record = Path(policy_file).with_suffix(".json")
    if not record.is_file():
        return None
    steps = json.loads(record.read_text()).get("steps")
    return int(steps) if steps is not None else None


def smoothed(rows: list[dict[str, Any]], key: str, window: int = SMOOTH_EPISODES) -> np.ndarray:
    """Episode-weighted running mean of ``key`` over the last ``window`` episodes, per row."""
    values = np.array([r[key] if r.get(key) is not None else 0.0 for r in rows], dtype=float)
    weights = np.array([r.get("episodes", 0) if r.get(key) is not None else 0 for r in rows], float)
    out = np.full(len(rows), np.nan)
    num = den = 0.0
    start = 0
    for i in range(len(rows)):
        num += values[i] * weights[i]
        den += weights[i]
        while den - weights[start] >= window and start < i:
            num -= values[start] * weights[start]
            den -= weights[start]
            start += 1
        if den > 0:
            out[i] = num / den
    return out


def read_evaluations(folder: str | Path) -> list[dict[str, Any]]:
    """The held-out scores of a run's states, from ``folder/evaluations.jsonl``, by steps.

    ``training/evaluate_snapshots.py`` writes one line a scored state (state, steps, seed,
    episodes, success, collision, timeout, ``M_cdr``, ``F``). Only the protocol most lines use
    (seed and episodes) is kept, one line per steps (a ``last.pt`` scored at a snapshot's steps
    is the same state); none when the file is missing.
    """
    protocols = evaluation_protocols(folder)
    return protocols[0] if protocols else []


def evaluation_protocols(folder: str | Path) -> list[list[dict[str, Any]]]:
    """Every protocol's held-out scores (:func:`read_evaluations`), the most states first.

    A protocol is an episode count and the seeds it was played on: the 100-episode pass over
    every snapshot on seed 500 and the finalists again on 10 x 500 episodes of seeds 504-513,
    say (``evaluate_snapshots.py --seeds``, whose lines name their ``seeds``, first and last;
    a line without is its one seed). Each is one line per steps, in step order; a protocol
    of several seeds has each state's rates, metrics and scores (:data:`AVERAGED_KEYS`)
    averaged over its seeds, as a board averages them, with ``seed`` its first. Left out:
    lines without steps (an exported policy with no JSON), and an exported policy
    (``--policy``) that is not one of the run's own
    states (a ``step_<steps>.pt`` or ``last.pt`` at its steps): the start of a warm start, for
    instance, whose steps are another run's. Ties go to the protocol of more episodes.
    """
    path = Path(folder) / "evaluations.jsonl"
    if not path.is_file():
        return []
    rows = [r for r in read_json_lines(path) if r.get("steps") is not None]
    own = {r["steps"] for r in rows if _OWN_STATE.fullmatch(str(r.get("state", "")))}
    rows = [r for r in rows if r["steps"] in own]
    # (episodes, (first seed, last seed)) -> steps -> seed -> line; a field may be missing
    groups: dict[tuple[Any, tuple[Any, ...]], dict[int, dict[Any, dict[str, Any]]]] = {}
    for r in rows:
        seeds = tuple(r.get("seeds") or (r.get("seed"), r.get("seed")))
        by_steps = groups.setdefault((r.get("episodes"), seeds), {})
        by_steps.setdefault(r["steps"], {})[r.get("seed")] = r  # a state scored again: the last
    out = []
    for (episodes, seeds), by_steps in groups.items():
        lines = []
        for steps in sorted(by_steps):
            per_seed = list(by_steps[steps].values())
            line = {**per_seed[0], "seed": seeds[0], "seeds": list(seeds), "episodes": episodes}
            for key in AVERAGED_KEYS:
                if key not in line:
                    continue  # a line written before evaluate_snapshots kept it
                values = [r[key] for r in per_seed if r.get(key) is not None]
                line[key] = float(np.mean(values)) if values else None
            lines.append(line)
        n_seeds = seeds[1] - seeds[0] + 1 if None not in seeds else 1
        out.append((len(lines), (episodes or 0) * n_seeds, lines))
    out.sort(key=lambda item: (-item[0], -item[1]))
    return [lines for _, _, lines in out]


# what a several-seed protocol's line averages over its seeds: every rate, metric and score
# evaluate_snapshots writes (the comfort metrics and F's parts since they were kept), so that
# none is one seed's beside the others' mean; F's parts are named by their weights
_PARTS = tuple(f"F_{part.name}" for part in dataclasses.fields(Weights))
AVERAGED_KEYS = ("success", "collision", "timeout", "M_cdr", "F", "M_dr", "M_md") + _PARTS
_OWN_STATE = re.compile(r"step_\d+\.pt|last\.pt")  # a run's own training states


def protocol_label(line: dict[str, Any]) -> str:
    """How a protocol's held-out points are named in a legend: its episodes and seeds."""
    first, last = line.get("seeds") or (line["seed"], line["seed"])
    if first == last:
        return f"{line['episodes']} ep. of seed {first}"
    return f"{last - first + 1} x {line['episodes']} ep. of seeds {first}-{last}"


# how each protocol's held-out points are drawn, most lines first: colour, marker, size (a
# finalist scored by both shows a dot on a square)
HELD_OUT_STYLES = (("C3", "o", 4), ("C2", "s", 7), ("C4", "^", 8))


def rate_limits(values: list[float] | np.ndarray, margin: float = 0.05) -> tuple[float, float]:
    """The y range of a rate panel: the plotted rates with ``margin`` either side.

    Within [-0.02, 1.02], so that a run whose collisions stay near 4 % is not drawn flat on a
    0-1 axis. No finite value: the whole [-0.02, 1.02].
    """
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return -0.02, 1.02
    return max(-0.02, float(finite.min()) - margin), min(1.02, float(finite.max()) + margin)


# each figure's panels: the progress log's key, the title, and the held-out key drawn on it
PANELS: tuple[tuple[str, str, str | None], ...] = (
    ("return", "mean episode return", None),
    ("success_rate", "success rate", "success"),
    ("collision_rate", "collision rate", "collision"),
)


def _run_folder(logdir: str | Path) -> Path:
    """The run folder of ``logdir``: itself, or the folder of the progress log it names."""
    return Path(logdir) if Path(logdir).is_dir() else Path(logdir).parent


def _curve(ax: Any, rows: list[dict[str, Any]], key: str, **style: Any) -> np.ndarray:
    """Draw ``key``'s smoothed curve on ``ax``; return the values the panel's range is made of.

    The range leaves out the first rows' means over a handful of episodes (a 100 % collision
    rate over the first two, say): they are drawn, clipped.
    """
    curve = smoothed(rows, key)
    seen = np.cumsum([r.get("episodes", 0) for r in rows])
    ax.plot(np.array([r["env_steps"] for r in rows], dtype=float), curve, **style)
    return curve[seen >= SMOOTH_EPISODES // 5]


def _save(fig: Any, out_png: str | Path, legend: bool) -> Path:
    """Lay ``fig`` out (room under the panels for a legend), write it, close it."""
    fig.tight_layout(rect=(0, 0.09 if legend else 0, 1, 1))
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
    return out_png


def plot_training(
    logdir: str | Path,
    out_png: str | Path,
    mark_steps: int | None = None,
    until: int | None = None,
) -> Path:
    """Plot mean return, success rate and collision rate against environment steps.

    Args:
        logdir: a run folder (or its ``progress.jsonl``).
        out_png: the figure to write.
        mark_steps: draw a dashed line at this many steps, labelled "exported" (a policy
            exported from a snapshot before the end of the run).
        until: plot only the iterations (and held-out scores) up to this many environment
            steps: a run that went on after the policy was shipped.

    Each curve is the mean over the last ~:data:`SMOOTH_EPISODES` finished training episodes
    (stochastic policy), against the environment steps collected so far. Where the run folder
    has held-out scores (:func:`evaluation_protocols`), the success and collision panels show
    them as points, one marker a protocol: the deterministic policy of each scored state.
    A rate panel spans the rates it draws (:func:`rate_limits`), not 0-1.
    """
    rows = read_progress(logdir)
    folder = _run_folder(logdir)
    protocols = evaluation_protocols(folder)[: len(HELD_OUT_STYLES)]
    if until is not None:
        rows = [r for r in rows if r["env_steps"] <= until]
        protocols = [[r for r in p if r["steps"] <= until] for p in protocols]
    protocols = [p for p in protocols if p]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for ax, (key, title, held_key) in zip(axes, PANELS, strict=True):
        drawn: list[float] = []
        if rows:
            drawn.extend(_curve(ax, rows, key, lw=1.5, label="training episodes"))
        for i, (held_out, (colour, marker, size)) in enumerate(
            zip(protocols, HELD_OUT_STYLES, strict=False)
        ):
            if not held_key:
                break
            first = held_out[0]
            drawn.extend(r[held_key] for r in held_out)
            ax.plot(
                [r["steps"] for r in held_out],
                [r[held_key] for r in held_out],
                marker,
                color=colour,
                ms=size,
                zorder=3 - 0.1 * i,  # the larger later markers behind the main protocol's
                label=f"held out (deterministic, {protocol_label(first)})",
            )
        ax.set_title(title)
        ax.set_xlabel("environment steps")
        ax.grid(alpha=0.3)
        if key.endswith("rate"):
            ax.set_ylim(*rate_limits(drawn))
        if mark_steps is not None:
            ax.axvline(mark_steps, color="0.3", ls="--", lw=1, label=f"exported ({mark_steps:.3g})")
    name = run_name(folder)
    fig.suptitle(f"{name}: training curves (means over ~{SMOOTH_EPISODES} episodes)")
    # One legend under the panels, from the panel that draws every kind of line: inside a
    # panel it covered the rates.
    legend = mark_steps is not None or bool(protocols)
    if legend:
        handles, labels = axes[-1].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=min(len(handles), 4), fontsize=8)
    return _save(fig, out_png, legend)


def run_name(folder: Path) -> str:
    """A run's name: its config's ``name``, else the folder's."""
    if (folder / "config.yaml").exists():
        return str(yaml.safe_load((folder / "config.yaml").read_text()).get("name", folder.name))
    return folder.name


def plot_runs(
    logdirs: list[str | Path],
    out_png: str | Path,
    labels: list[str] | None = None,
    mark_steps: int | None = None,
    until: int | None = None,
) -> Path:
    """Several runs' learning curves in one figure, to compare them: a sweep, or draws.

    Args:
        logdirs: run folders (or their ``progress.jsonl``), two or more.
        out_png: the figure to write.
        labels: one a run, in order (default: each run's name, :func:`run_name`). Runs that
            share a label share a colour and one legend entry: draws of one setting, say.
        mark_steps: draw a dashed line at this many env steps (an exported snapshot's, say).
        until: plot only up to this many env steps.

    The panels are :func:`plot_training`'s three (each run's training curve, with its main
    protocol's held-out success and collision rates as points in its colour), and a fourth of
    the held-out composite ``F`` by steps, each run's points joined, where any run was scored:
    the figure a comparison is judged by.
    """
    folders = [_run_folder(d) for d in logdirs]
    names = list(labels) if labels is not None else [run_name(f) for f in folders]
    if len(names) != len(folders):
        raise ValueError(f"{len(names)} labels for {len(folders)} runs")
    colours = {name: f"C{i % 10}" for i, name in enumerate(dict.fromkeys(names))}
    runs = []
    for logdir, folder in zip(logdirs, folders, strict=True):
        rows = read_progress(logdir)
        protocols = evaluation_protocols(folder)
        held_out = protocols[0] if protocols else []
        if until is not None:
            rows = [r for r in rows if r["env_steps"] <= until]
            held_out = [r for r in held_out if r["steps"] <= until]
        runs.append((rows, held_out))
    scored = [held for _, held in runs if held]
    panels: list[tuple[str | None, str, str | None]] = list(PANELS)
    if scored:
        panels.append((None, "held-out F (deterministic)", "F"))
    fig, axes = plt.subplots(1, len(panels), figsize=(4.3 * len(panels), 3.6), sharex=True)
    labelled: set[str] = set()
    for ax, (key, title, held_key) in zip(axes, panels, strict=True):
        drawn: list[float] = []
        for (rows, held_out), name in zip(runs, names, strict=True):
            colour = colours[name]
            if key is not None and rows:
                # one legend entry a label, from the first panel
                label = name if ax is axes[0] and name not in labelled else None
                labelled.add(name)
                style = {"lw": 1.2, "color": colour, "alpha": 0.85, "label": label}
                drawn.extend(_curve(ax, rows, key, **style))
            if held_key and held_out:
                values = [r[held_key] for r in held_out if r.get(held_key) is not None]
                at = [r["steps"] for r in held_out if r.get(held_key) is not None]
                drawn.extend(values)
                ax.plot(at, values, "o-" if key is None else "o", color=colour, ms=4, lw=0.8)
        ax.set_title(title)
        ax.set_xlabel("environment steps")
        ax.grid(alpha=0.3)
        if held_key:
            ax.set_ylim(*rate_limits(drawn))
        if mark_steps is not None:
            mark = f"marked ({mark_steps:.3g})" if ax is axes[0] else None
            ax.axvline(mark_steps, color="0.3", ls="--", lw=1, label=mark)
    protocol = {protocol_label(held[0]) for held in scored}
    held = f"; points: held out, {protocol.pop()}" if len(protocol) == 1 else ""
    held = held or ("; points: held out, each run's main protocol" if scored else "")
    means = f"means over ~{SMOOTH_EPISODES} episodes"
    fig.suptitle(f"{len(folders)} runs: training curves ({means}){held}")
    handles, legend_labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, legend_labels, loc="lower center", ncol=min(len(handles), 5), fontsize=8)
    return _save(fig, out_png, legend=True)
