"""apfnav: artificial-potential-field navigation for robot teams.

Implements the modified APF with a perpendicular force (the repulsion rotated by 90°) that
lets a robot escape the local minimum of a Symmetrically Aligned Robot-Obstacle-Goal (SAROG)
configuration, for a leader and its followers.

The package is layered by concept (see the README's Architecture section): ``io`` (file
plumbing), ``physics`` (the compiled laws, loop and measures), ``world`` (scenarios and the
registry), ``analysis`` (result objects), ``engine`` (``simulate``, ``simulate_batch``),
``viz`` (figures), ``paper`` (the reproduction of the paper), ``bench`` (benchmark suites)
and ``cli`` on top. The old flat module paths (``apfnav.laws``, ``apfnav.metrics``, ...)
still import, as the same module objects.

``import apfnav`` loads nothing else: each name below is imported on its first use (so
``apfnav --help`` never starts the compiler, and ``import apfnav`` takes milliseconds).
"""

from __future__ import annotations

import importlib
import sys
from types import ModuleType
from typing import TYPE_CHECKING, Any

from apfnav import _compat

_compat.install()

if TYPE_CHECKING:
    from apfnav._version import __version__
    from apfnav.analysis.result import Result, RobotResult
    from apfnav.engine.batch import BatchResult, ScenarioBatch, simulate_batch
    from apfnav.engine.navigator import Navigator
    from apfnav.engine.simulate import simulate
    from apfnav.world.method_names import with_method
    from apfnav.world.registry import BUILTIN, builtin
    from apfnav.world.scenario import Scenario, ScenarioError, load_scenario, parse_scenario

#: Public name -> the module that defines it, imported on first use.
_HOME = {
    "BUILTIN": "apfnav.world.registry",
    "BatchResult": "apfnav.engine.batch",
    "Navigator": "apfnav.engine.navigator",
    "Result": "apfnav.analysis.result",
    "RobotResult": "apfnav.analysis.result",
    "Scenario": "apfnav.world.scenario",
    "ScenarioBatch": "apfnav.engine.batch",
    "ScenarioError": "apfnav.world.scenario",
    "__version__": "apfnav._version",
    "builtin": "apfnav.world.registry",
    "load_scenario": "apfnav.world.scenario",
    "parse_scenario": "apfnav.world.scenario",
    "simulate": "apfnav.engine.simulate",
    "simulate_batch": "apfnav.engine.batch",
    "with_method": "apfnav.world.method_names",
}

__all__ = [
    "BUILTIN",
    "BatchResult",
    "Navigator",
    "Result",
    "RobotResult",
    "Scenario",
    "ScenarioBatch",
    "ScenarioError",
    "__version__",
    "builtin",
    "load_scenario",
    "parse_scenario",
    "simulate",
    "simulate_batch",
    "with_method",
]


class _Facade(ModuleType):
    """The package module: ``apfnav.simulate`` stays the function.

    ``import apfnav.simulate`` (the old module path) makes the import system set the
    attribute ``simulate`` of the package to that module; the function keeps the name.
    """

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _HOME and isinstance(value, ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Facade


def __getattr__(name: str) -> Any:
    """The public names and the old flat module paths (``apfnav.laws``), on first use."""
    home = _HOME.get(name)
    if home is not None:
        value = getattr(importlib.import_module(home), name)
        globals()[name] = value
        if name == "simulate":  # the old module path ``apfnav.simulate`` is that module
            sys.modules.setdefault("apfnav.simulate", importlib.import_module(home))
        return value
    if name in _compat.MOVED or name == "sweep":  # sweep: loaded on first use, like the rest
        module: ModuleType = importlib.import_module(f"apfnav.{name}")
        return module
    raise AttributeError(f"module 'apfnav' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
