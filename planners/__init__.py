"""crowdbench's built-in planners, registered through the ``crowdbench.planners`` entry points.

This folder installs as the package ``crowdbench_planners`` (``pyproject.toml``'s
``package-dir``), so that a user's own ``planners`` package can sit beside it: import it by
that name (``crowdbench_planners.orca``), and inside it import relatively.
"""
