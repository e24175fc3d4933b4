"""The disc scan of the metrics (near lists, the grid) equals the all-pairs scan exactly.

The metrics visit only the discs that may come within the least clearance so far of a path
(:mod:`apfnav.physics.clearance`); here every segment is checked against every disc in
NumPy, with the same formulas, and the least clearance, the episodes and their count must
agree to the last bit, with and without the grid (64 discs or more), for robots with a
radius, a safety distance, steps of every length (zero among them) and paths that leave the
field of discs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.physics import metrics
from apfnav.physics.metrics import METRIC_NAMES, column
from apfnav.physics.structs import DISC, ROBOT, SCALARS, Obstacles, table


def _all_pairs(
    t: np.ndarray, centre: np.ndarray, radius: np.ndarray, size: float, d_s: float
) -> tuple[float, list[tuple[int, int]]]:
    # every segment of one robot against every disc: (least clearance, episodes (k, m))
    a = t[:-1, None, :]
    b = t[1:, None, :]
    c = centre[None, :, :]
    e = b - a
    w = c - a
    ee = e[..., 0] * e[..., 0] + e[..., 1] * e[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ee > 0.0, (w[..., 0] * e[..., 0] + w[..., 1] * e[..., 1]) / ee, 0.0)
    s = np.where(s < 0.0, 0.0, np.where(s > 1.0, 1.0, s))
    dx = w[..., 0] - s * e[..., 0]
    dy = w[..., 1] - s * e[..., 1]
    d2 = dx * dx + dy * dy
    v = c - b
    b2 = v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1]
    d2 = np.where(b2 < d2, b2, d2)
    a2 = w[0, :, 0] * w[0, :, 0] + w[0, :, 1] * w[0, :, 1]
    d2[0] = np.where(a2 < d2[0], a2, d2[0])
    clear = np.sqrt(d2) - (radius[None, :] + size) - d_s
    bad = clear <= 0.0
    new = bad.copy()
    new[1:] &= ~bad[:-1]
    episodes = [(int(k), int(m)) for k, m in zip(*np.nonzero(new), strict=True)]
    return float(clear.min()), episodes


def _case(seed: int, n_discs: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    rng = np.random.default_rng(seed)
    spread = 30.0
    centre = rng.uniform(0.0, spread, (n_discs, 2))
    radius = np.where(rng.random(n_discs) < 0.3, 0.0, rng.uniform(0.0, 0.8, n_discs))
    n = int(rng.integers(30, 120))
    step = rng.uniform(0.0, 2.5, n) * (rng.random(n) < 0.85)  # some steps are zero
    angle = np.cumsum(rng.normal(0.0, 0.6, n))
    moves = np.stack([step * np.cos(angle), step * np.sin(angle)], axis=1)
    start = rng.uniform(-5.0, spread + 5.0, 2)
    t = np.concatenate([start[None], start + np.cumsum(moves, axis=0)])
    if rng.random() < 0.3:  # a robot that rests at the end
        t[n // 2 :] = t[n // 2]
    size = float(rng.choice([0.0, 0.2]))
    d_s = float(rng.choice([0.0, 0.3]))
    return t, centre, radius, size, d_s


@pytest.mark.parametrize("n_discs", [5, 63, 64, 400])
@pytest.mark.parametrize("seed", range(12))
def test_the_scan_equals_all_pairs(seed: int, n_discs: int) -> None:
    t, centre, radius, size, d_s = _case(seed, n_discs)
    scalars = table(
        SCALARS,
        1,
        goal=(1e3, 1e3),
        tolerance=1.0,
        k_r=1.0,
        safety_distance=d_s,
        epsilon=1e-3,
        influence_radius=math.inf,
        side=0,
        dt=1.0,
    )
    robots = table(ROBOT, 1, start=t[:1], target=[-1], radius=size)
    world = Obstacles(table(DISC, n_discs, centre=centre, radius=radius))
    out = np.empty((1, len(METRIC_NAMES)))
    trajectory = np.ascontiguousarray(t[:, None, :])
    metrics.compute(trajectory, robots, world, scalars, out)
    found = metrics.violations(trajectory, robots, world, scalars)
    least, episodes = _all_pairs(t, centre, radius, size, d_s)
    assert out[0, column("min_clearance")] == least
    assert [(int(k), int(m)) for _, k, m in found] == episodes
    assert out[0, column("n_violations")] == len(episodes)
    first = episodes[0] if episodes else (-1, -1)
    assert (out[0, column("first_violation")], out[0, column("violated_obstacle")]) == first
