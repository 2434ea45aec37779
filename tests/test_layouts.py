"""The layout registry is open: a third-party layout is found through its entry point."""

from __future__ import annotations

import dataclasses
import importlib.metadata
from typing import ClassVar

import numpy as np
import pytest

from crowdbench import layouts
from crowdbench.config import ConfigError, param
from crowdbench.layouts import SHIPPED_LAYOUTS, Crowd, Layout, LayoutRegistry
from crowdbench.scenario import from_dict


@dataclasses.dataclass(frozen=True)
class Line(Layout):
    """Humans on a line at y = 0, each walking to the mirror point (a test layout)."""

    kind: ClassVar[str] = "line"
    spacing: float = param(1.0, unit="m", gt=0.0, doc="distance between two humans")

    def place(self, rng, radii, fixed, fixed_r, walls):
        x = (np.arange(len(radii)) - (len(radii) - 1) / 2) * self.spacing
        starts = np.stack([x, np.full(len(radii), 2.0)], axis=1)
        return starts, starts * np.array([-1.0, 1.0])

    def new_goal(self, rng: np.random.Generator, crowd: Crowd, i: int) -> np.ndarray:
        return crowd.positions[i] * np.array([-1.0, 1.0])

    def extent(self) -> float:
        return 10.0


_REAL_ENTRY_POINTS = importlib.metadata.entry_points


def _entry_points(value: str):
    """``entry_points`` with one ``crowdbench.layouts`` entry, ``line = VALUE``."""

    def fake(group: str):
        if group != layouts.LAYOUT_ENTRY_POINTS:
            return _REAL_ENTRY_POINTS(group=group)  # the planners' registry, untouched
        return [importlib.metadata.EntryPoint(name="line", value=value, group=group)]

    return fake


def test_shipped_layouts_need_no_plugin(monkeypatch):
    def refuse(group: str):
        if group == layouts.LAYOUT_ENTRY_POINTS:
            raise AssertionError("entry points read for a shipped layout")
        return _REAL_ENTRY_POINTS(group=group)

    monkeypatch.setattr(importlib.metadata, "entry_points", refuse)
    registry = LayoutRegistry(SHIPPED_LAYOUTS)
    assert registry["circle_crossing"].kind == "circle_crossing"
    assert "corridor" in registry


def test_a_third_party_layout_is_found_by_its_entry_point(monkeypatch):
    monkeypatch.setattr(importlib.metadata, "entry_points", _entry_points(f"{__name__}:Line"))
    registry = LayoutRegistry(SHIPPED_LAYOUTS)
    assert "line" in registry and registry["line"] is Line
    assert set(registry) == {cls.kind for cls in SHIPPED_LAYOUTS} | {"line"}
    monkeypatch.setattr(Layout, "variants", registry)
    suite = from_dict(
        {
            "name": "t",
            "layout": {"type": "line", "spacing": 1.5},
            "humans": {"count": 3, "planner": "linear"},
        }
    )
    assert isinstance(suite.layout, Line) and suite.layout.spacing == 1.5
    ep = suite.episode(0, 0)
    np.testing.assert_allclose(ep.positions[1:, 0], [-1.5, 0.0, 1.5])


def test_a_broken_layout_plugin_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(importlib.metadata, "entry_points", _entry_points("no_such_mod:X"))
    with pytest.raises(ConfigError, match="layout 'line': cannot load 'no_such_mod:X'"):
        "line" in LayoutRegistry(SHIPPED_LAYOUTS)  # noqa: B015 - the lookup is the test
    monkeypatch.setattr(importlib.metadata, "entry_points", _entry_points("numpy:ndarray"))
    with pytest.raises(ConfigError, match="is not a Layout subclass"):
        LayoutRegistry(SHIPPED_LAYOUTS)["line"]
