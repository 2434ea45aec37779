"""Whether two training settings differ, over independent draws: an exact permutation test.

Run ``python training/compare_draws.py RUN RUN ... --against RUN RUN ...``. Each RUN is a run
folder whose held-out scores ``training/evaluate_snapshots.py`` wrote (``RUN/evaluations.jsonl``,
the protocol most of its lines use: one seed and an episode count, ``--seed 502 --episodes 200``
say); the runs before ``--against`` are one setting's draws (torch seeds), those after it the
other's. For each steps at which every run was scored (``--steps`` picks some), it prints a
markdown table: per metric (``F``, success, collision, timeout, ``M_cdr``) each draw's value,
each setting's mean and standard deviation, the difference of the means (the second setting
minus the first) and its p-value.

The p-value is the permutation test's: the share of the ways to split the pooled draws into
two groups of the settings' sizes whose difference of means is at least as far from 0 as the
one observed (``--alternative greater``: at least as high; ``less``: at least as low). All
``C(n_a + n_b, n_a)`` splits are counted where there are at most 100,000 (252 for five draws a
setting, 12,870 for eight); above that, 100,000 splits drawn at random (``(hits + 1) /
(100,000 + 1)``, the sampled test's estimate that cannot be 0). The test assumes only that,
were the settings alike, every split would be as likely as the one drawn: no normal law, which
five to ten draws could not show. It compares whole runs: the episodes within a run are not
independent draws of the setting, so their count does not enter.

Exit status 0, or 2 when a run has no ``evaluations.jsonl``, the runs were scored on different
protocols, or no steps is common to them all (each named).
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from crowdbench.training.curves import read_evaluations

EXACT_LIMIT = 100_000  # splits counted one by one up to this many; sampled above
SAMPLES = 100_000  # random splits of the sampled test
TIE = 1e-12  # differences of means this close to the observed one count as reaching it
METRICS = (  # line key, heading, as a percentage
    ("F", "`F`", False),
    ("success", "success", True),
    ("collision", "collision", True),
    ("timeout", "timeout", True),
    ("M_cdr", "`M_cdr`", False),
)
ALTERNATIVES = ("two-sided", "greater", "less")


def permutation_p(
    a: Sequence[float], b: Sequence[float], alternative: str = "two-sided", seed: int = 0
) -> tuple[float, int, bool]:
    """The permutation test of ``mean(b) - mean(a)``: p-value, splits counted, whether exact.

    ``alternative``: ``two-sided`` (the difference at least as far from 0 as observed),
    ``greater`` (at least as high) or ``less`` (at least as low). ``seed``: the generator of
    the sampled test, used where there are more than :data:`EXACT_LIMIT` splits.
    """
    if alternative not in ALTERNATIVES:
        raise ValueError(f"alternative must be one of {', '.join(ALTERNATIVES)}")
    if not a or not b:
        raise ValueError("each group needs at least one value")
    pooled = np.asarray([*a, *b], dtype=float)
    n, k = pooled.size, len(a)
    total = pooled.sum()
    observed = float(np.mean(b) - np.mean(a))
    exact = math.comb(n, k) <= EXACT_LIMIT
    if exact:
        groups = np.fromiter(
            itertools.chain.from_iterable(itertools.combinations(range(n), k)), dtype=np.intp
        ).reshape(-1, k)
    else:
        rng = np.random.default_rng(seed)
        groups = np.argsort(rng.random((SAMPLES, n)), axis=1)[:, :k]
    sum_a = pooled[groups].sum(axis=1)
    # each split's mean(b) - mean(a), where a is the group drawn
    diffs = (total - sum_a) / (n - k) - sum_a / k
    if alternative == "two-sided":
        hits = int(np.count_nonzero(np.abs(diffs) >= abs(observed) - TIE))
    elif alternative == "greater":
        hits = int(np.count_nonzero(diffs >= observed - TIE))
    else:
        hits = int(np.count_nonzero(diffs <= observed + TIE))
    if exact:
        return hits / len(groups), len(groups), True
    return (hits + 1) / (SAMPLES + 1), SAMPLES, False


def scores(run: Path) -> tuple[dict[int, dict], tuple]:
    """A run's held-out lines by steps, and their protocol: ``(seeds, episodes)``.

    Raises:
        FileNotFoundError: the run has no ``evaluations.jsonl`` (or no line with steps in it).
    """
    lines = read_evaluations(run)
    if not lines:
        raise FileNotFoundError(
            f"{run}: no held-out scores (training/evaluate_snapshots.py CONFIG --out {run} "
            "writes evaluations.jsonl)"
        )
    first = lines[0]
    return {int(line["steps"]): line for line in lines}, (tuple(first["seeds"]), first["episodes"])


def table(
    names: Sequence[str],
    first: Sequence[dict],
    second: Sequence[dict],
    alternative: str,
) -> list[str]:
    """The markdown rows comparing the two settings' lines (one a draw) at one steps."""
    rows = [
        f"| held out | {names[0]} | mean (std) | {names[1]} | mean (std) | "
        f"{names[1]} minus {names[0]} | p ({alternative}) |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, heading, percent in METRICS:
        if any(line.get(key) is None for line in (*first, *second)):
            continue  # scored before evaluate_snapshots kept this metric
        a, b = [line[key] for line in first], [line[key] for line in second]
        p, splits, exact = permutation_p(a, b, alternative)
        scale, unit, digits = (100.0, " %", 1) if percent else (1.0, "", 3)
        a_shown, b_shown = (_values(v, scale, digits, unit) for v in (a, b))
        diff = scale * (statistics.mean(b) - statistics.mean(a))
        counted = f"{splits:,} splits" if exact else f"{splits:,} random splits"
        rows.append(
            f"| {heading} | {a_shown} | {b_shown} | "
            f"{diff:+.{digits}f}{' points' if percent else ''} | {p:.3f} ({counted}) |"
        )
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Print the comparison at every common steps (or ``--steps``); the exit status says why not."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, metavar="RUN", help="the first setting's")
    parser.add_argument(
        "--against", nargs="+", type=Path, required=True, metavar="RUN", help="the second's"
    )
    parser.add_argument(
        "--names",
        nargs=2,
        default=("first", "second"),
        metavar=("FIRST", "SECOND"),
        help="the two settings' names in the table",
    )
    parser.add_argument(
        "--steps", type=int, nargs="+", metavar="N", help="compare at these steps only"
    )
    parser.add_argument(
        "--alternative",
        choices=ALTERNATIVES,
        default="two-sided",
        help="greater: the second setting scores higher (a direction stated before the draws)",
    )
    args = parser.parse_args(argv)
    if len(args.runs) < 2 or len(args.against) < 2:
        parser.error("each setting needs at least two runs (draws), for its spread")
    try:
        scored = {run: scores(run) for run in (*args.runs, *args.against)}
    except FileNotFoundError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    protocols = {protocol for _, protocol in scored.values()}
    if len(protocols) > 1:
        for run, (_, protocol) in scored.items():
            print(f"error: {run}: {_protocol(*protocol)}", file=sys.stderr)
        print("error: the runs were scored on different protocols", file=sys.stderr)
        return 2
    common = set.intersection(*(set(lines) for lines, _ in scored.values()))
    wanted = sorted(common) if args.steps is None else args.steps
    absent = {s: [str(r) for r, (lines, _) in scored.items() if s not in lines] for s in wanted}
    if not wanted or any(absent.values()):
        for steps, runs in absent.items():
            if runs:
                print(f"error: no scores at {steps} steps in {', '.join(runs)}", file=sys.stderr)
        print(
            f"error: the steps every run was scored at: {sorted(common) or 'none'}", file=sys.stderr
        )
        return 2
    print(
        f"{args.names[0]}: {len(args.runs)} runs, {args.names[1]}: {len(args.against)} runs; "
        f"held out on {_protocol(*protocols.pop())}"
    )
    for steps in wanted:
        print(f"\nat {steps:,} steps\n")
        first = [scored[run][0][steps] for run in args.runs]
        second = [scored[run][0][steps] for run in args.against]
        print("\n".join(table(args.names, first, second, args.alternative)))
    return 0


def _values(values: Sequence[float], scale: float, digits: int, unit: str) -> str:
    """A setting's two cells: every draw's value, then their mean (standard deviation)."""
    draws = ", ".join(f"{scale * v:.{digits}f}" for v in values)
    mean, std = scale * statistics.mean(values), scale * statistics.stdev(values)
    return f"{draws}{unit} | {mean:.{digits}f} ({std:.{digits}f}){unit}"


def _protocol(seeds: tuple, episodes: int) -> str:
    """``((502, 502), 200)`` -> ``200 episodes of seed 502``."""
    first, last = seeds
    return f"{episodes} episodes of " + (
        f"seed {first}" if first == last else f"seeds {first}-{last}"
    )


if __name__ == "__main__":
    sys.exit(main())
