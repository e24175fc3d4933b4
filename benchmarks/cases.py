"""Seeded benchmark cases: random batches of one size, built as packed arrays."""

from __future__ import annotations

import math

import numpy as np

from apfnav.engine.packing import ScenarioBatch

__all__ = ["grid_case", "random_case"]


def random_case(
    n_scenarios: int,
    n_robots: int,
    n_obstacles: int,
    *,
    seed: int,
    iterations: int = 100,
    influence_radius: float = math.inf,
) -> ScenarioBatch:
    """``B`` scenarios: a leader and followers (a chain) crossing a field of point obstacles.

    The goal is far enough that no leader reaches it within ``iterations`` (every robot
    works at every step, so the interaction count ``B N R M`` is exact); ``max_step`` keeps
    a robot that comes close to an obstacle from being thrown out of the field.
    """
    rng = np.random.default_rng(seed)
    return ScenarioBatch.from_arrays(
        start=rng.uniform(0.0, 10.0, (n_scenarios, n_robots, 2)),
        goal=[400.0, 400.0],
        obstacles=rng.uniform(15.0, 95.0, (n_scenarios, n_obstacles, 2)),
        target=np.arange(-1, n_robots - 1),
        min_distance=2.0,
        max_step=2.0,
        side=rng.choice([-1.0, 1.0], n_scenarios),
        influence_radius=influence_radius,
        iterations=iterations,
    )


def grid_case(
    n_scenarios: int,
    n_obstacles: int,
    *,
    seed: int,
    influence_radius: float,
    density: float = 0.05,
    spatial_index: int = -1,
    iterations: int = 100,
) -> ScenarioBatch:
    """Two robots crossing a square field whose area grows with ``M`` (fixed density)."""
    rng = np.random.default_rng(seed)
    side = math.sqrt(n_obstacles / density)
    return ScenarioBatch.from_arrays(
        start=rng.uniform(0.0, 5.0, (n_scenarios, 2, 2)) + side / 4.0,
        goal=[side, side],
        obstacles=rng.uniform(0.0, side, (n_scenarios, n_obstacles, 2)),
        target=[-1, 0],
        min_distance=2.0,
        max_step=2.0,
        k_r=10.0,
        influence_radius=influence_radius,
        spatial_index=spatial_index,
        iterations=iterations,
    )
