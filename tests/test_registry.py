"""Planner registry: entry points, "pkg.mod:Class" strings, parameters, a third-party plugin."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import crowdbench
from crowdbench.config import ConfigError
from crowdbench.registry import UnknownPlannerError, available, resolve

PLUGIN = Path(__file__).parent / "plugin_pkg"


def test_builtins_are_registered_through_entry_points():
    names = available()
    for name in ("linear", "orca", "orca_full", "sfm"):
        assert name in names
    assert names["linear"] == "crowdbench_planners.linear:Linear"


def test_module_colon_class_strings_resolve():
    assert resolve("crowdbench_planners.linear:Linear") is resolve("linear")


def test_unknown_planner_lists_the_available_ones():
    with pytest.raises(UnknownPlannerError, match="available: .*linear"):
        resolve("does_not_exist")
    with pytest.raises(UnknownPlannerError, match="cannot load"):
        resolve("no_such_module_xyz:Thing")
    with pytest.raises(UnknownPlannerError, match="not a crowdbench.Planner"):
        resolve("json:dumps")


def test_parameters_are_validated_and_the_callers_dict_is_untouched():
    params = {"time_horizon": 2.0}
    planner = crowdbench.make_planner("orca", **params)
    assert planner.params.time_horizon == 2.0 and params == {"time_horizon": 2.0}
    with pytest.raises(ConfigError, match="unknown key"):
        crowdbench.make_planner("orca", horizon=2.0)
    with pytest.raises(ConfigError, match="time_horizon"):
        crowdbench.make_planner("orca", time_horizon="long")


def test_every_registered_planner_documents_its_parameters():
    for name in available():
        cls = resolve(name)
        for row in cls.describe_params():
            assert row["doc"], (name, row["name"])
        try:
            planner = cls()
        except FileNotFoundError as exc:  # a learned planner whose checkpoint is not shipped yet
            assert "checkpoint" in str(exc).lower() and ".pt" in str(exc), exc
            continue
        assert isinstance(planner.params_dict(), dict)


def test_a_third_party_plugin_is_found_through_its_entry_point(tmp_path):
    target = tmp_path / "site"
    source = tmp_path / "plugin"  # build a copy: the checkout stays clean of build files
    shutil.copytree(PLUGIN, source)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--target",
            str(target),
            str(source),
        ],
        check=True,
        cwd=tmp_path,
    )
    code = (
        "import json, crowdbench, crowdbench.registry as r, numpy as np;"
        "p = crowdbench.make_planner('tiny', fraction=0.25);"
        "env = crowdbench.parallel_env('low_density', robot_planner=p, controlled=[]);"
        "print(json.dumps({'names': list(r.available()), 'cls': type(p).__module__}))"
    )
    env = {"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert "tiny" in data["names"] and data["cls"] == "tiny_planner"
