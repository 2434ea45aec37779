"""Shared fixtures: small scenarios built from the shipped suites."""

from __future__ import annotations

import os

import pytest

from crowdbench.scenario import Scenario, resolve_scenario

os.environ.setdefault("MPLBACKEND", "Agg")

# an IntentionGRU small enough to train in a test
TINY_MODEL = dict(
    name="tiny",
    edge_hidden=8,
    attn_dim=8,
    attn_heads=2,
    spatial_dim=8,
    robot_dim=8,
    rh_attn_dim=4,
    gru_embed=4,
    gru_hidden=8,
    gru_output=8,
    head_hidden=8,
)


def with_humans(name: str, planner: str = "linear", **changes) -> Scenario:
    """A shipped suite with its crowd's planner replaced (and other top-level changes)."""
    spec = resolve_scenario(name)
    humans = [dict(g, planner=planner) for g in spec.to_dict()["humans"]]
    return spec.replace(humans=humans, **changes)


@pytest.fixture
def low_linear() -> Scenario:
    return with_humans("low_density")
