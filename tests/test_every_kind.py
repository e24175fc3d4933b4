"""Every per-obstacle option means the same on every obstacle kind (issue 21, items 2, 6, 9).

The side, the gate, goal scaling, the escape rules and the baseline laws act on polygons and
moving discs exactly as on discs: each kind gives its nearest source point and radius, and the
options are written once over them (``physics/force.py``, ``_steered_xy``). The public
``apfnav.laws.total_force`` is the time loop's own composition, bit for bit.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from apfnav import Scenario, builtin, laws, parse_scenario, simulate
from apfnav.bench.cases import Case
from apfnav.bench.methods import METHODS, configure
from apfnav.cli import main
from apfnav.world.registry import BUILTIN

SHAPED = ("polygon-corridor", "moving-crossing")


def _case(s: Scenario) -> Case:
    return Case(suite="kinds", case=s.name, seed=0, scenario=s)


# --------------------------------------------------------------------------------------------
# item 2: no method silently becomes perpendicular-right on polygons and moving discs
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", SHAPED)
@pytest.mark.parametrize("method", [m for m in METHODS if m != "perpendicular-right"])
def test_every_method_differs_from_perpendicular_right_on_shapes(name: str, method: str) -> None:
    case = _case(builtin(name))
    right = simulate(configure("perpendicular-right", case))
    mine = simulate(configure(method, case))
    n = min(right.trajectory.shape[0], mine.trajectory.shape[0])
    assert not np.array_equal(mine.trajectory[:n], right.trajectory[:n]), method


def _only_shapes(name: str) -> Scenario:
    # the built-in with its discs removed: what remains are polygons or moving discs only
    data = builtin(name).parameters()
    data["obstacles"] = [
        o for o in data["obstacles"] if o.get("vertices") or o.get("velocity") or o.get("waypoints")
    ]
    assert data["obstacles"]
    return parse_scenario(data)


@pytest.mark.parametrize("name", SHAPED)
@pytest.mark.parametrize(
    "override",
    [
        {"side": "auto"},
        {"side": "left"},
        {"gate": "aligned"},
        {"goal_scaling": True},
        {"baseline": {"law": "tangential", "tangential_gain": 0.5}},
        {"method": "classic", "baseline": {"law": "khatib", "quadratic_radius": 2.0}},
    ],
    ids=["auto", "left", "gate", "goal-scaling", "tangential", "khatib"],
)
def test_each_option_acts_on_polygons_and_moving_discs(name: str, override: Any) -> None:
    # with no disc in the scene, the option can only act through the other kinds
    s = _only_shapes(name)
    plain = simulate(s.with_overrides(side="right"))
    changed = simulate(s.with_overrides(**{"side": "right", **override}))
    n = min(plain.trajectory.shape[0], changed.trajectory.shape[0])
    assert not np.array_equal(changed.trajectory[:n], plain.trajectory[:n])


def _u_trap(**fields: Any) -> Scenario:
    # a U of polygon walls open toward the robot, across the straight way to the goal
    return parse_scenario(
        {
            "name": "polygon-u",
            "iterations": 1500,
            "dt": 1.0,
            "method": "perpendicular",
            "side": "right",
            "forces": {"k_r": 0.5, "influence_radius": 2.0},
            "goal": {"position": [30.0, 0.0], "tolerance": 1.0},
            "robots": [{"name": "r", "role": "leader", "start": [0.0, 0.0], "max_step": 0.3}],
            "obstacles": [
                {"vertices": [[14.0, -6.0], [16.0, -6.0], [16.0, 6.0], [14.0, 6.0]]},
                {"vertices": [[6.0, 6.0], [16.0, 6.0], [16.0, 7.0], [6.0, 7.0]]},
                {"vertices": [[6.0, -7.0], [16.0, -7.0], [16.0, -6.0], [6.0, -6.0]]},
            ],
            **fields,
        }
    )


def test_the_escape_acts_on_polygon_walls() -> None:
    # the escape's trigger and its boundary following act on walls: the follow rule leaves a
    # polygon U that no fixed-side field leaves
    right = simulate(_u_trap())
    follow = simulate(_u_trap(side="auto", gate="aligned", goal_scaling=True, escape="follow"))
    assert right.status != "reached"
    assert follow.status == "reached"
    assert follow.robots[0].min_clearance > 0.0


# --------------------------------------------------------------------------------------------
# item 9: total_force is Result.force, bit for bit
# --------------------------------------------------------------------------------------------
MEMORYLESS: list[dict[str, Any]] = [
    {},
    {"side": "auto"},
    {"side": "auto", "gate": "aligned"},
    {"goal_scaling": True},
    {"baseline": {"law": "tangential", "tangential_gain": 0.5}},
    {"method": "classic", "baseline": {"law": "khatib", "quadratic_radius": 2.0}},
]


def _with_radius(s: Scenario, radius: float) -> Scenario:
    robots = s.parameters()["robots"]
    for r in robots:
        r["radius"] = radius
    return s.with_overrides(robots=robots)


@pytest.mark.parametrize("name", sorted(BUILTIN))
@pytest.mark.parametrize("radius", [None, 0.3])
def test_total_force_is_the_recorded_force(name: str, radius: float | None) -> None:
    base = builtin(name) if radius is None else _with_radius(builtin(name), radius)
    for override in MEMORYLESS:
        s = base.with_overrides(**override)
        r = simulate(s)
        checked = 0
        for k in range(0, r.iterations, max(1, r.iterations // 12)):
            for i in range(len(s.robots)):
                if r.robots[i].reached_at is not None and k >= r.robots[i].reached_at:
                    continue  # a held robot's recorded force is 0, not its field
                f = laws.total_force(s, r.trajectory[k], robot=i, step=k, headings=r.heading[k])
                assert np.array_equal(f, r.force[k, i]), (override, k, i)
                checked += 1
        assert checked >= 5


def test_total_force_over_points_is_each_point_alone() -> None:
    s = builtin("moving-crossing")
    r = simulate(s)
    pts = np.array([[[5.0, 1.0], [20.0, -14.0]], [[29.0, 10.0], [40.0, 0.5]]])
    many = laws.total_force(s, r.trajectory[7], robot=0, step=7, points=pts)
    assert many.shape == (2, 2, 2)
    for a in range(2):
        for b in range(2):
            snap = r.trajectory[7].copy()
            snap[0] = pts[a, b]
            assert np.array_equal(many[a, b], laws.total_force(s, snap, robot=0, step=7))


def test_total_force_sees_moving_discs_at_the_step() -> None:
    s = builtin("moving-crossing")
    q = np.array([[20.0, -12.0]])  # near the constant-velocity disc's start (20, -15)
    early = laws.total_force(s, q, robot=0, step=0)
    late = laws.total_force(s, q, robot=0, step=30)
    assert not np.array_equal(early, late)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"positions": [[0.0, 0.0], [1.0, 1.0]]}, ValueError),  # paper-1 has one robot
        ({"positions": [[np.nan, 0.0]]}, ValueError),
        ({"positions": [[0.0, 0.0]], "step": -1}, ValueError),
        ({"positions": [[0.0, 0.0]], "step": 1.5}, TypeError),
        ({"positions": [[0.0, 0.0]], "robot": 3}, ValueError),
        ({"positions": [[0.0, 0.0]], "robot": "nobody"}, ValueError),
        ({"positions": [[0.0, 0.0]], "points": [1.0, 2.0, 3.0]}, ValueError),
    ],
)
def test_total_force_checks_its_arguments(kwargs: dict[str, Any], error: type) -> None:
    with pytest.raises(error):
        laws.total_force(builtin("paper-1"), **kwargs)


def test_the_field_figure_draws_the_simulation_force_with_a_radius() -> None:
    # the figure's force is total_force: a robot of radius 3 feels its disc's gap
    from apfnav.viz.field import force_field

    s = _with_radius(builtin("paper-1"), 3.0)
    q = np.array([25.0, 27.0])
    f = force_field(s, q, side="right")
    assert np.array_equal(f, laws.total_force(s, [q], robot=0, step=0))
    point = force_field(builtin("paper-1"), q, side="right")
    assert np.hypot(*(f - point)) > 0.1


@pytest.mark.parametrize("name", sorted(BUILTIN))
@pytest.mark.parametrize("side", ["right", "left", "auto"])
def test_cli_field_draws_every_builtin_with_every_side(name: str, side: str, tmp_path: Any) -> None:
    out = tmp_path / "f.png"
    assert main(["field", name, "--side", side, "--resolution", "15", "--out", str(out)]) == 0
    assert out.stat().st_size > 1000


# --------------------------------------------------------------------------------------------
# item 6: mirror symmetry with a finite influence radius
# --------------------------------------------------------------------------------------------
def _mirror_x(s: Scenario) -> Scenario:
    data = s.parameters()
    data["goal"]["position"][1] = -data["goal"]["position"][1]
    for r in data["robots"]:
        r["start"][1] = -r["start"][1]
    for o in data["obstacles"]:
        o["position"][1] = -o["position"][1]
    return parse_scenario(data)


def _forest(influence_radius: float) -> Scenario:
    rng = np.random.default_rng(6)
    obstacles = [
        {"position": [float(x), float(y)], "radius": 0.3}
        for x, y in zip(rng.uniform(3, 27, 40), rng.uniform(-6, 6, 40), strict=True)
    ]
    return parse_scenario(
        {
            "name": "forest",
            "iterations": 400,
            "side": "auto",
            "forces": {"k_r": 0.05, "influence_radius": influence_radius},
            "goal": {"position": [30.0, 0.3]},
            "robots": [{"name": "r", "role": "leader", "start": [0.0, -0.2], "max_step": 0.2}],
            "obstacles": obstacles,
        }
    )


def test_auto_side_mirrors_bit_for_bit_with_an_infinite_influence_radius() -> None:
    s = _forest(float("inf"))
    one = simulate(s)
    two = simulate(_mirror_x(s))
    assert one.iterations > 20
    assert np.array_equal(one.trajectory[..., 0], two.trajectory[..., 0])
    assert np.array_equal(one.trajectory[..., 1], -two.trajectory[..., 1])


def test_auto_side_mirrors_to_rounding_with_a_finite_influence_radius() -> None:
    # the claim as it holds (README, side = "auto"): with a finite influence radius the discs
    # are summed in the order of the grid's cells (so the spatial index never changes a
    # result), a mirror reorders them, and the mirrored path agrees to rounding, not bit for bit
    s = _forest(6.0)
    one = simulate(s)
    two = simulate(_mirror_x(s))
    assert one.status == two.status == "reached"
    assert one.iterations == two.iterations
    np.testing.assert_allclose(one.trajectory[..., 0], two.trajectory[..., 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(one.trajectory[..., 1], -two.trajectory[..., 1], rtol=0, atol=1e-9)
