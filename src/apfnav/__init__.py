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
"""

from __future__ import annotations

import importlib
import sys
from types import ModuleType

from apfnav import _compat
from apfnav._version import __version__

_compat.install()

from apfnav.analysis.result import Result, RobotResult  # noqa: E402
from apfnav.engine import simulate as _simulate_module  # noqa: E402
from apfnav.engine.batch import BatchResult, ScenarioBatch, simulate_batch  # noqa: E402
from apfnav.engine.simulate import simulate  # noqa: E402
from apfnav.world.registry import BUILTIN, builtin  # noqa: E402
from apfnav.world.scenario import Scenario, ScenarioError, load_scenario, parse_scenario  # noqa: E402

# ``apfnav.simulate`` is the function; the module of the same old path stays importable
sys.modules.setdefault("apfnav.simulate", _simulate_module)

__all__ = [
    "BUILTIN",
    "BatchResult",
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
]


def __getattr__(name: str) -> ModuleType:
    """The old flat module paths as attributes (``apfnav.laws``), loaded on first use."""
    if name in _compat.MOVED or name == "sweep":  # sweep: loaded on first use, like the rest
        return importlib.import_module(f"apfnav.{name}")
    raise AttributeError(f"module 'apfnav' has no attribute {name!r}")
