"""training/resume.py: a run's resume state kept small in git and put back whole."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest
from conftest import load_script


def _module():
    return load_script("training/resume.py")


def _run(tmp_path: Path, iterations: int) -> Path:
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "last.pt").write_bytes(b"state")
    (run / "config.yaml").write_text("name: probe_x\ntotal_steps: 100\n")
    rows = [json.dumps({"iteration": i, "env_steps": 480 * (i + 1)}) for i in range(iterations)]
    (run / "progress.jsonl").write_text("\n".join(rows) + "\n{torn")
    return run


def test_thin_keeps_every_kth_row_and_the_last():
    rs = _module()
    lines = [json.dumps({"iteration": i}) for i in range(10)]
    assert rs.thin(lines, 20) == lines  # short logs are kept whole
    kept = [json.loads(x)["iteration"] for x in rs.thin(lines, 4)]
    assert kept == [0, 4, 8, 9]  # every ceil(10 / 3) = 4th row, then the last: 4 rows
    assert len(rs.thin(lines + ["{torn"], 100)) == 10


def test_keep_then_restore_round_trip(tmp_path):
    rs = _module()
    run = _run(tmp_path, 5000)
    root = tmp_path / "resume"
    dest = rs.keep(run, rows=100, root=root)
    assert dest == root / "probe_x"
    assert (dest / "last.pt").read_bytes() == b"state"
    with gzip.open(dest / "progress.jsonl.gz", "rt") as f:
        rows = [json.loads(line) for line in f]
    assert len(rows) <= 100 and rows[-1]["iteration"] == 4999 and rows[0]["iteration"] == 0
    fresh = tmp_path / "fresh"
    rs.restore("probe_x", fresh, root=root)
    assert (fresh / "checkpoints" / "last.pt").read_bytes() == b"state"
    assert (fresh / "config.yaml").read_text().startswith("name: probe_x")
    assert len((fresh / "progress.jsonl").read_text().splitlines()) == len(rows)
    with pytest.raises(SystemExit, match="exists"):
        rs.restore("probe_x", fresh, root=root)  # never overwrite a state
    with pytest.raises(SystemExit, match="no kept state"):
        rs.restore("absent", tmp_path / "other", root=root)


def test_a_named_snapshot_keeps_its_weights_and_the_scores_travel(tmp_path):
    import torch

    rs = _module()
    run = _run(tmp_path, 10)
    weights = {"w": torch.arange(4.0)}
    state = {
        "iter": 7,
        "actor_state_dict": weights,
        "critic_state_dict": {"v": torch.ones(2)},
        "optimizer_state_dict": {"state": {}, "param_groups": []},
        "env_steps": 3360,
        "wall_time": 12.5,
    }
    torch.save(state, run / "checkpoints" / "step_3360.pt")
    torch.save(state, run / "checkpoints" / "step_6720.pt")
    (run / "evaluations.jsonl").write_text('{"state": "step_3360.pt", "success": 0.4}\n')
    root = tmp_path / "resume"
    dest = rs.keep(run, rows=100, root=root, snapshots=["step_3360.pt"])
    assert sorted(p.name for p in (dest / "snapshots").iterdir()) == ["step_3360.pt"]
    kept = torch.load(dest / "snapshots" / "step_3360.pt", weights_only=True)
    assert set(kept) == {"iter", "actor_state_dict", "critic_state_dict", "env_steps", "wall_time"}
    assert torch.equal(kept["actor_state_dict"]["w"], weights["w"])
    again = rs.restore("probe_x", tmp_path / "again", root=root)
    assert (again / "checkpoints" / "step_3360.pt").is_file()
    assert not (again / "checkpoints" / "step_6720.pt").exists()
    assert (again / "evaluations.jsonl").read_text() == (run / "evaluations.jsonl").read_text()
    with pytest.raises(SystemExit, match="no such snapshot"):
        rs.keep(run, rows=100, root=root, snapshots=["step_1.pt"])
