"""float32 runs: the same loop in single precision, within the documented deviation.

The bounds asserted here are the ones in the README's Performance section (measured
values in brackets): paper scenarios, every method and side, at most 1e-4 units from
float64 (2e-5) with the same status and ``reached_at``; 200 seeded random scenarios
(2 robots, 16 obstacles) at most 1e-4 for 90% of them (4.5e-5) and 0.1 for all (0.039):
near an obstacle the steep repulsion amplifies rounding, so a few paths drift further.
"""

from __future__ import annotations

import numpy as np
import pytest

from apfnav import ScenarioBatch, builtin, simulate_batch
from apfnav.engine.simulate import to_arrays
from apfnav.physics import kernel

PAPER = [
    builtin(name).with_overrides(method=method, side=side)
    for name in ("paper-1", "paper-2")
    for method in ("classic", "perpendicular")
    for side in ("right", "left")
]


def test_paper_scenarios_in_float32_stay_within_the_bound() -> None:
    wide = simulate_batch(PAPER)
    narrow = simulate_batch(PAPER, dtype="float32")
    assert narrow.trajectories is not None and narrow.trajectories.dtype == np.float32
    for b in range(len(PAPER)):
        deviation = np.abs(narrow.trajectory(b) - wide.trajectory(b)).max()
        assert deviation <= 1e-4
        assert narrow.summary(b)["status"] == wide.summary(b)["status"]
        assert [r["reached_at"] for r in narrow.summary(b)["robots"]] == [
            r["reached_at"] for r in wide.summary(b)["robots"]
        ]
    # the SAROG trap is exact in float32 too: classic stays on the diagonal
    path = narrow.trajectory(0)[:, 0, :]
    np.testing.assert_array_equal(path[:, 0], path[:, 1])


def test_random_scenarios_in_float32_stay_within_the_bound() -> None:
    rng = np.random.default_rng(0)
    batch = ScenarioBatch.from_arrays(
        start=rng.uniform(0.0, 10.0, (200, 2, 2)),
        goal=[100.0, 100.0],
        obstacles=rng.uniform(20.0, 80.0, (200, 16, 2)),
        min_distance=2.0,
        max_step=2.0,
    )
    wide = simulate_batch(batch)
    narrow = simulate_batch(batch, dtype="float32")
    deviation = np.array(
        [np.abs(narrow.trajectory(b) - wide.trajectory(b)).max() for b in range(200)]
    )
    assert np.quantile(deviation, 0.9) <= 1e-4
    assert deviation.max() <= 0.1
    # and the metrics of float32 runs are evaluated on their own trajectories
    assert np.abs(narrow.metrics - wide.metrics)[:, 5].max() < 1.0  # path length


@pytest.mark.parametrize("index", [1, 3, 7])
def test_float32_batch_equals_the_float32_loop(index: int) -> None:
    scenario = PAPER[index]
    a = to_arrays(scenario)
    n_robots = a.robots.shape[0]
    # the precision of a run is that of its outputs; the tables stay float64
    trajectory = np.empty((a.iterations + 1, n_robots, 2), dtype=np.float32)
    force = np.empty((a.iterations, n_robots, 2), dtype=np.float32)
    kernel.run(a.robots, a.obstacles, a.scalars, trajectory, force)
    out = simulate_batch([PAPER[0], scenario], dtype="float32")
    np.testing.assert_array_equal(out.trajectory(1), trajectory, strict=True)
    np.testing.assert_array_equal(out.force(1), force, strict=True)
