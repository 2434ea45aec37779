"""The results file's records: one type, one writer, one reader, and their format version."""

from __future__ import annotations

import json
import typing

import pytest

from crowdbench.results import (
    FORMAT_VERSION,
    OPTIONAL_DEFAULTS,
    ResultRecord,
    ResultsError,
    done_keys,
    new_record,
    read_results,
    record_lines,
)

FIELDS = dict(
    suite="low_density",
    scenario_hash="0123456789abcdef",
    planner="orca(time_horizon=2)",
    planner_name="orca",
    planner_params={"time_horizon": 2},
    code={"version": "0.1.0", "commit": "abc"},
    seed=3,
    episode=17,
    robot=0,
    training=None,
    training_run=None,
    outcome="success",
    reason=None,
    time=9.25,
    optimal_time=8.5,
    positions=[[0.0, -4.0], [0.1, -3.75]],
    distances=[1.5, None],
)


def test_a_record_is_written_in_the_declared_order_as_one_compact_line():
    record = new_record(**FIELDS)
    assert list(record) == list(typing.get_type_hints(ResultRecord))
    assert record["kind"] == "episode" and record["format"] == FORMAT_VERSION == 1
    line = record_lines([record])
    assert line == (
        b'{"kind":"episode","format":1,"suite":"low_density","scenario_hash":"0123456789abcdef",'
        b'"planner":"orca(time_horizon=2)","planner_name":"orca","planner_params":'
        b'{"time_horizon":2},"code":{"version":"0.1.0","commit":"abc"},"seed":3,"episode":17,'
        b'"robot":0,"training":null,"training_run":null,"outcome":"success","reason":null,'
        b'"time":9.25,"optimal_time":8.5,"positions":[[0.0,-4.0],[0.1,-3.75]],'
        b'"distances":[1.5,null]}\n'
    )


def test_what_is_written_reads_back_equal(tmp_path):
    records = [new_record(**FIELDS), new_record(**{**FIELDS, "robot": 1, "outcome": "timeout"})]
    path = tmp_path / "results.jsonl"
    path.write_bytes(record_lines(records))
    assert read_results(path) == records
    assert done_keys(read_results(path), "0123456789abcdef") == {("orca(time_horizon=2)", 3, 17)}
    assert done_keys(read_results(path), "another") == set()


def test_an_older_record_without_the_optional_keys_reads_with_their_defaults(tmp_path):
    old = {k: v for k, v in new_record(**FIELDS).items() if k not in OPTIONAL_DEFAULTS}
    path = tmp_path / "results.jsonl"
    path.write_text(json.dumps(old) + "\n")
    (rec,) = read_results(path)
    assert rec["robot"] == 0 and rec["code"] == {} and rec["format"] == 1
    assert rec["training"] is None and rec["training_run"] is None and rec["reason"] is None
    assert {k: rec[k] for k in old} == old


def test_a_record_of_a_later_format_is_refused(tmp_path):
    path = tmp_path / "results.jsonl"
    path.write_text(json.dumps({**new_record(**FIELDS), "format": FORMAT_VERSION + 1}) + "\n")
    with pytest.raises(ResultsError, match="line 1: malformed episode record: format 2: written"):
        read_results(path)


@pytest.mark.parametrize(
    "edit, fragment",
    [
        ({"format": "1"}, "'format' is str, expected int"),
        ({"robot": None}, "'robot' is NoneType, expected int"),
        ({"time": True}, "'time' is bool, expected int or float"),
    ],
)
def test_a_field_of_the_wrong_type_is_named(tmp_path, edit, fragment):
    path = tmp_path / "results.jsonl"
    path.write_text(json.dumps({**new_record(**FIELDS), **edit}) + "\n")
    with pytest.raises(ResultsError, match=fragment):
        read_results(path)
