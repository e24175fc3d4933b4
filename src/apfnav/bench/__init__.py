"""Benchmark suites and literature baselines (success, safety and speed of the methods).

``apfnav.bench.run(["sarog", "barn"])`` runs suites (:mod:`apfnav.bench.suites`) with
methods (:mod:`apfnav.bench.methods`) through the batch engine and writes what they measured
(:mod:`apfnav.bench.records`); :mod:`apfnav.bench.barn` converts the BARN world files.

The names below are the public tier of the benchmarks, each imported on first use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from apfnav import _lazy

if TYPE_CHECKING:
    from apfnav.bench import barn as barn
    from apfnav.bench.cases import Case as Case
    from apfnav.bench.methods import METHODS as METHODS
    from apfnav.bench.methods import Method as Method
    from apfnav.bench.methods import register as register
    from apfnav.bench.runner import BenchResult as BenchResult
    from apfnav.bench.runner import Run as Run
    from apfnav.bench.runner import run as run
    from apfnav.bench.suites import SUITES as SUITES
    from apfnav.bench.suites import Suite as Suite
    from apfnav.bench.suites import build_suite as build_suite

#: Public name -> the module that defines it, imported on first use.
_HOME = {
    "BenchResult": "apfnav.bench.runner",
    "Case": "apfnav.bench.cases",
    "METHODS": "apfnav.bench.methods",
    "Method": "apfnav.bench.methods",
    "Run": "apfnav.bench.runner",
    "SUITES": "apfnav.bench.suites",
    "Suite": "apfnav.bench.suites",
    "barn": "apfnav.bench.barn",
    "build_suite": "apfnav.bench.suites",
    "register": "apfnav.bench.methods",
    "run": "apfnav.bench.runner",
}

__getattr__, __dir__, __all__ = _lazy.attach(__name__, _HOME)
