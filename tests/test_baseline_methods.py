"""The literature's baselines in the compiled loop: the same laws, batch equals single run."""

from __future__ import annotations

import numpy as np
import pytest

from apfnav import builtin, simulate, simulate_batch
from apfnav.bench.methods import configure
from apfnav.bench.suites import build_suite
from apfnav.engine.simulate import to_arrays
from apfnav.physics import kernel
from apfnav.physics.baselines import conic_quadratic_attraction, firas, tangential
from apfnav.physics.laws import attraction, obstacle_force

BASELINES = ("tangential", "khatib", "random-escape")


def _scene(**baseline: object):
    s = builtin("paper-1").with_overrides(
        forces={"k_r": 100.0, "influence_radius": 30.0, "safety_distance": 1.0},
        baseline=baseline,
    )
    return s


def _force(s, q) -> np.ndarray:
    a = to_arrays(s)
    return np.array(kernel.robot_force(0, np.array([q]), a.robots, a.obstacles, a.scalars))


def test_the_tangential_law_in_the_loop_is_the_baseline_law() -> None:
    s = _scene(law="tangential", tangential_gain=0.4).with_overrides(method="perpendicular")
    q = np.array([22.0, 27.5])
    expected = attraction(q, s.goal.position, k_a=1.0)
    for o in s.obstacles:
        kw = {"safety_distance": 1.0, "influence_radius": 30.0}
        expected = expected + obstacle_force(q, o.position, k_r=100.0, epsilon=1e-3, **kw)
        expected = expected + tangential(q, o.position, k_t=0.4, side="right", **kw)
    assert _force(s, q) == pytest.approx(expected, rel=1e-13)


def test_the_khatib_law_in_the_loop_is_the_baseline_law() -> None:
    s = _scene(law="khatib", quadratic_radius=4.0).with_overrides(method="classic")
    for q in (np.array([22.0, 27.5]), np.array([98.0, 99.0])):
        expected = conic_quadratic_attraction(q, s.goal.position, k_a=1.0, d_star=4.0)
        for o in s.obstacles:
            expected = expected + firas(
                q, o.position, eta=100.0, influence_radius=30.0, safety_distance=1.0
            )
        assert _force(s, q) == pytest.approx(expected, rel=1e-13)


def test_the_paper_law_is_unchanged_by_the_default_baseline() -> None:
    s = builtin("paper-1")
    assert s.baseline.law == "paper" and s.baseline.random_steps == 0
    assert simulate(s).leader.reached_at == 64
    assert simulate(s, method="classic").status == "stalled"


def test_random_escape_leaves_the_sarog_stall_reproducibly() -> None:
    (case,) = [c for c in build_suite("sarog") if c.case == "h045-paper-n1-solo"]
    classic = simulate(configure("classic", case))
    assert classic.status == "stalled"
    assert np.all(classic.trajectory[:, 0, 0] == classic.trajectory[:, 0, 1])  # on the line
    s = configure("random-escape", case)
    a, b = simulate(s), simulate(s)
    assert np.array_equal(a.trajectory, b.trajectory)  # seeded: the same path
    off = np.flatnonzero(a.trajectory[:, 0, 0] != a.trajectory[:, 0, 1])
    assert off.size and off[0] > s.detection.stall_window  # it left the line after stalling
    other = simulate(s.with_overrides(baseline={**s.baseline.model_dump(), "seed": 1}))
    assert not np.array_equal(other.trajectory, a.trajectory)
    # the recorded force is what moved it: q(k+1) = q(k) + dt F(k)
    step = a.trajectory[1:, 0] - a.trajectory[:-1, 0]
    assert step == pytest.approx(s.dt * a.force[:, 0], abs=1e-12)


@pytest.mark.parametrize("method", BASELINES)
def test_a_baseline_in_a_batch_equals_it_alone(method: str) -> None:
    cases = build_suite("gnron")[:6] + build_suite("peers")
    scenarios = [configure(method, c) for c in cases]
    out = simulate_batch(scenarios)
    for b, s in enumerate(scenarios):
        alone = simulate(s)
        assert np.array_equal(out.trajectory(b), alone.trajectory)
        assert np.array_equal(out.metrics_of(b), alone.metrics, equal_nan=True)


def test_a_follower_at_its_target_never_takes_random_steps() -> None:
    from apfnav.world.scenario import parse_scenario

    s = parse_scenario(
        {
            "name": "rest",
            "iterations": 60,
            "goal": {"position": [0.0, 0.5]},
            "robots": [
                {"name": "l", "role": "leader", "start": [0.0, 0.0]},
                {
                    "name": "f",
                    "role": "follower",
                    "follows": "l",
                    "start": [1.0, 0.0],
                    "min_distance": 1.5,
                },
            ],
            "baseline": {"random_steps": 20, "seed": 5},
        }
    )
    r = simulate(s)
    assert np.all(r.trajectory[:, 1] == [1.0, 0.0])  # at rest at its target, all along
    assert r.robots[1].status == "reached" and r.status == "reached"
