"""The build commands that write the commit into the package, for a wheel's results to record.

``pyproject.toml``'s ``[tool.setuptools.cmdclass]`` names them.

``build_py`` empties the build folder, so that no file of an earlier build ships, and writes
``crowdbench/_build_commit.txt`` into it: when it builds from an unpacked sdist, the commit the
sdist carries (``+dirty`` if what makes results was edited since: the digests ``sdist`` wrote
into ``_build_sources.json`` no longer match); otherwise the commit of crowdbench's checkout
(``+dirty`` for uncommitted changes to what makes results). ``sdist`` writes both files into
the sdist's tree. A build from neither writes nothing, and such a wheel's results say
``commit: unknown``. An editable install reads git itself and gets nothing written.

The commit is read by ``crowdbench/provenance.py``'s own functions, loaded by their path: the
build environment has neither crowdbench nor its dependencies to import.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
from pathlib import Path
from types import ModuleType

from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

ROOT = Path(__file__).resolve().parent


def _provenance() -> ModuleType:
    """``crowdbench/provenance.py``, loaded by its path (stdlib only at load time)."""
    spec = importlib.util.spec_from_file_location(
        "_crowdbench_provenance", ROOT / "crowdbench" / "provenance.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


PROVENANCE = _provenance()


def _commit() -> str | None:
    """The commit an sdist carries (``+dirty`` if edited), else the checkout's, else None.

    An sdist's is crowdbench's own, wherever it was unpacked and whatever repository it was
    committed to.
    """
    return PROVENANCE.sdist_commit(ROOT) or PROVENANCE.checkout_commit(ROOT)


def _write(folder: Path, commit: str) -> None:
    target = folder / "crowdbench" / PROVENANCE.BUILD_COMMIT_FILE
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(commit + "\n")


class BuildPy(build_py):
    """``build_py`` that starts from an empty build folder and writes the commit into it.

    setuptools keeps ``build/lib`` between builds and the wheel takes all of it: a module
    deleted or a package renamed since the last build (``planners``, now
    ``crowdbench_planners``) would ship again, out of date.
    """

    def run(self) -> None:  # noqa: D102
        if not self.editable_mode:
            shutil.rmtree(self.build_lib, ignore_errors=True)
        super().run()
        commit = _commit()
        if commit is not None and not self.editable_mode:
            _write(Path(self.build_lib), commit)


class SDist(sdist):
    """``sdist`` that writes the checkout's commit and its sources' digests into its tree."""

    def make_release_tree(self, base_dir: str, files: list[str]) -> None:  # noqa: D102
        super().make_release_tree(base_dir, files)
        commit = _commit()
        if commit is not None:
            _write(Path(base_dir), commit)
            digests = PROVENANCE.source_digests(Path(base_dir))
            target = Path(base_dir) / PROVENANCE.BUILD_SOURCES_FILE
            target.write_text(json.dumps(digests, indent=0, sort_keys=True) + "\n")
