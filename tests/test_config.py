"""Typed parameters: patterns for values that name files, bounded messages for any value."""

from __future__ import annotations

import dataclasses
import time

import pytest

from crowdbench.config import FILE_NAME, ConfigError, build, param


@dataclasses.dataclass(frozen=True)
class Run:
    name: str = param("run", doc="run name: the checkpoint is NAME.pt", pattern=FILE_NAME)
    steps: int = param(1, ge=1, doc="steps")


@pytest.mark.parametrize("name", ["../x", "a/b", "/abs", "..", ".hidden", "-rf", "", "a\x00b"])
def test_a_name_that_would_leave_its_folder_is_refused(name):
    with pytest.raises(ConfigError, match="run.yaml: name: must match"):
        build(Run, {"name": name}, "run.yaml")


@pytest.mark.parametrize("name", ["x", "ppo_high-2e7", "gru.v2", "A1+b"])
def test_plain_file_names_are_accepted(name):
    assert build(Run, {"name": name}, "run.yaml").name == name


def test_a_huge_or_self_similar_value_is_reported_in_a_bounded_message():
    inner: list = ["x"] * 9
    for _ in range(8):  # 9^9 strings when printed in full: the YAML alias bomb's shape
        inner = [inner] * 9
    t0 = time.monotonic()
    for value in (inner, "y" * 10_000_000, {"k": inner}, -(10**5000)):
        with pytest.raises(ConfigError) as err:
            build(Run, {"steps": value}, "run.yaml")
        assert len(str(err.value)) < 200
    assert time.monotonic() - t0 < 1
