"""apfnav.Navigator: the loop one step at a time, closed through the loop's own update.

The closed loop (each command fed back: ``q + dt·velocity`` for a holonomic robot, the exact
arc of ``(v, omega)`` for a unicycle) must give ``simulate``'s trajectory and forces to the
last bit, on every built-in scenario and on seeded random ones (discs, polygons, moving discs,
followers with offsets, unicycles; the escape and guide methods).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import apfnav
from apfnav import BUILTIN, builtin, simulate, with_method
from apfnav.engine.messages import LaserScan, Odometry, Quaternion, Time
from apfnav.engine.navigator import Command, Navigator
from apfnav.engine.scenario_tables import to_arrays
from apfnav.physics.escape import MODE, PLACE
from apfnav.physics.unicycle import arc_step
from apfnav.world.scenario import Scenario, ScenarioError, parse_scenario

METHODS = ("auto", "auto-gated", "apfnav-local", "apfnav-follow", "apfnav-guide", "random-escape")


def _update(c: Command, q: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """apfnav's own update of a command: q + dt·velocity, or the unicycle's arc."""
    nq = q + c.dt * c.velocity
    off = np.flatnonzero(~c.unicycle & np.any(nq != q + c.step, axis=1))
    # dt·velocity differs from the loop's step only where max_step limits it, by an ulp
    assert np.allclose(c.dt * c.velocity[off], c.step[off], rtol=4e-16, atol=0.0)
    nq[off] = q[off] + c.step[off]
    nh = h.copy()
    for i in np.flatnonzero(c.unicycle):
        x, y, th = arc_step(q[i, 0], q[i, 1], h[i], c.v[i], c.omega[i], c.dt)
        nq[i] = (x, y)
        nh[i] = th
    return nq, nh


def _closed_loop(scenario: Scenario, steps: int | None = None) -> tuple[Any, ...]:
    nav = Navigator(scenario)
    uni = nav._unicycle
    q = np.array([r.start for r in scenario.robots], dtype=np.float64)
    h = to_arrays(scenario).robots["heading"].copy()  # the initial headings, as resolved
    traj, force, commands = [q], [], []
    for _ in range(scenario.iterations if steps is None else steps):
        c = nav.step(q, headings=np.where(uni, h, np.nan))
        commands.append(c)
        force.append(c.force)
        q, h = _update(c, q, h)
        traj.append(q)
    return np.array(traj), np.array(force), commands


def _assert_same(scenario: Scenario) -> list[Command]:
    r = simulate(scenario)
    n = r.force.shape[0]
    traj, force, commands = _closed_loop(scenario, n)
    assert np.array_equal(traj, r.trajectory), scenario.name
    assert np.array_equal(force, r.force), scenario.name
    return commands


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_closed_loop_equals_simulate_on_every_builtin(name: str) -> None:
    commands = _assert_same(builtin(name))
    c = commands[-1]
    assert c.velocity.shape == (len(builtin(name).robots), 2)
    # a unicycle's (v, omega) are the loop's: within its limits; NaN for a holonomic robot
    for r, robot in enumerate(builtin(name).robots):
        vs = np.array([cm.v[r] for cm in commands])
        if robot.kinematics == "unicycle":
            assert (vs >= 0).all() and (vs <= robot.max_speed).all()
        else:
            assert np.isnan(vs).all()


def test_the_public_name_and_the_paper_reaching_at_64() -> None:
    assert apfnav.Navigator is Navigator
    _t, _f, commands = _closed_loop(builtin("paper-1"))
    held = [c.k for c in commands if c.held[0]]
    assert held[0] == 64  # the paper's reached_at, as simulate reports it
    assert np.array_equal(commands[70].velocity, [[0.0, 0.0]])


@pytest.mark.parametrize("method", METHODS)
def test_closed_loop_with_the_methods_beyond_the_paper(method: str) -> None:
    for name in ("paper-1", "paper-2", "moving-crossing", "polygon-corridor"):
        _assert_same(with_method(builtin(name), method))


def _random_scenario(rng: np.random.Generator, n: int) -> dict[str, Any]:
    goal = [float(rng.uniform(15, 30)), float(rng.uniform(-5, 5))]
    uni = bool(rng.random() < 0.4)
    leader: dict[str, Any] = {"name": "leader", "role": "leader", "start": [0.0, 0.0]}
    if uni:
        leader |= {"kinematics": "unicycle", "max_speed": float(rng.uniform(0.5, 1.5)),
                   "max_turn_rate": float(rng.uniform(0.3, 1.0))}  # fmt: skip
        if rng.random() < 0.5:
            leader["max_accel"] = float(rng.uniform(0.2, 1.0))
    elif rng.random() < 0.5:
        leader["max_step"] = float(rng.uniform(0.3, 1.0))
    robots = [leader]
    for f in range(int(rng.integers(0, 3))):
        follower: dict[str, Any] = {
            "name": f"f{f}", "role": "follower", "follows": "leader",
            "start": [float(-2.0 - 2 * f), float(rng.uniform(-3, 3))],
            "min_distance": float(rng.uniform(0.5, 2.0)),
        }  # fmt: skip
        if rng.random() < 0.3:
            follower["offset"] = [-2.0, float(rng.choice([-2.0, 2.0]))]
        if rng.random() < 0.3:
            follower |= {"kinematics": "unicycle", "max_speed": 1.0, "max_turn_rate": 0.6}
        elif rng.random() < 0.5:
            follower["max_step"] = 0.8
        robots.append(follower)
    obstacles: list[dict[str, Any]] = []
    for _ in range(int(rng.integers(0, 7))):
        obstacles.append({"position": [float(rng.uniform(4, goal[0] - 3)),
                                       float(rng.uniform(-4, 4))],
                          "radius": float(rng.uniform(0.0, 1.0))})  # fmt: skip
    if rng.random() < 0.3:
        x = float(rng.uniform(6, 12))
        obstacles.append({"vertices": [[x, -1.0], [x + 2, -1.0], [x + 2, 1.5], [x, 1.5]]})
    if rng.random() < 0.3:
        obstacles.append({"position": [float(rng.uniform(8, 14)), -8.0], "radius": 0.8,
                          "velocity": [0.0, float(rng.uniform(0.3, 1.0))]})  # fmt: skip
    forces: dict[str, Any] = {"k_r": float(rng.uniform(0.5, 50)), "safety_distance": 0.1}
    if rng.random() < 0.5:
        forces["influence_radius"] = float(rng.uniform(2, 6))
    return {
        "name": f"random-{n}",
        "iterations": int(rng.integers(30, 90)),
        "dt": float(rng.choice([1.0, 0.5, 0.3, 0.1])),
        "method": "perpendicular",
        "side": str(rng.choice(["right", "left", "auto"])),
        "forces": forces,
        "goal": {"position": goal, "tolerance": 1.0},
        "robots": robots,
        "obstacles": obstacles,
    }


def test_closed_loop_equals_simulate_on_random_scenarios() -> None:
    rng = np.random.default_rng(25)
    ran = 0
    kinds: set[str] = set()
    for n in range(300):
        doc = _random_scenario(rng, n)
        try:
            scenario = parse_scenario(doc, source="random")
            method = str(rng.choice(("perpendicular", *METHODS)))
            if method != "perpendicular":
                scenario = with_method(scenario, method)
        except ScenarioError:
            continue  # a random draw the model refuses (a start inside an obstacle, ...)
        commands = _assert_same(scenario)
        ran += 1
        kinds.add(method)
        if any(c.state[0, MODE] != 0 for c in commands):
            kinds.add("escaped")
        if any(c.state[0, PLACE] > 0 for c in commands):
            kinds.add("guided")
    assert ran >= 250
    assert {"escaped", "guided", *METHODS} <= kinds


def test_reset_starts_over_and_history_grows_past_its_first_capacity() -> None:
    s = with_method(builtin("paper-2"), "apfnav-follow")  # 300 iterations: the buffers grow
    traj, force, _c = _closed_loop(s)
    nav = Navigator(s)
    q = traj[0]
    for _ in range(10):
        q, _h = nav.step(q).apply(q)
    nav.reset()
    assert nav.k == 0
    for k in range(s.iterations):
        c = nav.step(traj[k])
        assert np.array_equal(c.force, force[k])


def test_moving_discs_beyond_the_scenario_s_iterations() -> None:
    s = builtin("moving-crossing").with_overrides(iterations=30)
    longer = s.with_overrides(iterations=200)
    traj, force, _c = _closed_loop(s, 200)  # tracks extended past iteration 30
    r = simulate(longer)
    assert np.array_equal(traj, r.trajectory) and np.array_equal(force, r.force)


def test_observed_discs_replace_the_scenario_s() -> None:
    s = builtin("paper-2")
    moved = [(o.position[0] + 0.5, o.position[1] - 0.3) for o in s.obstacles]
    doc = s.parameters()
    for o, p in zip(doc["obstacles"], moved, strict=True):
        o["position"] = list(p)
    other = parse_scenario(doc)
    r = simulate(other)
    nav = Navigator(s)
    for k in range(r.force.shape[0]):
        c = nav.step(r.trajectory[k], obstacles=moved)
        assert np.array_equal(c.force, r.force[k])
    nav3 = Navigator(s)
    rows = [(x, y, o.radius) for (x, y), o in zip(moved, s.obstacles, strict=True)]
    assert np.array_equal(nav3.step(r.trajectory[0], obstacles=rows).force, r.force[0])
    with pytest.raises(ValueError, match="obstacles: shape"):
        nav3.step(r.trajectory[1], obstacles=[(1.0, 2.0)])


def test_bad_shapes_and_time_going_back_are_value_errors() -> None:
    nav = Navigator(builtin("paper-2"))
    with pytest.raises(ValueError, match=r"positions: shape \(1, 2\), expected \(2, 2\)"):
        nav.step([[0.0, 0.0]])
    nav.step([[0.0, 0.0], [10.0, 10.0]], t=5.0)
    assert nav.k == 6
    with pytest.raises(ValueError, match="not later than the last step"):
        nav.step([[0.0, 0.0], [10.0, 10.0]], t=2.0)
    with pytest.raises(ValueError, match="headings: shape"):
        nav.step([[0.0, 0.0], [10.0, 10.0]], headings=[0.0])


def test_a_skipped_time_is_a_standstill_for_the_methods() -> None:
    # t jumps to iteration 40: the rows skipped hold the robot where it is now, so the stall
    # of the random escape's window is seen at once (k = 40 >= its window)
    s = with_method(builtin("paper-1"), "random-escape")
    nav = Navigator(s)
    c = nav.step([[5.0, 5.0]], t=40 * s.dt)
    assert c.k == 40 and c.state[0, 4] > 0  # the escape's steps under way
    fresh = Navigator(s).step([[5.0, 5.0]])
    assert not np.array_equal(c.force, fresh.force)


def test_odometry_and_twists_round_trip_a_unicycle_pair() -> None:
    s = builtin("unicycle-pair")
    r = simulate(s)
    nav = Navigator(s)
    q = r.trajectory[0].copy()
    h = r.heading[0].copy()
    v = np.zeros(2)
    for k in range(r.force.shape[0]):
        odoms = [Odometry.from_state(q[i, 0], q[i, 1], h[i], vx=v[i], t=k * s.dt)
                 for i in range(2)]  # fmt: skip
        c = nav.step_odometry(odoms)
        twists = c.to_twists()
        v = np.array([t.linear.x for t in twists])
        w = np.array([t.angular.z for t in twists])
        assert np.array_equal(v, c.v) and np.array_equal(w, c.omega)
        assert all(t.linear.y == 0.0 and t.angular.x == 0.0 for t in twists)
        for i in range(2):
            x, y, th = arc_step(q[i, 0], q[i, 1], h[i], v[i], w[i], s.dt)
            q[i] = (x, y)
            h[i] = th
    # the yaw through a quaternion is within rounding of the heading: the run stays close
    assert np.abs(q - r.trajectory[-1]).max() < 1e-6
    assert nav.step_odometry(odoms).held[0]


def test_a_holonomic_twist_in_the_body_frame() -> None:
    nav = Navigator(builtin("paper-1"))
    c = nav.step([[0.0, 0.0]], headings=[math.pi / 2])
    (world,) = c.to_twists("world")
    (body,) = c.to_twists()
    assert (world.linear.x, world.linear.y) == tuple(c.velocity[0])
    # facing +y, a velocity (vx, vy) is vy forward and -vx to the left
    assert body.linear.x == pytest.approx(c.velocity[0, 1], abs=1e-12)
    assert body.linear.y == pytest.approx(-c.velocity[0, 0], abs=1e-12)
    with pytest.raises(ValueError, match="frame must be"):
        c.to_twists("map")  # type: ignore[arg-type]


def test_message_fields_mirror_ros() -> None:
    o = Odometry()
    assert o.pose.pose.position.x == 0.0 and o.pose.pose.orientation.w == 1.0
    assert len(o.pose.covariance) == 36 and o.twist.twist.angular.z == 0.0
    assert Quaternion.from_yaw(2.5).yaw() == pytest.approx(2.5, abs=1e-15)
    assert Time.from_seconds(3.25) == Time(sec=3, nanosec=250_000_000)
    scan = LaserScan(angle_min=-math.pi / 2, angle_max=math.pi / 2,
                     angle_increment=math.pi / 2, range_min=0.1, range_max=10.0,
                     ranges=[1.0, math.inf, 2.0])  # fmt: skip
    assert np.allclose(scan.points(), [[0.0, -1.0], [0.0, 2.0]], atol=1e-15)
    fields = set(LaserScan.__dataclass_fields__)
    assert fields == {
        "header", "angle_min", "angle_max", "angle_increment", "time_increment", "scan_time",
        "range_min", "range_max", "ranges", "intensities",
    }  # fmt: skip
