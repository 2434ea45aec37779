"""Leaderboards from results: per-seed scores, ranking, refusal to mix definitions."""

from __future__ import annotations

import csv
import io
import json

import pytest

from crowdbench import leaderboard as lb
from crowdbench.results import ResultsError, write_manifest
from crowdbench.scenario import resolve_scenario

SPEC = resolve_scenario("low_density")


def _rec(planner, seed, k, outcome, commit="abc", digest=None):
    straight = [[0.0, -4.0 + 0.25 * i] for i in range(33)]
    return {
        "kind": "episode",
        "suite": SPEC.name,
        "scenario_hash": digest or SPEC.digest(),
        "planner": planner,
        "training": None,
        "seed": seed,
        "episode": k,
        "robot": 0,
        "outcome": outcome,
        "time": 8.0,
        "optimal_time": 8.0,
        "positions": straight,
        "distances": [1.0] * 32,
        "code": {"version": "0.1.0", "commit": commit},
    }


def _manifest(tmp_path):
    write_manifest(tmp_path, SPEC)
    return json.loads((tmp_path / "scenarios.json").read_text())


def test_rows_are_ranked_by_mean_composite_and_scored_per_seed(tmp_path):
    recs = []
    for seed in (0, 1):
        for k in range(10):
            recs.append(_rec("good", seed, k, "success"))
            # 'bad' collides in 1 of 10 episodes on seed 0 and 3 of 10 on seed 1
            recs.append(
                _rec("bad", seed, k, "collision" if k < (1 if seed == 0 else 3) else "success")
            )
    boards = lb.build_boards(recs, _manifest(tmp_path))
    rows = boards[0].rows
    assert [r.planner for r in rows] == ["good", "bad"]
    bad = rows[1]
    # F_saf per seed: 1 / (1 + (0.1/0.05)^4) = 1/17 and 1 / (1 + 6^4) = 1/1297
    assert bad.stats["F_saf"].mean == pytest.approx((1 / 17 + 1 / 1297) / 2)
    assert bad.stats["M_cr"].mean == pytest.approx(0.2)
    assert rows[0].stats["F_saf"].mean == 1.0 and rows[0].stats["F_effic"].mean == 1.0
    md = lb.to_markdown(boards)
    assert "| good | - | **" in md  # the best composite is bold
    table = list(csv.DictReader(io.StringIO(lb.to_csv(boards))))
    assert table[0]["planner"] == "good" and table[0]["rank"] == "1"


def test_mixed_code_versions_or_definitions_are_refused(tmp_path):
    manifest = _manifest(tmp_path)
    mixed = [_rec("a", 0, 0, "success", commit="one"), _rec("a", 0, 1, "success", commit="two")]
    with pytest.raises(ResultsError, match="mix code versions"):
        lb.build_boards(mixed, manifest)
    assert lb.build_boards(mixed, manifest, allow_mixed=True)
    other = [_rec("a", 0, 0, "success"), _rec("a", 0, 1, "success", digest="ffff")]
    with pytest.raises(ResultsError, match="mix 2 scenario definitions"):
        lb.build_boards(other, manifest)


def test_a_board_of_uncommitted_changes_says_so(tmp_path):
    """The board's code line keeps '+dirty': cut to 12 characters it read as a clean commit."""
    manifest = _manifest(tmp_path)
    dirty = "0123456789abcdef0123456789abcdef01234567+dirty"
    md = lb.to_markdown(lb.build_boards([_rec("a", 0, 0, "success", commit=dirty)], manifest))
    assert "code 0123456789ab+dirty." in md
    clean = lb.to_markdown(
        lb.build_boards([_rec("a", 0, 0, "success", commit=dirty[:40])], manifest)
    )
    assert "code 0123456789ab." in clean


def test_unknown_scenario_definition_is_an_error():
    with pytest.raises(ResultsError, match="not in any scenarios.json"):
        lb.build_boards([_rec("a", 0, 0, "success")], {})


def test_html_page_is_self_contained_and_sortable(tmp_path):
    boards = lb.build_boards(
        [_rec("a", 0, 0, "success"), _rec("b", 0, 0, "timeout")], _manifest(tmp_path)
    )
    page = lb.to_html(boards)
    assert "<script>" in page and "http" not in page.replace("http-equiv", "")
    assert "addEventListener('click'" in page


def test_rows_are_grouped_by_training_scenario_and_keep_their_rank(tmp_path):
    """Published layout: untrained planners, then low-, then high-density policies."""
    recs = []
    runs = {
        "low": {"model": "cpu", "steps": 10_000_000, "init_steps": 0},
        "high": {"model": "cpu", "steps": 10_000_000, "init_steps": 1_595_040},
        "low_after_high": {
            "model": "cpu",
            "steps": 1_000_000,
            "init_steps": 11_022_720,
            "init_scenario": "high_density",
        },
    }
    for k in range(10):
        recs.append(_rec("orca", 0, k, "collision" if k < 5 else "success"))
        for density, failures in (("low", 1), ("high", 0)):
            r = _rec(f"gru(density={density})", 0, k, "collision" if k < failures else "success")
            recs.append({**r, "training": f"{density}_density", "training_run": runs[density]})
        r = _rec("gru(density=low, curriculum)", 0, k, "collision" if k < 2 else "success")
        recs.append({**r, "training": "low_density", "training_run": runs["low_after_high"]})
    board = lb.build_boards(recs, _manifest(tmp_path))[0]
    assert [r.planner for r in board.rows] == [
        "orca",
        "gru(density=low)",
        "gru(density=low, curriculum)",
        "gru(density=high)",
    ]
    assert [r.rank for r in board.rows] == [4, 2, 3, 1]  # by F (docs/definitions.md §4)
    md = lb.to_markdown([board])
    assert "| gru(density=high) | high_density (cpu, 10.00M steps + 1.60M warm start) |" in md
    assert "| gru(density=low) | low_density (cpu, 10.00M steps) |" in md
    # a curriculum: the warm start's suite is named
    assert (
        "| gru(density=low, curriculum) | low_density (cpu, 1.00M steps + 11.02M warm start on "
        "high_density) |"
    ) in md
    table = list(csv.DictReader(io.StringIO(lb.to_csv([board]))))
    assert [(t["rank"], t["training_model"], t["training_steps"]) for t in table] == [
        ("4", "", ""),
        ("2", "cpu", "10000000"),
        ("3", "cpu", "1000000"),
        ("1", "cpu", "10000000"),
    ]


def test_a_policy_trained_on_an_earlier_suite_says_so(tmp_path):
    run = {"model": "cpu", "steps": 10_000_000, "init_steps": 0, "earlier_crowd": True}
    trained = {"training": "low_density", "training_run": run}
    recs = [{**_rec("gru(density=low)", 0, k, "success"), **trained} for k in range(3)]
    md = lb.to_markdown(lb.build_boards(recs, _manifest(tmp_path)))
    assert "low_density (cpu, 10.00M steps; trained on the earlier crowd) |" in md


def test_rows_mixing_checkpoints_are_refused(tmp_path):
    one = {"model": "cpu", "steps": 100, "init_steps": 0}
    recs = [
        {**_rec("gru", 0, 0, "success"), "training": "low_density", "training_run": one},
        {
            **_rec("gru", 0, 1, "success"),
            "training": "low_density",
            "training_run": {**one, "steps": 200},
        },
    ]
    with pytest.raises(ResultsError, match="mix 2 checkpoints"):
        lb.build_boards(recs, _manifest(tmp_path))


def test_rows_with_planner_errors_are_marked_and_rank_below_complete_rows(tmp_path):
    # a planner that fails every episode collides with nobody: F 0.4, above one that collides
    recs = [_rec("crashes", 0, k, "planner_error") for k in range(10)]
    recs += [_rec("collides", 0, k, "collision" if k < 5 else "success") for k in range(10)]
    recs += [_rec("once", 0, k, "planner_error" if k == 0 else "success") for k in range(10)]
    boards = lb.build_boards(recs, _manifest(tmp_path))
    rows = boards[0].rows
    by_name = {r.planner: r for r in rows}
    assert by_name["crashes"].mean("F") > by_name["collides"].mean("F")  # the trap
    assert [r.planner for r in rows] == ["collides", "once", "crashes"]
    assert [r.rank for r in rows] == [1, 2, 3]
    md = lb.to_markdown(boards)
    assert "| crashes (10 planner errors) |" in md and "| once (1 planner errors) |" in md
    assert "| collides |" in md
    table = list(csv.DictReader(io.StringIO(lb.to_csv(boards))))
    assert [(t["planner"], t["planner_errors"]) for t in table] == [
        ("collides", "0"),
        ("once", "1"),
        ("crashes", "10"),
    ]


def test_markup_and_formulas_in_names_stay_plain_text(tmp_path):
    suite = '=HYPERLINK("http://x")<script>alert(1)</script>|x'
    planner = "+cmd|' /C calc'!A0<img src=x onerror=alert(1)>"
    recs = [dict(_rec(planner, 0, k, "success"), suite=suite) for k in range(3)]
    boards = lb.build_boards(recs, _manifest(tmp_path))
    md = lb.to_markdown(boards)
    assert "<script>" not in md and "<img" not in md and "&lt;script&gt;" in md
    assert "\\|x" in md  # a | would end the table cell
    # quotes need no escaping in markdown text: a suite named "CrowdSim's" reads as written
    assert "' /C calc'" in md and "&#x27;" not in md
    rows = list(csv.reader(io.StringIO(lb.to_csv(boards))))
    assert rows[1][0] == "'" + suite and rows[1][2] == "'" + planner  # not formulas
    page = lb.to_html(boards)
    assert "<script>alert" not in page and "<img src=x" not in page


def test_tex_markup_in_names_is_drawn_as_text(tmp_path, capsys):
    from crowdbench.cli import main

    out = tmp_path / "results"
    out.mkdir()
    write_manifest(out, SPEC)
    name = "$\\undefinedmacro$"
    lines = [json.dumps(dict(_rec(name, 0, k, "success"), suite=name)) for k in range(3)]
    (out / "results.jsonl").write_text("\n".join(lines) + "\n")
    assert main(["leaderboard", str(out), "--out", str(tmp_path / "lb"), "--quiet"]) == 0
    written = sorted(p.name for p in (tmp_path / "lb").iterdir())
    assert written == ["leaderboard.csv", "leaderboard.html", "leaderboard.json", "leaderboard.md"]
    assert "data:image/png;base64," in (tmp_path / "lb" / "leaderboard.html").read_text()


def test_rows_played_on_different_episodes_are_named():
    from crowdbench.leaderboard import uneven_rows

    def recs(planner, seeds, episodes, suite="s"):
        return [
            {"suite": suite, "planner": planner, "seed": s, "episode": k}
            for s in seeds
            for k in range(episodes)
        ]

    even = recs("orca", [0, 1], 3) + recs("linear", [0, 1], 3) + recs("orca", [4], 1, "t")
    assert uneven_rows(even) == []
    uneven = even + recs("slow", [0, 1, 2], 2) + recs("slow", [5], 10)
    assert uneven_rows(uneven) == [
        "s: its rows were not played on the same episodes (linear: seeds 0-1, 3 episodes each; "
        "orca: seeds 0-1, 3 episodes each; slow: seeds 0-2, 5, 2-10 episodes each), so their "
        "ranking compares different scenes: give every planner the same --seeds, --episodes "
        "and --first-seed"
    ]


def test_the_command_warns_of_uneven_rows(tmp_path, capsys):
    from crowdbench.cli import main

    out = str(tmp_path / "r")
    base = ["run", "low_density", "--workers", "1", "--no-progress", "--out", out]
    assert main([*base, "--planner", "linear", "--seeds", "1", "--episodes", "2"]) == 0
    assert main([*base, "--planner", "orca", "--seeds", "1", "--episodes", "1"]) == 0
    assert main(["leaderboard", out, "--out", str(tmp_path / "lb"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "warning: low_density: its rows were not played on the same episodes" in err
    assert "linear: seed 0, 2 episodes each; orca: seed 0, 1 episode each" in err


def test_time_and_min_dist_are_best_only_where_they_describe_the_row(tmp_path):
    """A planner that collides in most episodes has the fastest time and the widest berth on
    the few that went well; its 'best' would be of two episodes, not of the row."""
    recs = []
    for seed in (0, 1):
        for k in range(10):
            reckless = _rec("reckless", seed, k, "collision" if k < 8 else "success")
            reckless["distances"] = [2.0] * 32
            careful = _rec("careful", seed, k, "success")
            careful.update(time=10.0, distances=[0.8] * 32)
            recs += [reckless, careful]
    (board,) = lb.build_boards(recs, _manifest(tmp_path))
    reckless, careful = sorted(board.rows, key=lambda r: r.planner != "reckless")
    assert reckless.mean("M_at") < careful.mean("M_at")  # as measured: 8 s against 10 s
    assert reckless.mean("M_md") > careful.mean("M_md")  # and 2 m against 0.8 m
    cols = {c.key: c for c in lb.COLUMNS}
    for key in ("M_at", "M_md", "M_sr", "M_cr", "F"):
        assert lb.is_best(board, cols[key], careful), key
        assert not lb.is_best(board, cols[key], reckless), key
    md = lb.to_markdown([board])
    line = next(s for s in md.splitlines() if s.startswith("| reckless |"))
    assert "| 2.000 ± 0.000 |" in line and "| 8.00 ± 0.00 |" in line  # not bold
    assert "**10.00 ± 0.00**" in md and "**0.800 ± 0.000**" in md
    rule = "Time among the rows that succeed in at least 50% of their episodes, Min dist among"
    assert rule in md and rule in lb.to_html([board])
    # where no row succeeds in half its episodes, no time is marked best
    alone = [r for r in recs if r["planner"] == "reckless"]
    alone += [{**r, "planner": "other"} for r in alone]
    (both_reckless,) = lb.build_boards(alone, _manifest(tmp_path))
    assert not any(lb.is_best(both_reckless, cols["M_at"], r) for r in both_reckless.rows)
    assert all(lb.is_best(both_reckless, cols["M_cr"], r) for r in both_reckless.rows)
