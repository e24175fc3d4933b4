"""Benchmark suites and literature baselines (success, safety and speed of the methods).

``apfnav.bench.run(["sarog", "barn"])`` runs suites (:mod:`apfnav.bench.suites`) with
methods (:mod:`apfnav.bench.methods`) through the batch engine and writes what they measured
(:mod:`apfnav.bench.records`); :mod:`apfnav.bench.barn` converts the BARN world files.
"""

from __future__ import annotations

from apfnav.bench import barn
from apfnav.bench.cases import Case
from apfnav.bench.methods import METHODS, Method, register
from apfnav.bench.runner import BenchResult, Run, run
from apfnav.bench.suites import SUITES, Suite, build_suite

__all__ = [
    "METHODS",
    "SUITES",
    "BenchResult",
    "Case",
    "Method",
    "Run",
    "Suite",
    "barn",
    "build_suite",
    "register",
    "run",
]
