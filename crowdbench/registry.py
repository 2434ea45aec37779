"""Planner registry: entry points of the group ``crowdbench.planners`` and ``"pkg.mod:Class"``.

The built-in planners are declared in crowdbench's own ``pyproject.toml`` exactly as a third
party declares theirs::

    [project.entry-points."crowdbench.planners"]
    my_planner = "my_package.module:MyPlanner"

A name is resolved by :func:`resolve`: a registered short name, or a ``"pkg.mod:Class"``
string, which is imported only then, when a user asked for it by name.
"""

from __future__ import annotations

import importlib
from importlib import metadata
from typing import Any

from crowdbench.planner import Planner

GROUP = "crowdbench.planners"


class UnknownPlannerError(LookupError):
    """The planner name is neither registered nor an importable ``"pkg.mod:Class"``."""


def available() -> dict[str, str]:
    """Registered planner names mapped to their ``"pkg.mod:Class"`` targets, sorted by name."""
    eps = metadata.entry_points(group=GROUP)
    return {ep.name: ep.value for ep in sorted(eps, key=lambda e: e.name)}


def resolve(name: str) -> type[Planner]:
    """Return the planner class that ``name`` denotes (a short name or ``"pkg.mod:Class"``)."""
    target = available().get(name)
    if target is None:
        if ":" not in name:
            raise UnknownPlannerError(
                f"unknown planner {name!r} (available: {', '.join(available()) or 'none'}; "
                "or give 'package.module:Class')"
            )
        target = name
    module_name, _, attr = target.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError) as exc:
        raise UnknownPlannerError(f"cannot load planner {name!r} from {target!r}: {exc}") from None
    if not (isinstance(obj, type) and issubclass(obj, Planner)):
        raise UnknownPlannerError(f"{target!r} is not a crowdbench.Planner subclass")
    return obj


def make_planner(name: str, **params: Any) -> Planner:
    """Build planner ``name`` with keyword parameters (validated against its ``Params``)."""
    return resolve(name)(**dict(params))
