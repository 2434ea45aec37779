"""The planner under test: a name and its parameters, the row label, the command-line grammar.

``crowdbench run --planner orca:time_horizon=2`` and a suite's ``planners:`` list both become
a :class:`PlannerChoice`; its :attr:`~PlannerChoice.label` names the planner's rows in results
and leaderboards, and :meth:`~PlannerChoice.build` makes a fresh instance through the registry.
"""

from __future__ import annotations

from crowdbench.specs import PlannerRef

PlannerChoice = PlannerRef
"""The planner under test: a :class:`crowdbench.specs.PlannerRef` (name, params, label, build)."""


def parse_planner(text: str | PlannerChoice | PlannerRef) -> PlannerChoice:
    """``"orca"``, ``"orca:time_horizon=2"`` style strings, or refs, to a :class:`PlannerChoice`.

    Parameters after the first ``"="``-bearing part are ``key=value`` pairs separated by
    commas, values parsed as YAML scalars (``2`` is an int, ``2.0`` a float, ``true`` a bool).
    """
    if isinstance(text, PlannerRef):
        return text
    import yaml

    from crowdbench.config import load_yaml

    name, params = text, {}
    if "=" in text:
        head, _, tail = text.partition("=")
        name, _, first_key = head.rpartition(":") if ":" in head else ("", "", head)
        if not name:
            raise ValueError(f"planner {text!r}: give parameters as NAME:key=value,key=value")
        pairs = (first_key + "=" + tail).split(",")
        for pair in pairs:
            key, sep, value = pair.partition("=")
            if not sep or not key.strip():
                raise ValueError(f"planner {text!r}: bad parameter {pair!r} (expected key=value)")
            if key.strip() in params:
                raise ValueError(f"planner {text[:200]!r}: {key.strip()} is given twice")
            try:
                params[key.strip()] = load_yaml(value)
            except yaml.YAMLError as exc:
                problem = getattr(exc, "problem", None) or "invalid YAML"
                raise ValueError(f"planner {text[:200]!r}: {key.strip()}: {problem}") from None
    return PlannerChoice(name, params)
