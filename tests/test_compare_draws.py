"""training/compare_draws.py: two settings' draws, a permutation test of each held-out metric."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import load_script


def _module():
    return load_script("training/compare_draws.py")


def _run(folder: Path, scores: dict[int, tuple[float, float]], seed: int = 502) -> Path:
    """A run folder scored at ``steps -> (F, collision)`` on 200 episodes of ``seed``."""
    folder.mkdir(parents=True)
    with open(folder / "evaluations.jsonl", "w") as out:
        for steps, (f, collision) in scores.items():
            row = {
                "state": f"step_{steps}.pt",
                "steps": steps,
                "seed": seed,
                "seeds": [seed, seed],
                "episodes": 200,
                "success": 1.0 - collision,
                "collision": collision,
                "timeout": 0.0,
                "M_cdr": 0.2,
                "F": f,
            }
            out.write(json.dumps(row) + "\n")
    return folder


def test_the_exact_test_counts_every_split_by_hand():
    cmp = _module()
    # a = {1, 2}, b = {3, 4}: the six splits' mean(b) - mean(a) are 2, 1, 0, 0, -1, -2
    assert cmp.permutation_p([1, 2], [3, 4]) == (pytest.approx(2 / 6), 6, True)
    assert cmp.permutation_p([1, 2], [3, 4], "greater") == (pytest.approx(1 / 6), 6, True)
    assert cmp.permutation_p([1, 2], [3, 4], "less") == (1.0, 6, True)
    # a split as far from 0 as the observed counts: a = {1, 3}, b = {2, 4} differ by 1, and
    # the splits give 1, 2, 0, 0, -2, -1: four of six reach it
    assert cmp.permutation_p([1, 3], [2, 4])[0] == pytest.approx(4 / 6)
    # five draws each, every second-setting draw above every first: 2 splits of 252
    p, splits, exact = cmp.permutation_p([0.1, 0.2, 0.3, 0.4, 0.5], [0.6, 0.7, 0.8, 0.9, 1.0])
    assert (p, splits, exact) == (pytest.approx(2 / 252), 252, True)
    with pytest.raises(ValueError, match="alternative must be one of"):
        cmp.permutation_p([1, 2], [3, 4], "higher")
    with pytest.raises(ValueError, match="at least one value"):
        cmp.permutation_p([], [3, 4])


def test_many_draws_are_tested_on_random_splits_near_the_exact_p(monkeypatch):
    cmp = _module()
    a, b = [0.21, 0.19, 0.18, 0.2, 0.17, 0.22], [0.22, 0.23, 0.2, 0.21, 0.24, 0.19]
    exact, splits, is_exact = cmp.permutation_p(a, b)
    assert is_exact and splits == 924
    monkeypatch.setattr(cmp, "EXACT_LIMIT", 100)
    monkeypatch.setattr(cmp, "SAMPLES", 20_000)
    sampled, splits, is_exact = cmp.permutation_p(a, b)
    assert not is_exact and splits == 20_000
    assert sampled == pytest.approx(exact, abs=0.015)  # its standard error here: about 0.003
    assert cmp.permutation_p(a, b) == (sampled, splits, False)  # seeded: the same again


def test_the_table_of_two_settings_at_every_common_steps(tmp_path, capsys):
    cmp = _module()
    first = [
        _run(tmp_path / f"a{i}", {1000: (f, 0.5), 2000: (f + 0.05, 0.4)})
        for i, f in enumerate((0.18, 0.19, 0.20))
    ]
    second = [
        _run(tmp_path / f"b{i}", {1000: (f, 0.45), 2000: (f + 0.02, 0.4), 3000: (0.3, 0.3)})
        for i, f in enumerate((0.21, 0.22, 0.23))
    ]
    args = [*map(str, first), "--against", *map(str, second), "--names", "one", "two"]
    assert cmp.main(args) == 0
    out = capsys.readouterr().out
    assert "one: 3 runs, two: 3 runs; held out on 200 episodes of seed 502" in out
    assert "at 3,000 steps" not in out  # the first setting's runs were not scored there
    at_1000, at_2000 = out.split("at 2,000 steps")
    # every second draw above every first: 2 of the C(6, 3) = 20 splits reach it
    assert "| `F` | 0.180, 0.190, 0.200 | 0.190 (0.010) | 0.210, 0.220, 0.230 |" in at_1000
    assert "| +0.030 | 0.100 (20 splits) |" in at_1000
    assert "| collision | 50.0, 50.0, 50.0 % | 50.0 (0.0) % |" in at_1000
    assert "| -5.0 points | 0.100 (20 splits) |" in at_1000
    assert "| +0.000 | 1.000 (20 splits) |" in at_2000  # 0.23-0.25 in both
    assert cmp.main([*args, "--alternative", "greater", "--steps", "1000"]) == 0
    assert "| +0.030 | 0.050 (20 splits) |" in capsys.readouterr().out


def test_runs_that_cannot_be_compared_are_named(tmp_path, capsys):
    cmp = _module()
    a = [_run(tmp_path / f"a{i}", {1000: (0.2, 0.5)}) for i in range(2)]
    b = [_run(tmp_path / f"b{i}", {2000: (0.2, 0.5)}) for i in range(2)]
    assert cmp.main([*map(str, a), "--against", *map(str, b)]) == 2
    err = capsys.readouterr().err
    assert "the steps every run was scored at: none" in err
    assert cmp.main([*map(str, a), "--against", *map(str, a), "--steps", "2000"]) == 2
    assert f"no scores at 2000 steps in {a[0]}, {a[1]}" in capsys.readouterr().err
    other = _run(tmp_path / "other", {1000: (0.2, 0.5)}, seed=503)
    assert cmp.main([*map(str, a), "--against", str(a[0]), str(other)]) == 2
    err = capsys.readouterr().err
    assert f"{other}: 200 episodes of seed 503" in err
    assert "scored on different protocols" in err
    assert cmp.main([*map(str, a), "--against", str(a[0]), str(tmp_path / "none")]) == 2
    assert "no held-out scores (training/evaluate_snapshots.py" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cmp.main([str(a[0]), "--against", *map(str, a)])
    assert "each setting needs at least two runs" in capsys.readouterr().err
