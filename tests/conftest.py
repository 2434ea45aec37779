"""Shared fixtures: small scenarios built from the shipped suites."""

from __future__ import annotations

import os

import pytest

from crowdbench.scenario import Scenario, resolve_scenario

os.environ.setdefault("MPLBACKEND", "Agg")


def with_humans(name: str, planner: str = "linear", **changes) -> Scenario:
    """A shipped suite with its crowd's planner replaced (and other top-level changes)."""
    spec = resolve_scenario(name)
    humans = [dict(g, planner=planner) for g in spec.to_dict()["humans"]]
    return spec.replace(humans=humans, **changes)


@pytest.fixture
def low_linear() -> Scenario:
    return with_humans("low_density")
