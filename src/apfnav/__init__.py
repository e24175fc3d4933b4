"""apfnav: artificial-potential-field navigation for robot teams.

Implements the modified APF with a perpendicular force (the repulsion rotated by 90°) that
lets a robot escape the local minimum of a Symmetrically Aligned Robot-Obstacle-Goal (SAROG)
configuration, for a leader and its followers.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

# First: a cache stamp over every compiled module, and a notice if compiling takes long
from apfnav import _cache, _compile_notice  # noqa: F401
from apfnav.batch import BatchResult, ScenarioBatch, simulate_batch
from apfnav.registry import BUILTIN, builtin
from apfnav.result import Result, RobotResult
from apfnav.scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from apfnav.simulate import simulate

try:
    __version__ = version("apfnav")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0"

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
