"""The shipped suites, one YAML file each.

This folder installs as the package ``crowdbench.suites`` (``package-dir`` in pyproject.toml),
so that ``crowdbench.resources.shipped_suites()`` finds the suites through
``importlib.resources`` in a wheel and in an editable install alike. There is no code here.
"""
