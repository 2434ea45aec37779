"""Whether a challenger replaces a shipped policy: the paired difference of ``F`` by seed.

Run ``python training/compare.py RUN --challenger step_<steps>.pt --shipped NAME.pt``. Both
policies' per-seed lines are read from ``RUN/evaluations.jsonl`` (``--shipped-from OTHER_RUN``
reads the shipped policy's from another run's), as ``training/evaluate_snapshots.py --seed 504
--seeds 20 --episodes 500 --state STATE --policy planners/checkpoints/NAME.pt`` writes them.
It prints a line per seed (both ``F``, their difference, both collision rates), then the mean
difference, its standard error over seeds and the verdict of the replacement rule
(docs/definitions.md §6): the challenger replaces the shipped policy only when its mean ``F``
over the 20 held-out seeds 504-523 is at least two standard errors of the paired difference
higher. Exit status 0 when it does, 1 when it does not, 2 when a seed is missing (it names the
seeds and the command that scores them).

``--smoothness`` adds the tie-break for a policy trained with the curvature term (``_Traj``):
a challenger that ``F`` cannot separate from the shipped policy (its paired difference within
the margin of 0 either way: it neither leads by two standard errors nor trails by two)
replaces the shipped policy all the same when its mean ``M_cdr`` is lower by at least two
standard errors of the paired ``M_cdr`` difference. Smoothness is what such a policy is
trained for, and ``F`` weighs it by 0.12 only (``F_traj``), so among policies that ``F``
cannot separate the smoother is the better ``_Traj`` policy. (Why the tie-break is symmetric,
and why a candidate judged after the amendment is scored on fresh seeds, ``--seed 524 --seeds
20``: docs/definitions.md §6.)

A shipped file's name outlives the policy in it: lines scored under that name before a new
policy was shipped are of the old one. So when ``--shipped`` names a file in
``planners/checkpoints/`` (``--checkpoints``), only its lines of that file's policy count: those
with its digest (``sha256``, which ``training/evaluate_snapshots.py --policy`` records), or,
in lines older than the digest, its steps (the JSON beside it). A seed whose lines are all of
another version is missing, and the error says so and how to score it; ``--any-version``
takes the lines as they are (to redo a comparison made before a checkpoint changed).

Pairing by seed takes out what the seeds share: a seed's ``F`` spreads by 0.05-0.1 about the
mean over seeds for any policy, and two policies' spreads mostly move together, so the paired
difference's standard error (about 0.008 for two snapshots of one run) is a fraction of either
mean's.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from crowdbench.training.curves import exported_steps, policy_digest, read_json_lines

EVALUATIONS = "evaluations.jsonl"
FIRST_SEED, SEEDS = 504, 20  # the held-out seeds of the replacement rule: 504-523
EPISODES = 500
MARGIN = 2.0  # standard errors of the paired difference the challenger must lead by
CHECKPOINTS = Path(__file__).resolve().parent.parent / "planners" / "checkpoints"


def shipped_version(checkpoints: Path, name: str) -> dict | None:
    """``{"sha256", "steps"}`` of the policy file ``checkpoints/name``; ``None`` if absent.

    ``steps`` comes from the JSON beside it (``None`` without one).
    """
    path = checkpoints / name
    if not path.is_file():
        return None
    return {"sha256": policy_digest(path), "steps": exported_steps(path)}


def of_version(row: dict, version: dict) -> bool:
    """Whether evaluation line ``row`` is of the policy ``version`` identifies.

    By the digest where the line has one; a line older than the digest by its steps.
    """
    if "sha256" in row:
        return bool(row["sha256"] == version["sha256"])
    return version["steps"] is not None and row.get("steps") == version["steps"]


def per_seed(path: Path, state: str, episodes: int, version: dict | None = None) -> dict[int, dict]:
    """``seed -> line`` of ``state`` at ``episodes`` in an ``evaluations.jsonl``.

    The last line wins: a state scored twice at one seed gives the same line (the play is
    deterministic). With ``version`` (:func:`shipped_version`), only the lines of that policy.
    """
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file (training/evaluate_snapshots.py writes it)")
    rows: dict[int, dict] = {}
    for row in read_json_lines(path):
        if row.get("state") == state and row.get("episodes") == episodes:
            if version is None or of_version(row, version):
                rows[int(row["seed"])] = row
    return rows


def paired(challenger: Sequence[float], shipped: Sequence[float]) -> tuple[float, float, float]:
    """The per-seed differences ``challenger - shipped``: mean, deviation and standard error.

    The deviation is the sample's (``ddof`` 1); at least two seeds.
    """
    diff = np.asarray(challenger, dtype=float) - np.asarray(shipped, dtype=float)
    if diff.size < 2:
        raise ValueError("a paired difference needs at least two seeds")
    sd = float(np.std(diff, ddof=1))
    return float(diff.mean()), sd, sd / math.sqrt(diff.size)


def replaces(mean: float, se: float, margin: float = MARGIN) -> bool:
    """The rule: a lead of at least ``margin`` standard errors, and a lead at all."""
    return mean > 0.0 and mean >= margin * se


def smoother(
    f_mean: float, f_se: float, mcdr_mean: float, mcdr_se: float, margin: float = MARGIN
) -> bool:
    """The ``_Traj`` tie-break: ``F`` within ``margin`` of level, and less ``M_cdr`` by it.

    ``f_mean`` and ``mcdr_mean`` are the paired differences challenger minus shipped, and
    ``f_se`` and ``mcdr_se`` their standard errors. A challenger that trails by ``margin``
    standard errors of ``F`` or more has lost; one that leads by that much passes
    :func:`replaces` before it gets here.
    """
    return f_mean > -margin * f_se and mcdr_mean < 0.0 and -mcdr_mean >= margin * mcdr_se


def main(argv: Sequence[str] | None = None) -> int:
    """Print the per-seed comparison and the rule's verdict; the exit status says it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="the challenger's run folder")
    parser.add_argument(
        "--challenger", required=True, metavar="STATE", help="its state, e.g. step_1000320.pt"
    )
    parser.add_argument(
        "--shipped",
        required=True,
        metavar="NAME",
        help="the shipped policy's line name in evaluations.jsonl: its file name, "
        "e.g. intention_gru_high.pt",
    )
    parser.add_argument(
        "--shipped-from",
        type=Path,
        metavar="RUN",
        help="the run folder whose evaluations.jsonl holds the shipped policy's lines "
        "(default: the challenger's)",
    )
    parser.add_argument("--seed", type=int, default=FIRST_SEED, help="first held-out seed")
    parser.add_argument("--seeds", type=int, default=SEEDS, help="held-out seeds from --seed on")
    parser.add_argument("--episodes", type=int, default=EPISODES, help="episodes per seed")
    parser.add_argument(
        "--margin", type=float, default=MARGIN, help="standard errors the lead must reach"
    )
    parser.add_argument(
        "--checkpoints",
        type=Path,
        default=CHECKPOINTS,
        metavar="DIR",
        help="where the shipped policy files are (default planners/checkpoints): the lines of "
        "a --shipped file there count only if they are of the policy it holds now",
    )
    parser.add_argument(
        "--any-version",
        action="store_true",
        help="take the --shipped lines as they are, whichever policy the name held when they "
        "were scored",
    )
    parser.add_argument(
        "--smoothness",
        action="store_true",
        help="the challenger is trained with the curvature term (_Traj): a challenger level "
        "on F replaces the shipped policy when it is smoother by the margin (M_cdr)",
    )
    args = parser.parse_args(argv)
    if args.seeds < 2 or args.episodes < 1:
        parser.error("--seeds must be at least 2 and --episodes at least 1")
    seeds = list(range(args.seed, args.seed + args.seeds))
    version = None if args.any_version else shipped_version(args.checkpoints, args.shipped)
    shipped_path = (args.shipped_from or args.run) / EVALUATIONS
    try:
        new = per_seed(args.run / EVALUATIONS, args.challenger, args.episodes)
        old = per_seed(shipped_path, args.shipped, args.episodes, version)
        if version is not None:
            other = per_seed(shipped_path, args.shipped, args.episodes)
            stale = sorted(s for s in seeds if s in other and s not in old)
            if stale:
                print(
                    f"error: the {args.shipped} lines of seeds {_ranges(stale)} in "
                    f"{shipped_path} are of another policy than "
                    f"{args.checkpoints / args.shipped} holds now (sha256 {version['sha256']}, "
                    f"{version['steps']} steps; theirs: {other[stale[0]].get('steps')} steps): "
                    "they were scored before it was shipped (--any-version takes them)",
                    file=sys.stderr,
                )
    except FileNotFoundError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    missing = {
        name: [s for s in seeds if s not in rows]
        for name, rows in ((args.challenger, new), (args.shipped, old))
    }
    if any(missing.values()):
        for name, absent in missing.items():
            if absent:
                print(
                    f"error: {name} has no {args.episodes}-episode line for seeds "
                    f"{_ranges(absent)}",
                    file=sys.stderr,
                )
        print(
            f"score them with: python training/evaluate_snapshots.py CONFIG --out RUN "
            f"--seed {args.seed} --seeds {args.seeds} --episodes {args.episodes} "
            f"--state {args.challenger} --policy planners/checkpoints/{args.shipped}",
            file=sys.stderr,
        )
        return 2
    if args.smoothness:
        lacking = [s for s in seeds if "M_cdr" not in new[s] or "M_cdr" not in old[s]]
        if lacking:
            print(
                f"error: --smoothness needs M_cdr in every line; seeds {_ranges(lacking)} "
                "lack it (score them again with training/evaluate_snapshots.py)",
                file=sys.stderr,
            )
            return 2
    print(
        f"{args.challenger} against {args.shipped}: {args.episodes} episodes of each of seeds "
        f"{seeds[0]}-{seeds[-1]}"
    )
    mcdr_head = f" {'M_cdr shipped':>14} {'challenger':>11}" if args.smoothness else ""
    print(
        f"{'seed':>5} {'F shipped':>10} {'F challenger':>13} {'difference':>11} "
        f"{'collision shipped':>18} {'challenger':>11}{mcdr_head}"
    )
    for s in seeds:
        mcdr = f" {old[s]['M_cdr']:>14.4f} {new[s]['M_cdr']:>11.4f}" if args.smoothness else ""
        print(
            f"{s:>5} {old[s]['F']:>10.3f} {new[s]['F']:>13.3f} {new[s]['F'] - old[s]['F']:>+11.3f} "
            f"{old[s]['collision']:>18.1%} {new[s]['collision']:>11.1%}{mcdr}"
        )
    f_old, f_new = [old[s]["F"] for s in seeds], [new[s]["F"] for s in seeds]
    mean, se = _summary("F", f_old, f_new, 3, args.margin)
    verdict = replaces(mean, se, args.margin)
    rule = f"the rule: a lead of at least {args.margin:g} standard errors"
    if args.smoothness and not verdict:
        c_old = [old[s]["M_cdr"] for s in seeds]
        c_mean, c_se = _summary("M_cdr", c_old, [new[s]["M_cdr"] for s in seeds], 4, args.margin)
        verdict = smoother(mean, se, c_mean, c_se, args.margin)
        rule = (
            f"the _Traj tie-break: F within {args.margin:g} standard errors of the shipped "
            f"policy's and M_cdr lower by at least {args.margin:g}"
        )
    print(f"{'replaces' if verdict else 'does not replace'} the shipped policy ({rule})")
    return 0 if verdict else 1


def _summary(
    name: str,
    shipped: Sequence[float],
    challenger: Sequence[float],
    digits: int,
    margin: float,
) -> tuple[float, float]:
    """Print both means of ``name`` and their paired difference; return its mean and error."""
    mean, sd, se = paired(challenger, shipped)
    print(
        f"mean {name}: shipped {np.mean(shipped):.{digits}f}, challenger "
        f"{np.mean(challenger):.{digits}f}; paired difference {mean:+.{digits}f} ± "
        f"{sd:.{digits}f} a seed (standard error {se:.{digits}f}, {margin:g} of them "
        f"{margin * se:.{digits}f})"
    )
    return mean, se


def _ranges(seeds: Sequence[int]) -> str:
    """``[504, 505, 506, 510]`` -> ``504-506, 510`` (sorted seeds)."""
    spans = []
    start = prev = seeds[0]
    for seed in seeds[1:]:
        if seed != prev + 1:
            spans.append((start, prev))
            start = seed
        prev = seed
    spans.append((start, prev))
    return ", ".join(f"{a}-{b}" if b != a else f"{a}" for a, b in spans)


if __name__ == "__main__":
    sys.exit(main())
