"""Planner registry: entry points of the group ``crowdbench.planners`` and ``"pkg.mod:Class"``.

The built-in planners are declared in crowdbench's own ``pyproject.toml`` exactly as a third
party declares theirs::

    [project.entry-points."crowdbench.planners"]
    my_planner = "my_package.module:MyPlanner"

A name is resolved by :func:`resolve`: a registered short name, or a ``"pkg.mod:Class"``
string, which is imported only then, when a user asked for it by name. Code that reads data
(a results file, the scenario definitions kept beside it) resolves names inside
:func:`only_registered`, so that a name found there is never imported unless the user named it.
"""

from __future__ import annotations

import contextlib
import contextvars
import importlib
from collections.abc import Iterable, Iterator
from importlib import metadata
from typing import Any

from crowdbench.planner import Planner

GROUP = "crowdbench.planners"


class UnknownPlannerError(LookupError):
    """The planner name is neither registered nor an importable ``"pkg.mod:Class"``."""


class PlannerContractError(TypeError):
    """A planner class breaks the :class:`~crowdbench.planner.Planner` contract."""


# None: any "pkg.mod:Class" may be imported; a set: only those (see only_registered)
_IMPORTABLE: contextvars.ContextVar[frozenset[str] | None] = contextvars.ContextVar(
    "crowdbench_importable", default=None
)


@contextlib.contextmanager
def only_registered(allowed: Iterable[str] = ()) -> Iterator[None]:
    """Within the block, resolve registered names and the ``"pkg.mod:Class"`` in ``allowed`` only.

    For reading data: a planner name in a results file or a kept scenario definition is not
    a request to import that module; ``allowed`` holds what the user named on the command line.
    """
    token = _IMPORTABLE.set(frozenset(allowed))
    try:
        yield
    finally:
        _IMPORTABLE.reset(token)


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
        importable = _IMPORTABLE.get()
        if importable is not None and name not in importable:
            raise UnknownPlannerError(
                f"planner {name!r} is not registered: not imported, as the name comes from a "
                f"file (pass --allow-import {name} to trust it)"
            )
        target = name
    module_name, _, attr = target.partition(":")
    try:
        obj: Any = importlib.import_module(module_name)
        for part in attr.split("."):
            obj = getattr(obj, part)
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - a module that fails to import
        where = f"{name!r}" if target == name else f"{name!r} from {target!r}"
        hint = ""
        if isinstance(exc, ModuleNotFoundError) and exc.name == module_name.split(".")[0]:
            hint = (
                f" (is the folder holding {exc.name} on PYTHONPATH? `python -m crowdbench` "
                "searches the current folder)"
            )
        raise UnknownPlannerError(
            f"cannot load planner {where}: {type(exc).__name__}: "
            f"{' '.join(str(exc).split())[:300]}{hint}"
        ) from None
    if not (isinstance(obj, type) and issubclass(obj, Planner)):
        raise UnknownPlannerError(f"{target!r} is not a crowdbench.Planner subclass")
    return obj


def make_planner(name: str, **params: Any) -> Planner:
    """Build planner ``name`` with keyword parameters (validated against its ``Params``)."""
    cls = resolve(name)
    planner = cls(**dict(params))
    if "params" not in getattr(planner, "__dict__", {}):
        raise PlannerContractError(
            f"planner {name!r}: {cls.__qualname__}.__init__ does not call "
            "super().__init__(**params)"
        )
    return planner
