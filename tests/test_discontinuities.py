"""Where curvature discontinuities fall (crowdbench.discontinuities, crowdbench curvature)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from crowdbench.cli import main
from crowdbench.discontinuities import CONTEXTS, ContextCounts, ContextParams, window_contexts
from crowdbench.leaderboard import RECORD_KEYS
from crowdbench.metrics import (
    EpisodeRecord,
    compute_metrics,
    curvature_changes,
    kept_points,
    merge_close_points,
)
from crowdbench.results import RESULTS_NAME, read_results
from crowdbench.runner import run_suite
from crowdbench.scenario import resolve_scenario

DT, V_MAX = 0.25, 1.0


def kinked(n: int, at: int, step: float = 0.25) -> np.ndarray:
    """``n`` steps along +x, turning 45 degrees left at point ``at``."""
    heading = np.where(np.arange(n) < at, 0.0, math.pi / 4)
    moves = step * np.column_stack([np.cos(heading), np.sin(heading)])
    return np.vstack([[0.0, 0.0], np.cumsum(moves, axis=0)])


def names(contexts: np.ndarray) -> list[str]:
    return [CONTEXTS[c] for c in contexts]


def test_a_kink_mid_path_is_clear_or_near_by_the_humans_around_it():
    pts = kinked(20, 10)
    far = np.full(20, 2.0)
    contexts, broken = window_contexts(pts, far, DT, V_MAX)
    dk = curvature_changes(pts)
    assert len(contexts) == len(dk) == 20 - 2  # 21 points, 18 windows
    assert np.array_equal(broken, dk >= math.log(2.0))
    # the turn at point 10 makes k_9 = 2 sin(45deg) / |P_9 P_11| large: windows 8 and 9 break
    assert list(np.flatnonzero(broken)) == [8, 9]
    assert names(contexts) == ["start"] * 4 + ["clear"] * 10 + ["arrival"] * 4
    close = far.copy()
    close[9] = 0.3  # a human 0.3 m away during step 9 (P_9 -> P_10)
    contexts, _ = window_contexts(pts, close, DT, V_MAX)
    # the windows holding step 9 (a window i spans steps i .. i + 2): 7, 8 and 9
    assert [i for i, c in enumerate(names(contexts)) if c == "near"] == [7, 8, 9]
    contexts, _ = window_contexts(pts, close, DT, V_MAX, ContextParams(near=0.2))
    assert "near" not in names(contexts)


def test_ends_and_slow_steps_take_precedence_in_order():
    pts = kinked(12, 3)
    far = np.full(12, 1.0)
    contexts, broken = window_contexts(pts, far, DT, V_MAX)
    assert names(contexts)[:4] == ["start"] * 4 and broken[1] and broken[2]
    assert names(contexts)[-4:] == ["arrival"] * 4
    contexts, _ = window_contexts(pts, far, DT, V_MAX, ContextParams(ends=0))
    assert set(names(contexts)) == {"clear"}
    slowed = np.vstack([pts[:6], pts[5] + 0.5 * (pts[6:] - pts[5])])  # half speed after P_5
    assert np.allclose(np.diff(slowed[5:], axis=0), 0.5 * np.diff(pts[5:], axis=0))
    contexts, _ = window_contexts(slowed, far, DT, V_MAX, ContextParams(ends=0, slow=0.6))
    assert names(contexts) == ["clear"] * 3 + ["slow"] * (len(contexts) - 3)
    contexts, _ = window_contexts(slowed, far, DT, V_MAX, ContextParams(ends=0, slow=0.4))
    assert set(names(contexts)) == {"clear"}


def test_merged_stops_map_windows_back_to_the_steps_they_span():
    pts = kinked(10, 5)
    stopped = np.vstack([pts[:5], np.repeat(pts[5:6], 3, axis=0), pts[6:]])  # 2 steps standing
    assert np.array_equal(merge_close_points(stopped), stopped[kept_points(stopped)])
    assert np.array_equal(merge_close_points(stopped), pts)
    dist = np.full(len(stopped) - 1, 2.0)
    contexts, broken = window_contexts(stopped, dist, DT, V_MAX, ContextParams(ends=0))
    assert np.array_equal(broken, curvature_changes(pts) >= math.log(2.0))
    # kept points 0-5 and 8-12: windows 3, 4 and 5 span the standing steps 5 and 6
    assert names(contexts) == ["slow" if 3 <= i <= 5 else "clear" for i in range(len(contexts))]
    with pytest.raises(ValueError, match="expected"):
        window_contexts(stopped, dist[:-1], DT, V_MAX)
    empty, none = window_contexts(pts[:3], np.full(2, 1.0), DT, V_MAX)
    assert empty.size == 0 and none.size == 0


def test_counts_give_back_m_cdr_and_their_table_sums_to_one():
    counts = ContextCounts()
    tracks = [kinked(20, 10), kinked(12, 3), kinked(2, 1)]
    records = []
    for pts in tracks:
        dist = np.full(len(pts) - 1, 2.0)
        counts.add(*window_contexts(pts, dist, DT, V_MAX))
        records.append(EpisodeRecord(pts, dist, "success", DT * (len(pts) - 1), 1.0))
    assert counts.episodes == 3
    assert counts.m_cdr == pytest.approx(compute_metrics(records)["M_cdr"], abs=1e-15)
    table = counts.table()
    assert [row[0] for row in table] == list(CONTEXTS)
    assert sum(row[1] for row in table) == pytest.approx(1.0)
    assert sum(row[3] for row in table) == pytest.approx(1.0)
    assert math.isnan(dict((r[0], r[2]) for r in table)["slow"])  # no slow window at all
    assert math.isnan(ContextCounts().m_cdr)


@pytest.fixture(scope="module")
def played(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("curvature")
    run_suite(
        resolve_scenario("low_density"), ["orca", "linear"], out, seeds=1, episodes=4,
        workers=1, progress=False,
    )  # fmt: skip
    return out


def test_the_command_gives_each_planner_its_m_cdr_and_table(played, capsys):
    assert main(["curvature", str(played)]) == 0
    out = capsys.readouterr().out.splitlines()
    rows = read_results(played / RESULTS_NAME)
    for planner in ("linear", "orca"):
        mine = [EpisodeRecord.from_dict({k: r[k] for k in RECORD_KEYS}) for r in rows
                if r["planner"] == planner]  # fmt: skip
        m_cdr = compute_metrics(mine)["M_cdr"]
        header = [line for line in out if line.startswith(f"low_density {planner}:")]
        assert len(header) == 1 and f"4 episodes, M_cdr {m_cdr:.1%}," in header[0]
    assert sum(line.split()[0] in CONTEXTS for line in out) == 2 * len(CONTEXTS)
    assert main(["curvature", str(played), "--planner", "sfm"]) == 2
    assert "--planner sfm: not in the results" in capsys.readouterr().err
    assert main(["curvature", str(played), "--slow", "2"]) == 2
    assert "slow" in capsys.readouterr().err
