"""The baseline laws of the literature: hand values, potentials, symmetry, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.physics import baselines
from apfnav.physics.baselines import (
    conic_quadratic_attraction,
    firas,
    random_direction,
    tangential,
)


def _grad(u, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.array(
        [
            (u(q + np.array([h, 0.0])) - u(q - np.array([h, 0.0]))) / (2 * h),
            (u(q + np.array([0.0, h])) - u(q - np.array([0.0, h]))) / (2 * h),
        ]
    )


@pytest.mark.parametrize("q", [[0.7, 0.2], [-1.1, 0.9], [0.3, -1.6]])
def test_firas_is_minus_the_gradient_of_its_potential(q: list[float]) -> None:
    q_o, eta, rho0, radius, d_s, eps = np.array([0.1, -0.2]), 0.5, 2.5, 0.2, 0.1, 1e-3

    def u(p: np.ndarray) -> float:
        d = math.dist(p, q_o) - radius
        rho = max(d - d_s, 0.0) + eps
        return 0.5 * eta * (1 / rho - 1 / rho0) ** 2 if d <= rho0 else 0.0

    f = firas(
        q, q_o, eta=eta, influence_radius=rho0, radius=radius, safety_distance=d_s, epsilon=eps
    )
    assert f == pytest.approx(-_grad(u, np.array(q)), rel=1e-6)


def test_firas_is_zero_beyond_its_reach_and_finite_inside_the_safety_distance() -> None:
    assert np.all(firas([3.01, 0.0], [0.0, 0.0], eta=1.0, influence_radius=3.0) == 0.0)
    inside = firas([0.05, 0.0], [0.0, 0.0], eta=1.0, influence_radius=3.0, safety_distance=0.1)
    assert inside[0] == pytest.approx((1 / 1e-3 - 1 / 3.0) / 1e-6) and inside[1] == 0.0
    assert np.all(firas([0.0, 0.0], [0.0, 0.0], eta=1.0, influence_radius=3.0) == 0.0)


@pytest.mark.parametrize("q", [[0.3, 0.4], [2.0, -5.0], [-0.1, 0.05]])
def test_conic_quadratic_is_minus_the_gradient_of_its_potential(q: list[float]) -> None:
    goal, k_a, d_star = np.array([0.5, -0.5]), 2.0, 1.5

    def u(p: np.ndarray) -> float:
        d = math.dist(p, goal)
        return k_a * d * d / (2 * d_star) if d <= d_star else k_a * (d - d_star / 2)

    f = conic_quadratic_attraction(q, goal, k_a=k_a, d_star=d_star)
    assert f == pytest.approx(-_grad(u, np.array(q)), rel=1e-6)
    assert np.all(conic_quadratic_attraction(goal, goal) == 0.0)


def test_tangential_is_perpendicular_to_the_repulsion_and_fades_to_its_reach() -> None:
    q_o = np.array([1.0, 2.0])
    rng = np.random.default_rng(4)
    q = q_o + rng.uniform(-3, 3, (200, 2))
    t = tangential(q, q_o, k_t=0.7, influence_radius=2.0, radius=0.1)
    d = np.hypot(*(q - q_o).T) - 0.1
    assert np.allclose(np.einsum("ij,ij->i", t, q - q_o), 0.0, atol=1e-12)
    expected = np.where(d <= 2.0, 0.7 * (1 - np.maximum(d, 0) / 2.0), 0.0)
    assert np.hypot(*t.T) == pytest.approx(expected, abs=1e-12)
    # mirror image: left is minus right
    left = tangential(q, q_o, k_t=0.7, side="left", influence_radius=2.0, radius=0.1)
    assert np.array_equal(left, -t)
    # infinite reach: constant magnitude
    far = tangential([100.0, 0.0], [0.0, 0.0], k_t=0.7)
    assert np.hypot(*far) == pytest.approx(0.7)


def test_random_direction_is_a_pure_uniform_function_of_seed_and_step() -> None:
    v = random_direction(123, np.arange(20000))
    assert np.allclose(np.hypot(v[:, 0], v[:, 1]), 1.0)
    assert np.abs(v.mean(axis=0)).max() < 0.02  # uniform angles average to 0
    angles = np.mod(np.arctan2(v[:, 1], v[:, 0]), 2 * np.pi)
    counts = np.histogram(angles, bins=8, range=(0, 2 * np.pi))[0]
    assert counts.min() > 0.9 * 2500 and counts.max() < 1.1 * 2500
    assert np.array_equal(random_direction(123, 5), v[5])
    assert not np.array_equal(random_direction(124, 5), v[5])
    # the plain-Python source gives the same numbers as the compiled law
    for k in (0, 1, 77, 10**6):
        assert baselines._random_unit_xy.py_func(2**32 - 1, k) == tuple(
            random_direction(2**32 - 1, k)
        )
    with pytest.raises(ValueError, match="non-negative"):
        random_direction(-1, 0)
