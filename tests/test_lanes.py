"""The scenario-lane layout gives every scenario's results bit for bit, and runs what it should.

The batch engine steps blocks of same-shaped small scenarios side by side
(:mod:`apfnav.physics.lanes`); here every lane is compared with the kernel's own layout and
with :func:`apfnav.simulate`, in both precisions, for each thing a lane may differ by: sides,
methods, gains, step limits, robot and obstacle radii, held leaders, followers and follower
repulsion, finite influence radii (whose obstacle layout is sorted by grid cell), obstacle
counts that are not a multiple of the vector width, and blocks padded with copies.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav import Scenario, ScenarioBatch, builtin, parse_scenario, simulate, simulate_batch
from apfnav.engine import lane_blocks
from apfnav.physics.lanes import lane_eligible


def _shape_group(
    seed: int, n: int, n_robots: int, n_obstacles: int, **extra: object
) -> list[Scenario]:
    """``n`` scenarios of one shape, every number drawn afresh (a block of lanes)."""
    rng = np.random.default_rng(seed)
    out = []
    for b in range(n):
        influence = float(rng.choice([math.inf, rng.uniform(3.0, 12.0)]))
        obstacles = [
            {
                "position": [float(v) for v in rng.uniform(8.0, 40.0, 2)],
                "radius": float(rng.choice([0.0, rng.uniform(0.1, 1.0)])),
            }
            for _ in range(n_obstacles)
        ]
        robots = []
        for i in range(n_robots):
            robot: dict[str, object] = {
                "name": f"r{i}",
                "role": "leader" if i == 0 else "follower",
                "start": [float(v) for v in rng.uniform(-6.0, 4.0, 2)],
                "k_a": float(rng.uniform(0.5, 2.0)),
                "radius": float(rng.choice([0.0, 0.3])),
            }
            if i > 0:
                robot["follows"] = f"r{i - 1}"
                robot["min_distance"] = float(rng.uniform(0.5, 3.0))
            if rng.random() < 0.5:
                robot["max_step"] = float(rng.uniform(0.3, 1.5))
            robots.append(robot)
        # some goals near the start: those leaders reach it and hold
        goal = rng.uniform(0.0, 8.0, 2) if b % 3 == 0 else rng.uniform(45.0, 60.0, 2)
        data = {
            "name": f"lanes-{seed}-{b}",
            "iterations": 40,
            "method": str(rng.choice(["classic", "perpendicular"])),
            "side": str(rng.choice(["right", "left"])),
            "dt": float(rng.uniform(0.5, 1.5)),
            "forces": {
                "k_r": float(rng.uniform(1.0, 50.0)),
                "safety_distance": float(rng.choice([0.0, 0.2])),
                "epsilon": 1e-3,
                "influence_radius": influence,
            },
            "goal": {"position": [float(v) for v in goal], "tolerance": 2.0},
            "robots": robots,
            "obstacles": obstacles,
        } | extra
        try:
            out.append(parse_scenario(data, source=f"lanes-{seed}-{b}"))
        except Exception:  # a start drawn inside an obstacle: draw that scenario again
            continue
    return out


@pytest.fixture(scope="module")
def groups() -> list[Scenario]:
    out: list[Scenario] = []
    out += _shape_group(1, 37, 1, 3)  # the paper's sizes: 37 lanes, a block padded
    out += _shape_group(2, 20, 2, 16)
    out += _shape_group(3, 19, 3, 13, team={"follower_repulsion": True})
    out += _shape_group(4, 12, 2, 0)  # no obstacles at all
    out += _shape_group(5, 9, 4, 70)  # above the grid's threshold (never laned if finite)
    return out


def _laned(scenarios: list[Scenario], min_width: int) -> int:
    b = ScenarioBatch.from_scenarios(scenarios)
    which, _, widths = lane_blocks.plan(
        b.robots, b.robot_offsets, b.obstacle_offsets, b.scalars, 0, len(b), 2, min_width
    )
    assert int(widths.sum()) + which.shape[0] == len(b)
    return int(widths.sum())


@pytest.mark.parametrize("dtype", ["float64", "float32"])
@pytest.mark.parametrize("layout", ["auto", "scenarios"])
def test_lanes_equal_the_kernel_layout_bit_for_bit(
    groups: list[Scenario], dtype: str, layout: str
) -> None:
    laned = simulate_batch(groups, record="full", dtype=dtype, layout=layout)  # type: ignore[arg-type]
    plain = simulate_batch(groups, record="full", dtype=dtype, layout="obstacles")  # type: ignore[arg-type]
    for name in ("trajectories", "forces", "headings"):
        np.testing.assert_array_equal(getattr(laned, name), getattr(plain, name), strict=True)
    np.testing.assert_array_equal(laned.metrics, plain.metrics, strict=True)
    np.testing.assert_array_equal(laned.iterations_run, plain.iterations_run, strict=True)
    # most of the set really ran in lanes, and some leaders were held at the goal
    assert _laned(groups, lane_blocks.MIN_WIDTH if layout == "auto" else 1) >= 80
    assert sum(laned.status(b) == "reached" for b in range(len(groups))) >= 10


def test_lanes_equal_single_runs(groups: list[Scenario]) -> None:
    out = simulate_batch(groups, record="full")
    for b in range(0, len(groups), 5):
        single = simulate(groups[b])
        np.testing.assert_array_equal(out.trajectory(b), single.trajectory, strict=True)
        np.testing.assert_array_equal(out.force(b), single.force, strict=True)
        np.testing.assert_array_equal(out.result(b).metrics, single.metrics, strict=True)


@pytest.mark.parametrize("record", ["metrics", "every:6"])
def test_every_record_option_matches(groups: list[Scenario], record: str) -> None:
    laned = simulate_batch(groups, record=record, layout="scenarios")
    full = simulate_batch(groups, record="full", layout="obstacles")
    np.testing.assert_array_equal(laned.metrics, full.metrics, strict=True)
    if record.startswith("every"):
        for b in range(len(groups)):
            np.testing.assert_array_equal(laned.trajectory(b), full.trajectory(b)[::6])
            np.testing.assert_array_equal(laned.force(b), full.force(b)[::6])


def test_threads_and_chunks_do_not_change_lanes(groups: list[Scenario]) -> None:
    one = simulate_batch(groups, record="full", threads=1, chunk=23)
    two = simulate_batch(groups, record="full", threads=2)
    np.testing.assert_array_equal(one.trajectories, two.trajectories, strict=True)
    np.testing.assert_array_equal(one.metrics, two.metrics, strict=True)


def test_what_the_layout_admits() -> None:
    names = ["paper-1", "paper-2", "unicycle-pair", "polygon-corridor", "moving-crossing"]
    batch = ScenarioBatch.from_scenarios([builtin(n) for n in names])
    ok = lane_eligible(batch.robots, batch.robot_offsets, batch.obstacle_offsets, batch.scalars)
    assert ok.tolist() == [True, True, False, False, False]
    paper = builtin("paper-2")
    refused = [
        paper.with_overrides(side="auto"),
        paper.with_overrides(escape="switch"),
        paper.with_overrides(goal_scaling=True),
        paper.with_overrides(gate="aligned"),
        builtin("v-formation"),  # offsets
    ]
    for batch in (
        ScenarioBatch.from_scenarios(refused),
        ScenarioBatch.from_scenarios([paper], stop_at_stall=True),
    ):
        ok = lane_eligible(batch.robots, batch.robot_offsets, batch.obstacle_offsets, batch.scalars)
        assert not ok.any()


def test_plan_groups_one_shape_per_block(groups: list[Scenario]) -> None:
    b = ScenarioBatch.from_scenarios(groups)
    which, members, widths = lane_blocks.plan(
        b.robots, b.robot_offsets, b.obstacle_offsets, b.scalars, 0, len(b), 2
    )
    seen = np.concatenate([which] + [members[c, : widths[c]] for c in range(len(widths))])
    assert sorted(seen.tolist()) == list(range(len(b)))  # every scenario once
    for c in range(len(widths)):
        block = members[c, : widths[c]]
        assert lane_blocks.MIN_WIDTH // 2 <= widths[c] <= lane_blocks.MAX_WIDTH
        assert len({(int(b.n_robots[m]), int(b.n_obstacles[m])) for m in block}) == 1
        assert (members[c, widths[c] :] == block[0]).all()  # the padding copies the first
    # the 9 scenarios above the grid's threshold with a finite influence radius are not laned
    finite = [
        m
        for m in range(len(b))
        if b.n_obstacles[m] == 70 and math.isfinite(b.scalars["influence_radius"][m])
    ]
    assert finite and set(finite) <= set(which.tolist())


def test_a_bad_layout_is_refused(groups: list[Scenario]) -> None:
    with pytest.raises(ValueError, match="layout must be one of"):
        simulate_batch(groups[:2], layout="diagonal")  # type: ignore[arg-type]


@pytest.mark.parametrize("record", ["full", "every:5"])
def test_headings_are_kept_only_where_they_change(record: str) -> None:
    # item 8 of the second performance pass: a batch where no robot turns keeps no
    # headings, and heading(b) still gives a single run's (each robot's initial one)
    still = [builtin("paper-1"), builtin("paper-2")] * 5
    turning = [builtin("unicycle-pair"), builtin("v-formation"), builtin("paper-2")]
    stride = 1 if record == "full" else 5
    for scenarios, kept in ((still, False), (turning, True)):
        out = simulate_batch(scenarios, record=record)
        assert (out.headings is not None) == kept
        # a negative index counts from the end, kept or not
        np.testing.assert_array_equal(out.heading(-1), out.heading(len(scenarios) - 1))
        for b, scenario in enumerate(scenarios):
            single = simulate(scenario)
            np.testing.assert_array_equal(
                out.heading(b), single.heading[::stride].astype(np.float64), strict=True
            )
            np.testing.assert_array_equal(out.trajectory(b), single.trajectory[::stride])
    assert np.ptp(simulate(builtin("unicycle-pair")).heading[:, 0]) > 0.1  # it does turn


@pytest.mark.parametrize(
    ("n", "discs", "threads", "laned"),
    [
        (10, 300, 1, 0),  # 10 of 16 lanes its own: the kernel's layout
        (10, 300, 2, 0),  # 5 of 8, twice, in blocks of one vector
        (10, 16, 2, 10),  # few discs: in lanes, copies and all
        (16, 300, 1, 16),  # one full block
        (16, 300, 2, 16),  # two full blocks of one vector: 0.8 of their lanes
        (32, 300, 2, 32),  # two full blocks of 16
    ],
)
def test_groups_of_many_discs_mostly_copies_keep_the_kernel_layout(
    n: int, discs: int, threads: int, laned: int
) -> None:
    rng = np.random.default_rng(n + discs)
    b = ScenarioBatch.from_arrays(
        start=rng.uniform(0.0, 10.0, (n, 2, 2)),
        goal=[400.0, 400.0],
        obstacles=rng.uniform(15.0, 95.0, (n, discs, 2)),
        target=np.arange(-1, 1),
        influence_radius=math.inf,
        iterations=5,
    )
    tables = (b.robots, b.robot_offsets, b.obstacle_offsets, b.scalars, 0, n, threads)
    which, _, widths = lane_blocks.plan(*tables)
    assert (int(widths.sum()), which.shape[0]) == (laned, n - laned)
    # layout="scenarios" (no least fill): every group in blocks
    which, _, widths = lane_blocks.plan(*tables, lane_blocks.MIN_WIDTH, 0.0)
    assert (int(widths.sum()), which.shape[0]) == (n, 0)
    # and the layouts agree, bit for bit
    auto = simulate_batch(b, record="full", threads=threads)
    laned_out = simulate_batch(b, record="full", threads=threads, layout="scenarios")
    np.testing.assert_array_equal(auto.trajectories, laned_out.trajectories, strict=True)
    np.testing.assert_array_equal(auto.forces, laned_out.forces, strict=True)


def test_every_field_of_the_compiled_tables_is_listed_by_the_lanes() -> None:
    # an allow-list: each field read, admitted at some values, or unused (named once);
    # each obstacle table read, or required empty
    from apfnav.physics import lanes as physics_lanes
    from apfnav.physics import structs

    lists = (physics_lanes.LANE_READS, physics_lanes.LANE_ADMITS, physics_lanes.LANE_UNUSED)
    assert physics_lanes.lane_unlisted() == []
    for name, dtype in physics_lanes.LANE_TABLES.items():
        names = set(dtype.names or ())
        for listed in lists:
            assert set(listed[name]) <= names, (name, set(listed[name]) - names)
        seen = [f for listed in lists for f in listed[name]]
        assert len(seen) == len(set(seen)), name  # no field in two lists
    # every table of the compiled world is one the lanes list field by field, or an
    # obstacle table the lanes require empty
    kinds = structs.Obstacles._fields
    assert set(kinds) >= physics_lanes.LANE_OBSTACLES
    excluded = {
        structs.Obstacles._field_defaults[k].dtype
        for k in kinds
        if k not in physics_lanes.LANE_OBSTACLES
    }
    dtypes = {v for v in vars(structs).values() if isinstance(v, np.dtype) and v.names is not None}
    assert dtypes, "the structured tables of apfnav.physics.structs"
    for dtype in dtypes:
        assert dtype in physics_lanes.LANE_TABLES.values() or dtype in excluded, dtype.names
    for k in kinds:  # each obstacle table read by the lanes is listed field by field
        if k in physics_lanes.LANE_OBSTACLES:
            assert k in physics_lanes.LANE_TABLES


def test_a_field_the_lanes_do_not_list_admits_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    from apfnav.physics import lanes as physics_lanes
    from apfnav.physics.structs import ROBOT

    grown = np.dtype([*((n, ROBOT.fields[n][0]) for n in ROBOT.names or ()), ("new", "f8")])
    assert physics_lanes.lane_unlisted({"robots": grown}) == ["robots.new"]
    batch = ScenarioBatch.from_scenarios([builtin("paper-1"), builtin("paper-2")])
    args = (batch.robots, batch.robot_offsets, batch.obstacle_offsets, batch.scalars)
    assert lane_eligible(*args).tolist() == [True, True]
    monkeypatch.setattr(physics_lanes, "_COMPLETE", False)  # as with a field not listed
    assert lane_eligible(*args).tolist() == [False, False]


def test_a_guided_scenario_without_a_route_runs_in_lanes_as_alone() -> None:
    # no route: no route rows and no look-ahead, the plain attraction, which the lanes step
    ring = [
        {"position": [round(10 + 5 * math.cos(a), 9), round(5 * math.sin(a), 9)], "radius": 1.0}
        for a in np.linspace(0.0, 2 * math.pi, 24, endpoint=False)
    ]
    walled = parse_scenario(
        {
            "name": "walled",
            "guide": "grid",
            "iterations": 60,
            "goal": {"position": [10.0, 0.0]},
            "robots": [{"name": "r", "role": "leader", "start": [-5.0, 0.0]}],
            "obstacles": ring,
        }
    )
    batch = ScenarioBatch.from_scenarios([walled, builtin("polygon-corridor")])
    args = (batch.robots, batch.robot_offsets, batch.obstacle_offsets, batch.scalars)
    assert lane_eligible(*args).tolist() == [True, False]
    out = simulate_batch([walled] * 8, record="full", layout="scenarios")
    single = simulate(walled)
    assert single.guide_status == "no_route"
    np.testing.assert_array_equal(out.result(3).trajectory, single.trajectory, strict=True)
    assert out.result(3).guide_status == "no_route"
