"""apfnav: artificial-potential-field navigation for robot teams.

Implements the modified APF with a perpendicular force (the repulsion rotated by 90°) that
lets a robot escape the local minimum of a Symmetrically Aligned Robot-Obstacle-Goal (SAROG)
configuration, for a leader and its followers.

The package is layered by concept (see the README's Architecture section): ``io`` (file
plumbing), ``physics`` (the compiled laws, loop and measures), ``world`` (scenarios and the
registry), ``analysis`` (result objects), ``engine`` (``simulate``, ``simulate_batch``),
``viz`` (figures), ``paper`` (the reproduction of the paper), ``bench`` (benchmark suites)
and ``cli`` on top. The public tiers beyond the names below are the subpackages
``apfnav.laws`` (the force laws), ``apfnav.bench``, ``apfnav.sweep`` and ``apfnav.viz``;
every other module is the package's own (see the CHANGELOG for the paths of version 0.1).

``import apfnav`` loads nothing else: each name below is imported on its first use (so
``apfnav --help`` never starts the compiler, and ``import apfnav`` takes milliseconds).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from apfnav import _lazy

if TYPE_CHECKING:
    from apfnav import bench as bench
    from apfnav import laws as laws
    from apfnav import sweep as sweep
    from apfnav import viz as viz
    from apfnav._version import __version__ as __version__
    from apfnav.analysis.result import Result as Result
    from apfnav.analysis.result import RobotResult as RobotResult
    from apfnav.engine.batch import BatchResult as BatchResult
    from apfnav.engine.batch import ScenarioBatch as ScenarioBatch
    from apfnav.engine.batch import simulate_batch as simulate_batch
    from apfnav.engine.navigator import Navigator as Navigator
    from apfnav.engine.options import RunOptions as RunOptions
    from apfnav.engine.simulate import simulate as simulate
    from apfnav.world.method_names import with_method as with_method
    from apfnav.world.registry import BUILTIN as BUILTIN
    from apfnav.world.registry import builtin as builtin
    from apfnav.world.scenario import Scenario as Scenario
    from apfnav.world.scenario import ScenarioError as ScenarioError
    from apfnav.world.scenario import load_scenario as load_scenario
    from apfnav.world.scenario import parse_scenario as parse_scenario

#: Public name -> the module that defines it, imported on first use; the four public tiers
#: (``apfnav.laws``, ``apfnav.bench``, ``apfnav.sweep``, ``apfnav.viz``) are subpackages,
#: each declaring its own names the same way.
_HOME = {
    "BUILTIN": "apfnav.world.registry",
    "BatchResult": "apfnav.engine.batch",
    "Navigator": "apfnav.engine.navigator",
    "Result": "apfnav.analysis.result",
    "RobotResult": "apfnav.analysis.result",
    "RunOptions": "apfnav.engine.options",
    "Scenario": "apfnav.world.scenario",
    "ScenarioBatch": "apfnav.engine.batch",
    "ScenarioError": "apfnav.world.scenario",
    "__version__": "apfnav._version",
    "bench": "apfnav.bench",
    "builtin": "apfnav.world.registry",
    "laws": "apfnav.laws",
    "load_scenario": "apfnav.world.scenario",
    "parse_scenario": "apfnav.world.scenario",
    "simulate": "apfnav.engine.simulate",
    "simulate_batch": "apfnav.engine.batch",
    "sweep": "apfnav.sweep",
    "viz": "apfnav.viz",
    "with_method": "apfnav.world.method_names",
}

__getattr__, __dir__, __all__ = _lazy.attach(__name__, _HOME)
