"""training/compare.py: the replacement rule as a command, on per-seed evaluation lines."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import load_script


def _module():
    return load_script("training/compare.py")


def _write(
    run: Path,
    state: str,
    fs: dict[int, float],
    episodes: int = 500,
    mcdr: dict[int, float] | None = None,
) -> None:
    run.mkdir(parents=True, exist_ok=True)
    with open(run / "evaluations.jsonl", "a") as out:
        for seed, f in fs.items():
            row = {"state": state, "seed": seed, "episodes": episodes, "F": f, "collision": 0.07}
            if mcdr is not None:
                row["M_cdr"] = mcdr[seed]
            out.write(json.dumps(row) + "\n")


def test_paired_difference_and_its_standard_error():
    cmp = _module()
    mean, sd, se = cmp.paired([0.7, 0.8, 0.9], [0.6, 0.8, 0.7])
    assert mean == pytest.approx(0.1)  # differences 0.1, 0.0, 0.2
    assert sd == pytest.approx(0.1)
    assert se == pytest.approx(0.1 / 3**0.5)
    with pytest.raises(ValueError, match="two seeds"):
        cmp.paired([0.7], [0.6])


def test_the_rule_wants_two_standard_errors_of_lead():
    cmp = _module()
    assert cmp.replaces(0.016, 0.008)
    assert not cmp.replaces(0.015, 0.008)
    assert not cmp.replaces(-0.02, 0.0)  # a loss never replaces, even at no spread
    assert cmp.replaces(0.01, 0.008, margin=1.0)


def test_a_lead_beyond_the_margin_replaces(tmp_path, capsys):
    cmp = _module()
    run = tmp_path / "run"
    seeds = range(504, 524)
    _write(run, "shipped.pt", {s: 0.70 + 0.01 * (s % 3) for s in seeds})
    _write(run, "step_480.pt", {s: 0.73 + 0.01 * (s % 3) + 0.002 * (s % 2) for s in seeds})
    code = cmp.main([str(run), "--challenger", "step_480.pt", "--shipped", "shipped.pt"])
    out = capsys.readouterr().out
    assert code == 0
    assert "replaces the shipped policy" in out
    assert "does not" not in out
    assert "paired difference +0.031" in out


def test_a_lead_within_the_noise_does_not(tmp_path, capsys):
    cmp = _module()
    run, other = tmp_path / "run", tmp_path / "other"
    seeds = list(range(504, 524))
    _write(other, "shipped.pt", {s: 0.70 for s in seeds})
    # +0.05 on odd seeds, -0.04 on even ones: +0.005 on average, SE 0.010
    _write(run, "step_480.pt", {s: 0.70 + (0.05 if s % 2 else -0.04) for s in seeds})
    code = cmp.main(
        [
            str(run),
            "--challenger",
            "step_480.pt",
            "--shipped",
            "shipped.pt",
            "--shipped-from",
            str(other),
        ]
    )
    assert code == 1
    assert "does not replace" in capsys.readouterr().out


def test_missing_seeds_are_named_with_the_command_that_scores_them(tmp_path, capsys):
    cmp = _module()
    run = tmp_path / "run"
    _write(run, "shipped.pt", {s: 0.7 for s in range(504, 524)})
    _write(run, "step_480.pt", {s: 0.7 for s in [*range(504, 510), 512, *range(515, 524)]})
    _write(run, "step_480.pt", {s: 0.7 for s in range(510, 512)}, episodes=100)  # not 500
    code = cmp.main([str(run), "--challenger", "step_480.pt", "--shipped", "shipped.pt"])
    err = capsys.readouterr().err
    assert code == 2
    assert "step_480.pt has no 500-episode line for seeds 510-511, 513-514" in err
    assert "--seed 504 --seeds 20 --episodes 500 --state step_480.pt" in err


def test_no_evaluations_file_is_a_clear_error(tmp_path, capsys):
    cmp = _module()
    code = cmp.main([str(tmp_path), "--challenger", "a.pt", "--shipped", "b.pt"])
    assert code == 2
    assert "evaluations.jsonl: no such file" in capsys.readouterr().err


def test_the_smoothness_tie_break_wants_f_level_within_the_noise_and_less_curvature():
    cmp = _module()
    assert cmp.smoother(0.0, 0.008, -0.006, 0.0014)  # level on F, 4 standard errors smoother
    assert cmp.smoother(0.002, 0.008, -0.003, 0.0015)  # exactly two standard errors smoother
    assert cmp.smoother(-0.004, 0.009, -0.04, 0.001)  # behind by under half a standard error
    assert not cmp.smoother(-0.018, 0.009, -0.04, 0.001)  # behind by two: F has told them apart
    assert not cmp.smoother(-0.025, 0.009, -0.04, 0.001)  # further behind
    assert not cmp.smoother(0.01, 0.008, -0.002, 0.0015)  # F kept, smoother within the noise
    assert not cmp.smoother(0.01, 0.008, 0.004, 0.0)  # rougher never passes


def _tie(run: Path, challenger_mcdr: float) -> None:
    seeds = range(504, 524)
    # F: +0.05 on odd seeds, -0.04 on even ones, +0.005 on average (SE 0.010): no lead
    _write(run, "shipped.pt", {s: 0.70 for s in seeds}, mcdr={s: 0.21 for s in seeds})
    _write(
        run,
        "step_480.pt",
        {s: 0.70 + (0.05 if s % 2 else -0.04) for s in seeds},
        mcdr={s: challenger_mcdr + 0.001 * (s % 3) for s in seeds},
    )


def test_a_smoother_challenger_level_on_f_replaces_only_under_the_tie_break(tmp_path, capsys):
    cmp = _module()
    run = tmp_path / "run"
    _tie(run, 0.200)
    args = [str(run), "--challenger", "step_480.pt", "--shipped", "shipped.pt"]
    assert cmp.main(args) == 1  # the F rule alone: no lead
    assert "M_cdr" not in capsys.readouterr().out
    assert cmp.main([*args, "--smoothness"]) == 0
    out = capsys.readouterr().out
    assert "replaces the shipped policy (the _Traj tie-break" in out
    assert "mean M_cdr: shipped 0.2100, challenger 0.2010; paired difference -0.0090" in out


def test_the_tie_break_refuses_a_challenger_as_rough_as_the_shipped_one(tmp_path, capsys):
    cmp = _module()
    run = tmp_path / "run"
    _tie(run, 0.209)  # 0.210 on average: level on M_cdr too
    code = cmp.main(
        [str(run), "--challenger", "step_480.pt", "--shipped", "shipped.pt", "--smoothness"]
    )
    assert code == 1
    assert "does not replace the shipped policy (the _Traj tie-break" in capsys.readouterr().out


def test_the_tie_break_needs_m_cdr_in_every_line(tmp_path, capsys):
    cmp = _module()
    run = tmp_path / "run"
    _write(
        run, "shipped.pt", {s: 0.7 for s in range(504, 524)}, mcdr={s: 0.2 for s in range(504, 524)}
    )
    _write(run, "step_480.pt", {s: 0.7 for s in range(504, 524)})  # no M_cdr
    code = cmp.main(
        [str(run), "--challenger", "step_480.pt", "--shipped", "shipped.pt", "--smoothness"]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert "--smoothness needs M_cdr in every line; seeds 504-523 lack it" in err


def test_the_tie_break_takes_a_challenger_behind_within_the_noise_not_one_beyond_it(
    tmp_path, capsys
):
    cmp = _module()
    seeds = range(504, 524)
    args = ["--challenger", "step_480.pt", "--shipped", "shipped.pt", "--smoothness"]
    for name, step, expected in (("within", -0.005, 0), ("beyond", -0.03, 1)):
        run = tmp_path / name
        _write(run, "shipped.pt", {s: 0.70 for s in seeds}, mcdr={s: 0.21 for s in seeds})
        # F: the shift plus +-0.04 by seed (standard error about 0.009), 0.04 less M_cdr
        _write(
            run,
            "step_480.pt",
            {s: 0.70 + step + (0.04 if s % 2 else -0.04) for s in seeds},
            mcdr={s: 0.17 + 0.001 * (s % 3) for s in seeds},
        )
        assert cmp.main([str(run), *args]) == expected
        out = capsys.readouterr().out
        assert f"paired difference {step:+.3f}" in out


def _checkpoint(folder: Path, name: str, blob: bytes, steps: int) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_bytes(blob)
    (folder / name).with_suffix(".json").write_text(json.dumps({"steps": steps}))
    return folder / name


def test_lines_of_a_policy_the_shipped_name_no_longer_holds_are_refused(tmp_path, capsys):
    cmp = _module()
    seeds = range(504, 524)
    ckpts, run = tmp_path / "checkpoints", tmp_path / "run"
    path = _checkpoint(ckpts, "shipped.pt", b"the policy shipped now", steps=500160)
    # scored under the same name when the file held the policy before (2,500,320 steps)
    run.mkdir()
    with open(run / "evaluations.jsonl", "a") as out:
        for s in seeds:
            row = {"state": "shipped.pt", "seed": s, "episodes": 500, "F": 0.69, "collision": 0.07}
            out.write(json.dumps({**row, "steps": 2500320}) + "\n")
    _write(run, "step_480.pt", {s: 0.70 for s in seeds})
    args = [str(run), "--challenger", "step_480.pt", "--shipped", "shipped.pt"]
    assert cmp.main([*args, "--checkpoints", str(ckpts)]) == 2
    err = capsys.readouterr().err
    assert "are of another policy than" in err and "2500320 steps" in err
    assert "shipped.pt has no 500-episode line for seeds 504-523" in err
    # taken as they are, the old policy's lines: the challenger leads them
    assert cmp.main([*args, "--checkpoints", str(ckpts), "--any-version"]) == 0
    capsys.readouterr()
    # the file's own lines, by its digest, count
    with open(run / "evaluations.jsonl", "a") as out:
        for s in seeds:
            row = {"state": "shipped.pt", "seed": s, "episodes": 500, "F": 0.72, "collision": 0.06}
            row.update(steps=500160, sha256=cmp.policy_digest(path))
            out.write(json.dumps(row) + "\n")
    assert cmp.main([*args, "--checkpoints", str(ckpts)]) == 1
    assert "mean F: shipped 0.720" in capsys.readouterr().out


def test_a_line_older_than_the_digest_counts_by_its_steps():
    cmp = _module()
    version = {"sha256": "0123456789abcdef", "steps": 500160}
    assert cmp.of_version({"steps": 500160}, version)
    assert not cmp.of_version({"steps": 2500320}, version)
    assert not cmp.of_version({"steps": 500160, "sha256": "fedcba9876543210"}, version)
    assert not cmp.of_version({"steps": None}, {"sha256": "0123456789abcdef", "steps": None})
