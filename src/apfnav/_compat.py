"""The module paths of apfnav before its subpackages, kept importable as the same modules.

Until version 0.1 every module of apfnav sat at the top of the package (``apfnav.laws``,
``apfnav.metrics``, ``apfnav.plotting``, ...). They now live in subpackages named for their
concept. Importing an old path gives the new module object itself (no copy): the finder here
answers for the old names, and only when they are imported, so nothing is loaded early.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
from types import ModuleType

__all__ = ["MOVED", "install"]

#: Old module path (under ``apfnav.``) -> its module today.
MOVED = {
    "atomic": "apfnav.io.atomic",
    "laws": "apfnav.physics.laws",
    "kernel": "apfnav.physics.kernel",
    "grid": "apfnav.physics.grid",
    "metrics": "apfnav.physics.metrics",
    "_cache": "apfnav.physics._cache",
    "_compile_notice": "apfnav.physics._notice",
    "scenario": "apfnav.world.scenario",
    "registry": "apfnav.world.registry",
    "result": "apfnav.analysis.result",
    "follow": "apfnav.analysis.follow",
    "simulate": "apfnav.engine.simulate",
    "packing": "apfnav.engine.packing",
    "batch": "apfnav.engine.batch",
    "plotting": "apfnav.viz.plotting",
    "claims": "apfnav.paper.claims",
    "reproduce": "apfnav.paper.reproduction",
}


class _AliasLoader(importlib.abc.Loader):
    """Load an old path as the module it moved to."""

    def __init__(self, target: str) -> None:
        self.target = target

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        module = importlib.import_module(self.target)
        self._own = (module.__spec__, getattr(module, "__loader__", None))
        return module

    def exec_module(self, module: ModuleType) -> None:
        """Nothing to run; give back the module's own spec, which the import machinery set."""
        module.__spec__, module.__loader__ = self._own


class _AliasFinder(importlib.abc.MetaPathFinder):
    """Answer ``import apfnav.<old name>`` with the module's new home."""

    def find_spec(
        self, fullname: str, path: object = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        package, _, name = fullname.rpartition(".")
        if package != "apfnav" or name not in MOVED:
            return None
        return importlib.machinery.ModuleSpec(fullname, _AliasLoader(MOVED[name]))


def install() -> None:
    """Put the finder of old paths on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _AliasFinder) for f in sys.meta_path):
        sys.meta_path.append(_AliasFinder())
