"""crowdbench's version: pyproject.toml holds it, the installed metadata carries it here."""

import importlib.metadata

__version__ = importlib.metadata.version("crowdbench")
