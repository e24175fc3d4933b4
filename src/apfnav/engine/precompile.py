"""Compile every kernel once, at installation: what ``apfnav warmup`` and ``make demo`` run.

Numba compiles a function for each list of argument types it is first called with, and
caches the result on disk. This module calls, on small scenarios, every compiled path that
the commands take (``run``, ``batch``, ``reproduce``, the benchmarks): a single run with and
without the early stop, a run that collides (the violation scan), one with enough
obstacles for the spatial index, the batch engine in float64 and float32 for every record
option (in both layouts), with and without metrics, each full batch result rebuilt as a
:class:`Result`, the laws' ufuncs and what the field figures evaluate (the loop's force at
many points, polygon distances). After it, no command compiles; with a warm cache it
only loads.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from apfnav.engine.batch import simulate_batch
from apfnav.engine.forces import total_force
from apfnav.engine.navigator import Navigator
from apfnav.engine.simulate import simulate
from apfnav.physics import _notice, geometry, inventory, laws
from apfnav.world.registry import builtin
from apfnav.world.scenario import Scenario, parse_scenario

__all__ = ["Warmup", "warm_scenarios", "warmup"]

#: The records of the batch engine, each a path of its own through the compiled loop.
RECORDS = ("full", "every:3", "metrics")
DTYPES = ("float64", "float32")


@dataclass(frozen=True)
class Warmup:
    """What :func:`warmup` did."""

    #: Every compiled specialisation now loaded, ``(function, argument types)``.
    specialisations: list[tuple[str, str]]
    #: How many of them Numba compiled now (the rest came from the cache).
    compiled: int
    #: Wall time and CPU time of the warm-up, in seconds.
    seconds: float
    cpu_seconds: float


def warm_scenarios() -> list[Scenario]:
    """Small scenarios that between them take every compiled path.

    Returns
    -------
    list of Scenario
        The two paper scenarios, one run that collides with an obstacle, and one with more
        obstacles than the spatial index needs (with a finite influence radius).
    """
    collide = parse_scenario(
        {
            "name": "warmup-collision",
            "iterations": 12,
            "method": "classic",
            "forces": {"k_r": 1e-9},
            "goal": {"position": [10.0, 0.0]},
            "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0]}],
            "obstacles": [{"position": [5.0, 0.0], "radius": 1.0}],
        },
        source="warm-up",
    )
    crowded = parse_scenario(
        {
            "name": "warmup-grid",
            "iterations": 12,
            "forces": {"k_r": 1.0, "influence_radius": 3.0},
            "goal": {"position": [100.0, 100.0]},
            "robots": [
                {"name": "l", "role": "leader", "start": [0.0, 0.0], "max_step": 2.0},
                {
                    "name": "f",
                    "role": "follower",
                    "follows": "l",
                    "start": [-3.0, -3.0],
                    "min_distance": 2.0,
                    "max_step": 2.0,
                },
            ],
            "obstacles": [
                {"position": [10.0 + 5.0 * (i % 10), 10.0 + 5.0 * (i // 10)]} for i in range(80)
            ],
        },
        source="warm-up",
    )
    return [builtin("paper-1"), builtin("paper-2"), collide, crowded]


def _warm_figures() -> None:
    # the built-ins beyond the paper (their results' formation errors, unicycle headings),
    # then what the field figures compile beyond a run: the loop's force at many points
    # (apfnav.laws.total_force) and the polygon distances of the potential
    for name in ("polygon-corridor", "moving-crossing", "unicycle-pair", "v-formation"):
        simulate(builtin(name)).to_dict()  # its JSON: formation errors, obstacle tracks
    s = builtin("polygon-corridor")
    total_force(s, [s.robots[0].start], points=[[1.0, 1.0], [2.0, 0.5]])
    starts = [r.start for r in s.robots]
    Navigator(s).step(starts).apply(starts)  # the step-by-step navigator's one compiled step
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    geometry.polygon_distance(square, 2.0, 0.5)
    geometry.polygon_contains(square, 0, 4, 0.5, 0.5)


def warmup() -> Warmup:
    """Compile (or load from the cache) every kernel the commands use.

    Returns
    -------
    Warmup
        The specialisations now loaded, how many were compiled now, and the time taken.

    Examples
    --------
    >>> done = warmup()
    >>> len(done.specialisations) > 10
    True
    """
    t0, c0, compiled0 = time.perf_counter(), time.process_time(), _notice.compiled()
    laws.warm()
    _warm_figures()
    scenarios = warm_scenarios()
    for s in scenarios:
        for stop in (False, True):
            simulate(s, stop_at_stall=stop)
            simulate(s, method="classic", stop_at_stall=stop)
    for dtype in DTYPES:
        for record in RECORDS:
            # layout "scenarios": the paper's scenarios in the scenario-lane layout, the
            # crowded one (the spatial index) in the kernel's
            out = simulate_batch(scenarios, record=record, dtype=dtype, layout="scenarios")  # type: ignore[arg-type]
            list(out.summaries())
            if record == "full":
                for b in range(len(out)):
                    out.result(b)
        simulate_batch(
            scenarios,
            record="metrics",
            dtype=dtype,  # type: ignore[arg-type]
            with_metrics=False,
            layout="scenarios",
        )
        simulate_batch(scenarios, record="metrics", dtype=dtype, stop_at_stall=True)  # type: ignore[arg-type]
    return Warmup(
        specialisations=inventory.specialisations(),
        compiled=_notice.compiled() - compiled0,
        seconds=time.perf_counter() - t0,
        cpu_seconds=time.process_time() - c0,
    )
