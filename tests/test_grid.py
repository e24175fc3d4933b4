"""The spatial index (uniform grid) gives the same result as all pairs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.physics import kernel
from apfnav.physics.grid import LANES, obstacle_layout
from apfnav.physics.laws import attraction, obstacle_force
from apfnav.physics.structs import DISC, ROBOT, SCALARS, Obstacles, table

World = tuple[np.ndarray, Obstacles, np.ndarray, int]


def _run(world: World, spatial_index: int) -> tuple[np.ndarray, np.ndarray]:
    robots, obstacles, scalars, n = world
    sc = scalars.copy()
    sc["spatial_index"] = spatial_index
    trajectory = np.empty((n + 1, robots.shape[0], 2))
    force = np.empty((n, robots.shape[0], 2))
    kernel.run(robots, obstacles, sc, trajectory, force)
    return trajectory, force


def _discs(centre: np.ndarray, radius: np.ndarray) -> np.ndarray:
    return table(DISC, centre.shape[0], centre=centre, radius=radius)


def _scalars(**fields: object) -> np.ndarray:
    return table(SCALARS, 1, **fields)


def _scenario(rng: np.random.Generator, n_obstacles: int, influence: float, spread: float) -> World:
    n_robots = int(rng.integers(1, 4))
    start = rng.uniform(-spread, spread, (n_robots, 2))
    target = np.arange(-1, n_robots - 1, dtype=np.int64)  # a chain behind the leader
    obstacles = rng.uniform(-spread, spread, (n_obstacles, 2))
    radius = np.where(rng.random(n_obstacles) < 0.5, 0.0, rng.uniform(0.0, 1.5, n_obstacles))
    scalars = _scalars(
        goal=tuple(rng.uniform(-spread, spread, 2)),
        tolerance=1.0,
        k_r=float(rng.uniform(0.5, 20.0)),
        safety_distance=float(rng.choice([0.0, 0.3])),
        epsilon=1e-2,
        influence_radius=influence,
        side=int(rng.choice([-1, 0, 1])),
        dt=0.5,
    )
    robots = table(
        ROBOT, n_robots, start=start, target=target, k_a=1.0, min_distance=1.0, max_step=2.0
    )
    return robots, Obstacles(_discs(obstacles, radius)), scalars, int(rng.integers(20, 60))


@pytest.mark.parametrize("seed", range(24))
def test_grid_equals_all_pairs(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n_obstacles = int(rng.choice([2, 70, 300, 1500]))
    influence = float(rng.choice([0.5, 3.0, 12.0]))
    spread = float(rng.choice([5.0, 40.0, 200.0]))
    args = _scenario(rng, n_obstacles, influence, spread)
    grid = _run(args, 1)
    pairs = _run(args, 0)
    np.testing.assert_array_equal(grid[0], pairs[0])
    np.testing.assert_array_equal(grid[1], pairs[1])
    assert np.all(np.isfinite(grid[0]))


def test_obstacles_exactly_at_the_influence_radius_are_found() -> None:
    # Obstacles at boundary distance exactly `influence` (they act: d == influence still
    # acts), in every direction around a robot placed on cell boundaries of the grid.
    influence = 2.0
    angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    rng = np.random.default_rng(3)
    far = rng.uniform(-100.0, 100.0, (400, 2))
    radius_ring = np.full(16, 0.5)
    for centre in ([0.0, 0.0], [2.5, 2.5], [-97.5, 5.0]):
        q = np.array([centre])
        near = q + ring * (influence + radius_ring[:, None])
        obstacles = np.concatenate([far, near])
        radius = np.concatenate([np.zeros(400), radius_ring])
        discs = _discs(obstacles, radius)
        layout = obstacle_layout(discs, influence, 0.0)
        assert layout[2][4] * layout[2][5] > 1  # a real grid, not one cell
        scalars = _scalars(
            goal=(1000.0, 0.0),
            tolerance=1.0,
            k_r=1.0,
            safety_distance=0.0,
            epsilon=1e-2,
            influence_radius=influence,
            side=1,
            dt=1.0,
            spatial_index=1,
        )
        robots = table(ROBOT, 1, start=q, target=-1)
        with_grid = kernel.robot_force(0, q, robots, Obstacles(discs), scalars)
        scalars["spatial_index"] = 0
        without = kernel.robot_force(0, q, robots, Obstacles(discs), scalars)
        assert with_grid == without
        # and the ring does act: the force differs from the attraction alone
        assert not np.allclose(with_grid, attraction(q[0], [1000.0, 0.0]))


def test_force_sum_matches_exact_sum_in_scenario_order() -> None:
    # The kernel sums in grid-cell, lane order; against the exactly rounded sum (fsum) of
    # the same law in the scenario's order it stays within 1e-12 of the sum of magnitudes.
    rng = np.random.default_rng(11)
    for influence in (math.inf, 5.0, 30.0):
        obstacles = rng.uniform(-50.0, 50.0, (2000, 2))
        radius = rng.uniform(0.0, 1.0, 2000)
        q = rng.uniform(-40.0, 40.0, 2)
        scalars = _scalars(
            goal=(60.0, 60.0),
            tolerance=1.0,
            k_r=3.0,
            safety_distance=0.0,
            epsilon=1e-3,
            influence_radius=influence,
            side=-1,
            dt=1.0,
        )
        fx, fy = kernel.robot_force(
            0,
            q[None, :],
            table(ROBOT, 1, start=q, target=-1),
            Obstacles(_discs(obstacles, radius)),
            scalars,
        )
        terms = obstacle_force(
            q, obstacles, k_r=3.0, side="left", radius=radius, influence_radius=influence
        )
        terms = np.concatenate([attraction(q, [60.0, 60.0])[None, :], terms])
        scale = np.abs(terms).sum(axis=0)
        assert abs(fx - math.fsum(terms[:, 0])) <= 1e-12 * scale[0]
        assert abs(fy - math.fsum(terms[:, 1])) <= 1e-12 * scale[1]


def test_layout_holds_every_obstacle_once_in_stable_cell_order() -> None:
    rng = np.random.default_rng(5)
    obstacles = rng.uniform(0.0, 30.0, (500, 2))
    radius = rng.uniform(0.0, 0.5, 500)
    work, cells, grid = obstacle_layout(_discs(obstacles, radius), 1.0, 0.0)
    nx, ny = int(grid[4]), int(grid[5])
    assert nx * ny > 1 and cells.shape == (nx * ny + 1,)
    assert cells[0] == 0 and cells[-1] == 500 and np.all(np.diff(cells) >= 0)
    # padded to the lane width with zeros
    assert work.shape[1] % LANES == 0 and np.all(work[:3, 500:] == 0.0)
    placed = {(x, y, r) for x, y, r in work[:3, :500].T}
    assert placed == {(x, y, r) for (x, y), r in zip(obstacles, radius, strict=True)}
    h = 1.0 / grid[2]
    assert h >= grid[3] == 1.0 + radius.max()
    for c in range(nx * ny):
        xs = work[0, cells[c] : cells[c + 1]]
        ys = work[1, cells[c] : cells[c + 1]]
        assert np.all(np.floor((xs - grid[0]) * grid[2]).clip(max=nx - 1) == c % nx)
        assert np.all(np.floor((ys - grid[1]) * grid[2]).clip(max=ny - 1) == c // nx)
        # stable: within a cell, the scenario's order
        original = [int(np.flatnonzero(obstacles[:, 0] == x)[0]) for x in xs]
        assert original == sorted(original)


def test_no_grid_without_a_finite_radius_or_for_degenerate_layouts() -> None:
    obstacles = np.array([[1.0, 1.0], [5.0, 5.0], [9.0, 1.0]])
    work, cells, grid = obstacle_layout(_discs(obstacles, np.zeros(3)), math.inf, 0.0)
    assert cells.tolist() == [0, 3] and grid[4] == grid[5] == 1.0
    np.testing.assert_array_equal(work[:2, :3], obstacles.T)  # the scenario's order
    same_point = np.full((5, 2), 2.0)
    _, cells, grid = obstacle_layout(_discs(same_point, np.zeros(5)), 1.0, 0.0)
    assert cells.tolist() == [0, 5]
    line = np.stack([np.arange(100.0), np.zeros(100)], axis=1)  # zero height: cells in x only
    _, cells, grid = obstacle_layout(_discs(line, np.zeros(100)), 1.0, 0.0)
    assert grid[5] == 1.0 and 1 < grid[4] <= 100


@pytest.mark.parametrize("seed", [0, 1])
def test_step_and_robot_force_are_the_loop_of_run(seed: int) -> None:
    # The public one-step functions build the same layout and run the same compiled step.
    rng = np.random.default_rng(seed)
    world = _scenario(rng, 200, 4.0, 20.0)
    robots, obstacles, scalars, n = world
    trajectory, force = _run(world, -1)
    positions = robots["start"].copy()
    held = np.zeros(robots.shape[0], dtype=bool)
    for k in range(n):
        new = np.empty_like(positions)
        f = np.empty_like(positions)
        if not held.any():
            for i in range(robots.shape[0]):
                fx, fy = kernel.robot_force(i, positions, robots, obstacles, scalars)
                assert (fx, fy) == (force[k, i, 0], force[k, i, 1]) or held.any()
        kernel.step(positions, held, robots, obstacles, scalars, new, f)
        np.testing.assert_array_equal(new, trajectory[k + 1])
        np.testing.assert_array_equal(f, force[k])
        positions = new
