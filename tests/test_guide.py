"""The grid guide on every obstacle kind, and the outcome a guided run reports."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest

from apfnav import Scenario, builtin, parse_scenario, simulate, simulate_batch
from apfnav.bench.cases import Case
from apfnav.bench.methods import configure
from apfnav.bench.suites import SUITES, build_suite
from apfnav.engine import grid_route
from apfnav.engine.scenario_tables import to_arrays
from apfnav.world.registry import BUILTIN

SCHEMA = json.loads((Path(__file__).parent / "data" / "result.schema.json").read_text("utf-8"))


def _guided(s: Scenario) -> Scenario:
    # the scenario as `apfnav bench --methods apfnav-guide` runs it
    return configure("apfnav-guide", Case("builtin", s.name, 0, s))


def _scene(obstacles: list[dict[str, Any]], **fields: Any) -> Scenario:
    doc: dict[str, Any] = {
        "name": "scene",
        "goal": {"position": [10.0, 0.0], "tolerance": 0.3},
        "iterations": 400,
        "dt": 0.1,
        "forces": {"k_r": 0.05, "influence_radius": 1.0},
        "robots": [{"name": "r", "role": "leader", "start": [-5.0, 0.0], "max_step": 0.2}],
        "obstacles": obstacles,
    }
    return parse_scenario(doc | fields)


def _ring(centre: tuple[float, float], radius: float = 5.0, n: int = 24) -> list[dict[str, Any]]:
    # a closed ring of overlapping discs (spacing 2*pi*5/24 = 1.3 < 2 radii)
    return [
        {
            "position": [
                round(centre[0] + radius * math.cos(2 * math.pi * k / n), 9),
                round(centre[1] + radius * math.sin(2 * math.pi * k / n), 9),
            ],
            "radius": 1.0,
        }
        for k in range(n)
    ]


@pytest.mark.parametrize("name", ["polygon-corridor", "moving-crossing"])
def test_the_guided_method_reaches_on_polygons_and_moving_discs(name: str) -> None:
    result = simulate(_guided(builtin(name)))
    assert result.status == "reached"
    assert result.guide_status == "route"
    assert all(r.first_violation is None for r in result.robots)


@pytest.mark.parametrize("name", list(BUILTIN))
def test_the_guided_method_runs_on_every_builtin(name: str) -> None:
    result = simulate(_guided(builtin(name)))
    assert result.guide_status == "route"
    assert result.iterations > 0


@pytest.mark.parametrize("suite", list(SUITES))
def test_the_guided_method_builds_on_every_case_of_every_suite(suite: str) -> None:
    for case in build_suite(suite):
        arrays = to_arrays(configure("apfnav-guide", case))
        assert arrays.guide.status in ("route", "no_route"), case.case


def test_the_route_keeps_out_of_every_inflated_polygon() -> None:
    import shapely

    s = builtin("polygon-corridor").with_overrides(guide="grid")
    points, outcome = grid_route.grid_path(s)
    assert outcome.status == "route"
    grow = s.leader.radius + s.forces.safety_distance + s.options.guide_margin
    cells = shapely.points(points[1:-1])
    polygons = [shapely.Polygon(o.vertices) for o in s.obstacles if o.vertices is not None]
    assert polygons
    for polygon in polygons:  # a cell is free only when its centre is beyond the inflation
        assert np.all(shapely.distance(polygon, cells) > grow)


def test_a_moving_disc_is_not_on_the_guides_map() -> None:
    # a disc that starts on the straight way and leaves it: the route goes straight through
    mover = {"waypoints": [[0.0, 2.5, 0.0], [5.0, 2.5, 30.0]], "radius": 1.5}
    s = _scene([mover], guide="grid")
    points, outcome = grid_route.grid_path(s)
    assert outcome.status == "route"
    assert np.max(np.abs(points[:, 1])) < 0.1  # along the straight way
    assert outcome.route_length == pytest.approx(15.0, rel=1e-3)


def test_a_goal_walled_in_gives_no_route_and_the_plain_attraction() -> None:
    s = _scene(_ring((10.0, 0.0)), guide="grid")
    result = simulate(s)
    assert result.guide_status == "no_route"
    assert result.guide_route_length is None
    record = json.loads(result.to_json())
    assert record["guide_status"] == "no_route" and record["guide_route_length"] is None
    jsonschema.validate(record, SCHEMA)
    # without a route the leader follows the plain goal attraction: the unguided run, bit for bit
    plain = simulate(s.with_overrides(guide="none"))
    np.testing.assert_array_equal(result.trajectory, plain.trajectory, strict=True)


def test_a_start_walled_in_gives_no_route() -> None:
    s = _scene(_ring((-5.0, 0.0)), guide="grid")
    assert simulate(s).guide_status == "no_route"


def test_a_guided_run_reports_its_route_and_an_unguided_one_none() -> None:
    s = _scene([{"position": [2.5, 0.0], "radius": 2.0}], guide="grid")
    result = simulate(s)
    assert result.guide_status == "route"
    assert result.status == "reached"
    assert result.guide_route_length is not None
    assert result.guide_route_length > 15.0  # round the disc: longer than the straight way
    record = json.loads(result.to_json())
    jsonschema.validate(record, SCHEMA)
    assert record["guide_status"] == "route"
    assert record["guide_route_length"] == result.guide_route_length
    unguided = simulate(s.with_overrides(guide="none"))
    assert unguided.guide_status == "not_used" and unguided.guide_route_length is None
    assert "guide_status" not in unguided.to_dict()  # the paper's records have no new key
    assert "guide_status" not in simulate(builtin("paper-1")).to_dict()


@pytest.mark.parametrize("record", ["full", "metrics", "every:5"])
def test_batch_records_carry_the_guides_outcome(record: str) -> None:
    walled = _scene(_ring((10.0, 0.0)), guide="grid")
    open_ = _scene([{"position": [2.5, 0.0], "radius": 2.0}], guide="grid")
    plain = builtin("paper-1")
    out = simulate_batch([walled, open_, plain], record=record)
    rows = list(out.summaries())
    assert rows[0]["guide_status"] == "no_route" and rows[0]["guide_route_length"] is None
    assert rows[1]["guide_status"] == "route"
    assert rows[1]["guide_route_length"] == simulate(open_).guide_route_length
    assert "guide_status" not in rows[2]
    if record == "full":
        assert out.result(0).guide_status == "no_route"
