"""Leaderboards: results files in, one ranked table per suite out (markdown, CSV, HTML).

A row is a (planner, training scenario) pair. Its metrics (docs/definitions.md §3) and scores
(section 4) are computed per seed, then reported as the mean over seeds with the standard
deviation; rows are ranked by mean composite ``F`` (the rank the CSV and the HTML page show),
except that a row with planner errors ranks below every row without (its ``F`` scores
episodes the planner did not finish: a planner that fails every episode collides with
nobody), and the best value of every column is marked (:data:`MIN_SHARE` says among which
rows, for a metric measured on a part of the episodes). The layout follows the published table: rows
grouped by training scenario (none for the model-based planners, then low density, then high
density), ranked by ``F`` within a group; method, what it was trained on (suite, model config,
steps), composite, the five scores, then the metrics with units.
"""

from __future__ import annotations

import csv
import dataclasses
import html
import io
import json
import math
from collections import defaultdict
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from crowdbench.metrics import EpisodeRecord, compute_metrics
from crowdbench.outputs import out_folder
from crowdbench.provenance import short_commit
from crowdbench.results import ResultRecord, ResultsError
from crowdbench.scoring import Summary, aggregate, score

RECORD_KEYS = ("positions", "distances", "outcome", "time", "optimal_time")
# the order of the training groups: untrained planners, then by crowd density; others after
TRAINING_ORDER = (None, "low_density", "high_density")


# a metric measured on a part of a row's episodes (M_at on its successes, M_md on its episodes
# without collision) is marked best only among the rows where that part is at least this share
# of their episodes: elsewhere it describes the few episodes that went well, not the row (the
# straight line's time over its 10 % of successes was the best "Time" at high density)
MIN_SHARE = 0.5


@dataclasses.dataclass(frozen=True)
class Column:
    """A leaderboard column: the key it shows, its header, scale, digits and direction.

    ``measured_on`` names, for a metric averaged over a part of the episodes, the share of
    episodes it is measured on (a key of :data:`SHARES`); None for a metric of all episodes.
    """

    key: str
    header: str
    scale: float = 1.0
    digits: int = 3
    higher_is_better: bool | None = True
    measured_on: str | None = None


COLUMNS = (
    Column("F", "F"),
    Column("F_saf", "F_saf"),
    Column("F_suc", "F_suc"),
    Column("F_comf", "F_comf"),
    Column("F_traj", "F_traj"),
    Column("F_effic", "F_effic"),
    Column("M_sr", "Success %", 100, 1, True),
    Column("M_cr", "Collision %", 100, 1, False),
    Column("M_tr", "Timeout %", 100, 1, False),
    Column("M_dr", "Discomfort %", 100, 2, False),
    Column("M_md", "Min dist (m)", 1, 3, True, measured_on="no collision"),
    Column("M_cdr", "Curv. discont. %", 100, 2, False),
    Column("M_at", "Time (s)", 1, 2, False, measured_on="success"),
    Column("M_per", "Planner error %", 100, 1, False),
)
BEST_AMONG = (
    f"on a board of two rows or more; Time among the rows that succeed in at least {MIN_SHARE:.0%}"
    f" of their episodes, Min dist among those that end without collision in at least"
    f" {MIN_SHARE:.0%} of theirs"
)
# the share of a row's episodes that a part-measured column's metric is averaged over
SHARES: dict[str, Callable[[Row], float]] = {
    "success": lambda row: row.mean("M_sr"),
    "no collision": lambda row: 1.0 - row.mean("M_cr"),
}


@dataclasses.dataclass
class Row:
    """One leaderboard row: a planner (and the suite it was trained on) on one suite."""

    planner: str
    training: str | None
    n_seeds: int
    n_episodes: int
    stats: dict[str, Summary]
    errors: int
    training_run: dict[str, Any] | None = None
    rank: int = 0  # by mean F over the whole board, 1 first (docs/definitions.md §4)

    @property
    def name(self) -> str:
        """Display name: the planner, marked where some of its episodes are planner errors."""
        if self.errors:
            return f"{self.planner} ({self.errors} planner errors)"
        return self.planner

    @property
    def trained_on(self) -> str:
        """``-``, or the training suite with the model config and steps that made the policy."""
        if self.training is None:
            return "-"
        run = self.training_run or {}
        if not run:
            return self.training
        text = f"{self.training} ({run.get('model', '?')}, {run.get('steps', 0) / 1e6:.2f}M steps"
        if run.get("init_steps"):
            text += f" + {run['init_steps'] / 1e6:.2f}M warm start"
            if run.get("init_scenario"):  # a curriculum: the warm start trained on another suite
                text += f" on {run['init_scenario']}"
        if run.get("earlier_crowd"):
            # the suite's definition changed since the policy was trained (another hash)
            text += "; trained on the earlier crowd"
        return text + ")"

    def group_key(self) -> tuple[int, str]:
        """Where this row's training group comes in the published layout."""
        if self.training in TRAINING_ORDER:
            return TRAINING_ORDER.index(self.training), ""
        return len(TRAINING_ORDER), str(self.training)

    def mean(self, key: str) -> float:
        """Mean over seeds of ``key``."""
        s = self.stats.get(key)
        return s.mean if s is not None else math.nan


@dataclasses.dataclass
class Board:
    """The leaderboard of one suite."""

    suite: str
    scenario_hash: str
    description: str
    tau_S: float
    rows: list[Row]
    code: list[str]


def build_boards(
    records: Iterable[ResultRecord], manifest: dict[str, Any], *, allow_mixed: bool = False
) -> list[Board]:
    """Group records by suite and row, compute per-seed metrics and scores, rank the rows."""
    by_suite: dict[str, list[ResultRecord]] = defaultdict(list)
    for r in records:
        by_suite[r["suite"]].append(r)
    boards = []
    for suite, recs in sorted(by_suite.items()):
        hashes = sorted({r["scenario_hash"] for r in recs})
        commits = sorted({r.get("code", {}).get("commit", "unknown") for r in recs})
        if len(hashes) > 1 and not allow_mixed:
            raise ResultsError(
                f"suite {suite}: results mix {len(hashes)} scenario definitions "
                f"({', '.join(hashes)}); regenerate them, or pass --allow-mixed"
            )
        if len(commits) > 1 and not allow_mixed:
            raise ResultsError(
                f"suite {suite}: results mix code versions ({', '.join(commits)}); "
                "rerun them with one version, or pass --allow-mixed"
            )
        defn = manifest.get(hashes[-1], {}).get("definition")
        if defn is None:
            raise ResultsError(
                f"suite {suite}: scenario {hashes[-1]} is not in any scenarios.json beside the "
                "results: its scorer parameters are unknown"
            )
        try:
            tau_s = float(defn["scoring"]["tau_S"])
        except (KeyError, TypeError, ValueError):
            raise ResultsError(
                f"suite {suite}: scenario {hashes[-1]} in scenarios.json has no scoring.tau_S"
            ) from None
        rows = _rows(recs, tau_s, suite)
        # complete rows first: planner errors rank a row below every row without them
        rows.sort(key=lambda row: (row.errors > 0, -_nan_low(row.mean("F")), row.planner))
        for rank, row in enumerate(rows, start=1):
            row.rank = rank
        rows.sort(key=lambda row: (row.group_key(), row.rank))
        boards.append(Board(suite, hashes[-1], defn.get("description", ""), tau_s, rows, commits))
    return boards


def uneven_rows(records: Iterable[ResultRecord]) -> list[str]:
    """A line per suite whose rows were not all played on the same episodes, else nothing.

    A board ranks its rows by scores over their own seeds and episodes: rows of one results
    folder fed runs of different ``--seeds``, ``--episodes`` or ``--first-seed`` met other
    scenes, and their ranking says less than it seems. The line gives each row's.
    """
    played: dict[str, dict[str, set[tuple[int, int]]]] = defaultdict(lambda: defaultdict(set))
    for r in records:
        played[r["suite"]][r["planner"]].add((int(r["seed"]), int(r["episode"])))
    lines = []
    for suite, rows in sorted(played.items()):
        if len({frozenset(eps) for eps in rows.values()}) < 2:
            continue
        each = "; ".join(f"{planner}: {_protocol(eps)}" for planner, eps in sorted(rows.items()))
        lines.append(
            f"{suite}: its rows were not played on the same episodes ({each}), so their "
            "ranking compares different scenes: give every planner the same --seeds, "
            "--episodes and --first-seed"
        )
    return lines


def _protocol(episodes: set[tuple[int, int]]) -> str:
    """``seeds 0-2, 5, 2-10 episodes each`` of a set of ``(seed, episode)``."""
    per_seed: dict[int, int] = defaultdict(int)
    for seed, _ in episodes:
        per_seed[seed] += 1
    counts = sorted(set(per_seed.values()))
    many = str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
    word = "seed" if len(per_seed) == 1 else "seeds"
    noun = "episode" if many == "1" else "episodes"
    return f"{word} {_ranges(sorted(per_seed))}, {many} {noun} each"


def _ranges(values: list[int]) -> str:
    """``0-2, 5`` of sorted integers."""
    spans: list[list[int]] = []
    for v in values:
        if spans and v == spans[-1][1] + 1:
            spans[-1][1] = v
        else:
            spans.append([v, v])
    return ", ".join(str(a) if a == b else f"{a}-{b}" for a, b in spans)


def _nan_low(x: float) -> float:
    return -math.inf if math.isnan(x) else x


def _rows(recs: list[ResultRecord], tau_s: float, suite: str) -> list[Row]:
    groups: dict[tuple[str, str | None], dict[int, dict[tuple[int, int], ResultRecord]]]
    groups = defaultdict(lambda: defaultdict(dict))
    for r in recs:
        key = (r["planner"], r.get("training"))
        # one record per (episode, robot): a repeated line (a resumed run) is counted once
        groups[key][int(r["seed"])][(int(r["episode"]), int(r.get("robot", 0)))] = r
    rows = []
    for (planner, training), seeds in sorted(groups.items(), key=lambda kv: str(kv[0])):
        per_seed = []
        n_eps = 0
        errors = 0
        runs = {
            json.dumps(e.get("training_run"), sort_keys=True)
            for eps in seeds.values()
            for e in eps.values()
        }
        if len(runs) > 1:
            raise ResultsError(
                f"suite {suite}: {planner}: results mix {len(runs)} checkpoints "
                f"({', '.join(sorted(runs))}); rerun them with one"
            )
        for _seed, eps in sorted(seeds.items()):
            try:
                episodes = [_scored(e, f"{suite}/{planner}") for e in eps.values()]
            except KeyError as exc:
                raise ResultsError(f"suite {suite}: {planner}: record lacks {exc}") from None
            n_eps += len(episodes)
            errors += sum(e.outcome == "planner_error" for e in episodes)
            m = compute_metrics(episodes)
            per_seed.append({**m, **score(m, tau_S=tau_s, T_star=m["T_star"])})
        run = json.loads(runs.pop())
        rows.append(
            Row(planner, training, len(seeds), n_eps, aggregate(per_seed), errors, run or None)
        )
    return rows


def _scored(record: Mapping[str, Any], source: str) -> EpisodeRecord:
    """The scorer's view of a record: the fields :data:`RECORD_KEYS` (KeyError if one lacks)."""
    return EpisodeRecord.from_dict({k: record[k] for k in RECORD_KEYS}, source)


def _describes(col: Column, row: Row) -> bool:
    """Whether ``col``'s value describes ``row``: it is measured on enough of its episodes."""
    return col.measured_on is None or SHARES[col.measured_on](row) >= MIN_SHARE


def _best(board: Board, col: Column) -> float | None:
    """The best mean of ``col`` on ``board``, among the rows it describes (:data:`MIN_SHARE`)."""
    values = [
        r.mean(col.key)
        for r in board.rows
        if not math.isnan(r.mean(col.key)) and _describes(col, r)
    ]
    if not values or col.higher_is_better is None or len(board.rows) < 2:
        return None
    return max(values) if col.higher_is_better else min(values)


def is_best(board: Board, col: Column, row: Row) -> bool:
    """Whether ``row`` holds the best value of ``col`` on ``board`` (marked in bold)."""
    best = _best(board, col)
    if best is None or not _describes(col, row):
        return False
    return math.isclose(row.mean(col.key), best, rel_tol=1e-12)


def _fmt(s: Summary | None, col: Column) -> str:
    if s is None or math.isnan(s.mean):
        return "-"
    text = f"{s.mean * col.scale:.{col.digits}f}"
    if not math.isnan(s.std):
        text += f" ± {s.std * col.scale:.{col.digits}f}"
    return text


def _columns(board: Board) -> list[Column]:
    show_errors = any(r.errors for r in board.rows)
    return [c for c in COLUMNS if c.key != "M_per" or show_errors]


def to_markdown(boards: Sequence[Board]) -> str:
    """All boards as markdown tables (mean ± std over seeds; best in bold)."""
    out = io.StringIO()
    for b in boards:
        cols = _columns(b)
        seeds = sorted({r.n_seeds for r in b.rows})
        eps = sorted({r.n_episodes for r in b.rows})
        out.write(f"## {_md(b.suite)}\n\n")
        if b.description:
            out.write(f"{_md(b.description)}\n\n")
        out.write(
            f"Mean ± standard deviation over seeds; seeds per row: {', '.join(map(str, seeds))}; "
            f"episodes per row: {', '.join(map(str, eps))}; tau_S = {b.tau_S}; scenario "
            f"`{b.scenario_hash}`; code {', '.join(short_commit(c) for c in b.code)}. "
            f"Best value of a column in **bold** ({BEST_AMONG}).\n\n"
        )
        out.write("| Method | Trained on | " + " | ".join(c.header for c in cols) + " |\n")
        out.write("|---|---|" + "---:|" * len(cols) + "\n")
        for r in b.rows:
            cells = []
            for c in cols:
                text = _fmt(r.stats.get(c.key), c)
                if is_best(b, c, r):
                    text = f"**{text}**"
                cells.append(text)
            out.write(f"| {_md(r.name)} | {_md(r.trained_on)} | " + " | ".join(cells) + " |\n")
        out.write("\n")
    return out.getvalue()


def to_csv(boards: Sequence[Board]) -> str:
    """All boards as one CSV: a line per row, mean / std / ci95 columns of every key."""
    out = io.StringIO()
    keys = [c.key for c in COLUMNS]
    writer = csv.writer(out)
    head = ["suite", "rank", "planner", "training", "training_model", "training_steps"]
    head += ["training_init_steps", "n_seeds", "n_episodes", "planner_errors"]
    for k in keys:
        head += [f"{k}_mean", f"{k}_std", f"{k}_ci95"]
    writer.writerow(head)
    for b in boards:
        for r in b.rows:
            run = r.training_run or {}
            line: list[Any] = [_cell(b.suite), r.rank, _cell(r.planner), _cell(r.training or "")]
            line += [_cell(run.get("model", "")), run.get("steps", ""), run.get("init_steps", "")]
            line += [r.n_seeds, r.n_episodes, r.errors]
            for k in keys:
                s = r.stats.get(k, Summary(math.nan, math.nan, math.nan))
                line += [_num(s.mean), _num(s.std), _num(s.ci95)]
            writer.writerow(line)
    return out.getvalue()


def _md(text: str) -> str:
    """Text as plain text in markdown: HTML escaped, no table breaks, on one line."""
    return " ".join(html.escape(str(text), quote=False).replace("|", "\\|").split())


def _cell(text: Any) -> Any:
    """A CSV text cell that a spreadsheet will not read as a formula (OWASP's rule)."""
    if isinstance(text, str) and text[:1] in ("=", "+", "-", "@", "\t", "\r"):
        return "'" + text
    return text


def _num(x: float) -> str:
    return "" if math.isnan(x) else f"{x:.6g}"


def to_html(boards: Sequence[Board], title: str = "crowdbench leaderboard", extra: str = "") -> str:
    """A self-contained page: one sortable table per suite (click a header to sort)."""
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p>Best value of a column highlighted ({html.escape(BEST_AMONG)}).</p>",
    ]
    for i, b in enumerate(boards):
        cols = _columns(b)
        parts.append(f"<h2>{html.escape(b.suite)}</h2><p>{html.escape(b.description)}</p>")
        parts.append(f"<table class='board' id='board-{i}'><thead><tr><th>#</th><th>Method</th>")
        parts.append("<th>Trained on</th>")
        parts += [f"<th>{html.escape(c.header)}</th>" for c in cols]
        parts.append("</tr></thead><tbody>")
        for r in b.rows:
            parts.append(
                f"<tr><td data-v='{r.rank}'>{r.rank}</td><td>{html.escape(r.name)}</td>"
                f"<td>{html.escape(r.trained_on)}</td>"
            )
            for c in cols:
                s = r.stats.get(c.key)
                v = "" if s is None or math.isnan(s.mean) else f"{s.mean * c.scale:.8g}"
                cls = " class='best'" if is_best(b, c, r) else ""
                parts.append(f"<td data-v='{v}'{cls}>{html.escape(_fmt(s, c))}</td>")
            parts.append("</tr>")
        parts.append("</tbody></table>")
    parts.append(extra)
    parts.append(f"<script>{_JS}</script></body></html>")
    return "".join(parts)


_CSS = """
body{font-family:system-ui,sans-serif;margin:2em;color:#222}
table.board{border-collapse:collapse;margin-bottom:2em;font-size:14px}
th,td{border:1px solid #ccc;padding:4px 8px;text-align:right}
th{background:#f0f0f0;cursor:pointer;user-select:none}
td:nth-child(2),td:nth-child(3){text-align:left}
td.best{font-weight:bold;background:#e8f5e9}
th.asc::after{content:" \\25B2"} th.desc::after{content:" \\25BC"}
"""

_JS = """
document.querySelectorAll('table.board').forEach(function(t){
  t.querySelectorAll('th').forEach(function(th, col){
    th.addEventListener('click', function(){
      var asc = !th.classList.contains('asc');
      t.querySelectorAll('th').forEach(function(h){h.classList.remove('asc','desc')});
      th.classList.add(asc ? 'asc' : 'desc');
      var body = t.tBodies[0], rows = Array.from(body.rows);
      rows.sort(function(a, b){
        var x = a.cells[col], y = b.cells[col];
        var vx = x.dataset.v, vy = y.dataset.v;
        var nx = parseFloat(vx), ny = parseFloat(vy);
        var r;
        if (vx !== undefined && vy !== undefined) {
          if (isNaN(nx)) return 1; if (isNaN(ny)) return -1; r = nx - ny;
        } else { r = x.textContent.localeCompare(y.textContent); }
        return asc ? r : -r;
      });
      rows.forEach(function(r){ body.appendChild(r); });
    });
  });
});
"""


def dropped_suites(boards: Sequence[Board], out: str | Path) -> list[str]:
    """The suites on the board already in ``out`` (its ``leaderboard.json``) that ``boards`` lack.

    :func:`write` replaces that board whole, so a board made from part of the results (one
    suite played again on a fresh machine) would lose these. No board there, or one that does
    not parse: none.
    """
    try:
        old = json.loads((Path(out) / "leaderboard.json").read_text())
        suites = {str(b["suite"]) for b in old}
    except (OSError, ValueError, TypeError, KeyError):
        return []
    return sorted(suites - {b.suite for b in boards})


def write(boards: Sequence[Board], out: str | Path, extra_html: str = "") -> list[Path]:
    """Write ``leaderboard.md``, ``leaderboard.csv``, ``leaderboard.html`` and a JSON summary."""
    out = out_folder(out)
    files = {
        "leaderboard.md": "# crowdbench leaderboard\n\n" + to_markdown(boards),
        "leaderboard.csv": to_csv(boards),
        "leaderboard.html": to_html(boards, extra=extra_html),
        "leaderboard.json": json.dumps(
            _finite_or_null(
                [
                    {
                        "suite": b.suite,
                        "scenario_hash": b.scenario_hash,
                        "tau_S": b.tau_S,
                        "code": b.code,
                        "rows": [
                            {
                                "planner": r.planner,
                                "training": r.training,
                                "training_run": r.training_run,
                                "rank": r.rank,
                                "n_seeds": r.n_seeds,
                                "n_episodes": r.n_episodes,
                                "planner_errors": r.errors,
                                **{k: s._asdict() for k, s in r.stats.items()},
                            }
                            for r in b.rows
                        ],
                    }
                    for b in boards
                ]
            ),
            indent=1,
        ),
    }
    paths = []
    for name, text in files.items():
        p = out / name
        p.write_text(text)
        paths.append(p)
    return paths


def _finite_or_null(obj: Any) -> Any:
    """Replace NaN by ``None`` so that the JSON summary is valid JSON."""
    if isinstance(obj, float):
        return None if math.isnan(obj) else obj
    if isinstance(obj, dict):
        return {k: _finite_or_null(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_null(v) for v in obj]
    return obj
