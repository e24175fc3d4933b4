"""A sweep runs every key of its base: each row equals ``simulate`` of its own scenario.

Over every built-in scenario as the base, and over every key of the scenario schema set on
a small base (a test fails when the schema gains a key this file does not vary).
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import apfnav
from apfnav import sweep
from apfnav.physics.metrics import METRIC_NAMES
from apfnav.sweep import rows as sweep_rows
from apfnav.sweep.design import design
from apfnav.sweep.schema_scenarios import paper_model
from apfnav.world.registry import BUILTIN

#: Leader, its follower and the follower's follower, one disc.
BASE: dict[str, Any] = {
    "name": "trio",
    "iterations": 40,
    "goal": {"position": [20.0, 20.0]},
    "robots": [
        {"name": "leader", "role": "leader", "start": [0.0, 0.0]},
        {"name": "f1", "role": "follower", "follows": "leader", "start": [-3.0, -3.0]},
        {"name": "f2", "role": "follower", "follows": "f1", "start": [-6.0, -5.0]},
    ],
    "obstacles": [{"position": [10.0, 10.0], "radius": 1.0}],
}
for _r in BASE["robots"][1:]:
    _r["min_distance"] = 2.0

Change = Callable[[dict[str, Any]], None]


def _set(path: str, value: Any) -> Change:
    def change(data: dict[str, Any]) -> None:
        node: Any = data
        parts = path.replace("]", "").replace("[", ".").split(".")
        for part in parts[:-1]:
            node = node[int(part)] if part.isdigit() else node.setdefault(part, {})
        node[parts[-1]] = value

    return change


def _both(*changes: Change) -> Change:
    def change(data: dict[str, Any]) -> None:
        for c in changes:
            c(data)

    return change


def _duration(data: dict[str, Any]) -> None:
    del data["iterations"]
    data["duration"] = 17.5
    data["dt"] = 0.5


def _swap_roles(data: dict[str, Any]) -> None:
    leader, f1 = data["robots"][0], data["robots"][1]
    leader.update(role="follower", follows="f1", min_distance=2.0)
    f1.update(role="leader", follows=None, min_distance=0.0)


def _rename(data: dict[str, Any]) -> None:
    data["robots"][1]["name"] = "middle"
    data["robots"][2]["follows"] = "middle"


def _follow_the_leader(data: dict[str, Any]) -> None:
    data["robots"][2]["follows"] = "leader"


def _unicycles(data: dict[str, Any]) -> None:
    for r in data["robots"]:
        r.update(kinematics="unicycle", max_speed=1.0, max_turn_rate=0.8)


def _obstacle(**fields: Any) -> Change:
    def change(data: dict[str, Any]) -> None:
        data["obstacles"].append(fields)

    return change


_UNI = _unicycles
#: One change per key of the scenario schema (``#``: any robot or obstacle).
VARIANTS: dict[str, Change] = {
    "name": _set("name", "another name"),
    "description": _set("description", "described"),
    "version": _set("version", 3),
    "iterations": _set("iterations", 25),
    "duration": _duration,
    "method": _set("method", "classic"),
    "side": _set("side", "left"),
    "gate": _set("gate", "aligned"),
    "escape": _both(_set("escape", "switch"), _set("options.escape_window", 4)),
    "goal_scaling": _set("goal_scaling", True),
    "guide": _set("guide", "grid"),
    "dt": _set("dt", 0.7),
    "forces.k_r": _set("forces.k_r", 30.0),
    "forces.safety_distance": _set("forces.safety_distance", 0.4),
    "forces.epsilon": _set("forces.epsilon", 0.05),
    "forces.influence_radius": _set("forces.influence_radius", 5.0),
    "goal.position": _set("goal.position", [22.0, 17.0]),
    "goal.tolerance": _set("goal.tolerance", 0.8),
    "robots[#].name": _rename,
    "robots[#].role": _swap_roles,
    "robots[#].start": _set("robots[2].start", [-7.0, -2.0]),
    "robots[#].k_a": _set("robots[1].k_a", 1.6),
    "robots[#].follows": _follow_the_leader,
    "robots[#].min_distance": _set("robots[1].min_distance", 3.5),
    "robots[#].max_step": _set("robots[0].max_step", 0.6),
    "robots[#].radius": _set("robots[0].radius", 0.5),
    "robots[#].kinematics": _UNI,
    "robots[#].heading": _both(_UNI, _set("robots[0].heading", 1.2)),
    "robots[#].max_speed": _both(_UNI, _set("robots[0].max_speed", 0.7)),
    "robots[#].max_turn_rate": _both(_UNI, _set("robots[0].max_turn_rate", 0.3)),
    "robots[#].max_accel": _both(_UNI, _set("robots[0].max_accel", 0.2)),
    "robots[#].offset": _set("robots[2].offset", [-2.0, 1.5]),
    "obstacles[#].position": _set("obstacles[0].position", [9.0, 11.0]),
    "obstacles[#].radius": _set("obstacles[0].radius", 2.0),
    "obstacles[#].vertices": _obstacle(vertices=[[14.0, 12.0], [17.0, 12.0], [15.0, 15.0]]),
    "obstacles[#].velocity": _obstacle(position=[15.0, 4.0], radius=1.0, velocity=[0.0, 0.5]),
    "obstacles[#].waypoints": _obstacle(
        radius=1.0, waypoints=[[0.0, 5.0, 16.0], [30.0, 16.0, 5.0]]
    ),
    "detection.stall_window": _set("detection.stall_window", 4),
    "detection.stall_threshold": _set("detection.stall_threshold", 0.2),
    "detection.oscillation_period": _set("detection.oscillation_period", 6),
    "detection.oscillation_tolerance": _set("detection.oscillation_tolerance", 0.02),
    "detection.stop_at_stall": _set("detection.stop_at_stall", True),
    "detection.progress_window": _set("detection.progress_window", 8),
    "detection.progress_threshold": _set("detection.progress_threshold", 0.5),
    "options.gate_angle": _both(_set("gate", "aligned"), _set("options.gate_angle", 60.0)),
    "options.escape_window": _both(_set("escape", "follow"), _set("options.escape_window", 6)),
    "options.escape_progress": _both(
        _set("escape", "switch"), _set("options.escape_progress", 0.8)
    ),
    "options.guide_cell": _both(_set("guide", "grid"), _set("options.guide_cell", 0.5)),
    "options.guide_lookahead": _both(_set("guide", "grid"), _set("options.guide_lookahead", 3.0)),
    "options.guide_margin": _both(_set("guide", "grid"), _set("options.guide_margin", 0.3)),
    "team.follower_repulsion": _both(_follow_the_leader, _set("team.follower_repulsion", True)),
    "baseline.law": _set("baseline.law", "khatib"),
    "baseline.tangential_gain": _both(
        _set("baseline.law", "tangential"), _set("baseline.tangential_gain", 2.0)
    ),
    "baseline.quadratic_radius": _both(
        _set("baseline.law", "khatib"), _set("baseline.quadratic_radius", 4.0)
    ),
    "baseline.random_steps": _set("baseline.random_steps", 5),
    "baseline.seed": _both(_set("baseline.random_steps", 5), _set("baseline.seed", 99)),
}


def _leaves(data: Any, prefix: str = "") -> set[str]:
    if isinstance(data, dict):
        return {leaf for k, v in data.items() for leaf in _leaves(v, f"{prefix}.{k}".lstrip("."))}
    if isinstance(data, list) and data and isinstance(data[0], dict):
        return {leaf for v in data for leaf in _leaves(v, f"{prefix}[#]")}
    return {prefix}


def test_every_key_of_the_schema_has_a_variant() -> None:
    # parameters() lists every key, defaults filled in: a key added to the schema fails here
    # until it is varied below
    keys = _leaves(apfnav.parse_scenario(BASE).parameters())
    assert keys == set(VARIANTS)


def _rows_equal_simulate(spec: sweep.Spec, *, trajectory: bool = False) -> int:
    """Assert every row equals simulate of its scenario; return the number of valid rows."""
    table = sweep_rows.table(spec, 0, spec.total).to_pylist()
    valid = 0
    for i, row in enumerate(table):
        assert row["index"] == i
        if row["status"] == "invalid":
            with pytest.raises(apfnav.ScenarioError):
                sweep.scenario(spec, i)
            continue
        valid += 1
        s = sweep.scenario(spec, i)
        result = apfnav.simulate(s)
        assert (row["status"], row["iterations_run"]) == (result.status, result.iterations), i
        for r, robot in enumerate(result.robots):
            assert row[f"{robot.name}.status"] == robot.status, (i, robot.name)
            for m, name in enumerate(METRIC_NAMES):
                assert row[f"{robot.name}.{name}"] == result.metrics[r, m], (i, robot.name, name)
            if trajectory:
                got = np.reshape(row[f"{robot.name}.trajectory"], (-1, 2))
                assert np.array_equal(got, result.trajectory[::7, r]), (i, robot.name)
    return valid


def _spec(base: Any, **axes: Any) -> sweep.Spec:
    return sweep.parse_spec(
        {
            "base": base,
            "seed": 3,
            "repeat": 2,
            "methods": ["perpendicular", "classic"],
            "axes": axes
            or {
                "forces.k_r": [20.0, 200.0],
                "robots[0].start": {"random": "uniform", "low": [-1.0, -1.0], "high": [1.0, 1.0]},
            },
        }
    )


@pytest.mark.parametrize("key", sorted(VARIANTS))
def test_every_key_of_the_base_acts_in_every_row(key: str) -> None:
    data = copy.deepcopy(BASE)
    VARIANTS[key](data)
    base = apfnav.parse_scenario(data)
    spec = _spec(data)
    assert _rows_equal_simulate(spec) >= 4
    # the scenario the sweep says it ran keeps the key: only the axes and the method differ
    swept = {"name", "method", "forces", "robots"}
    for i in range(spec.total):
        got = sweep.scenario(spec, i).parameters()
        want = base.parameters()
        assert {k: v for k, v in got.items() if k not in swept} == {
            k: v for k, v in want.items() if k not in swept
        }
        for a, b in zip(got["robots"], want["robots"], strict=True):
            assert {k: v for k, v in a.items() if k != "start"} == {
                k: v for k, v in b.items() if k != "start"
            }


def test_only_the_paper_model_takes_the_array_path() -> None:
    assert paper_model(apfnav.parse_scenario(BASE))
    assert {name for name in BUILTIN if paper_model(apfnav.builtin(name))} == {"paper-1", "paper-2"}
    for key, change in VARIANTS.items():
        data = copy.deepcopy(BASE)
        change(data)
        identity = key in ("name", "description", "version", "method", "side")
        carried = identity or key.split(".")[0] in ("forces", "goal", "detection", "dt")
        carried |= key in ("iterations", "obstacles[#].position", "obstacles[#].radius")
        carried |= key.startswith("robots[#].") and key.split(".")[1] in (
            "name", "role", "start", "k_a", "follows", "min_distance", "max_step"
        )  # fmt: skip
        assert paper_model(apfnav.parse_scenario(data)) == carried, key
    spec = _spec(apfnav.builtin("unicycle-pair").parameters())
    assert design(spec, 0, 4).arrays == {} and len(design(spec, 0, 4).scenarios) == 4


@pytest.mark.parametrize("name", list(BUILTIN))
def test_every_builtin_as_base_gives_the_rows_of_its_scenarios(name: str) -> None:
    base = apfnav.builtin(name)
    axes: dict[str, Any] = {
        "forces.k_r": [2.0, 40.0],
        "dt": [0.5, 1.0],
        "robots[0].start": {
            "random": "uniform",
            "low": [base.robots[0].start[0] - 1.0, base.robots[0].start[1] - 1.0],
            "high": [base.robots[0].start[0] + 1.0, base.robots[0].start[1] + 1.0],
        },
    }
    spec = sweep.parse_spec(
        {"base": name, "seed": 5, "methods": ["perpendicular", "classic"], "axes": axes}
        | {"record": "every:7"}
    )
    assert _rows_equal_simulate(spec, trajectory=True) >= 6
    g = base.goal.position
    discs = {
        "random": "discs",
        "count": [2, 5],
        "low": [min(g[0], 0.0), min(g[1], 0.0)],
        "high": [max(g[0], 1.0), max(g[1], 1.0)],
        "radius": [0.3, 1.0],
        "clearance": 0.5,
    }
    spec = sweep.parse_spec(
        {"base": name, "seed": 6, "repeat": 3, "axes": {"obstacles": discs, "iterations": [30]}}
    )
    assert _rows_equal_simulate(spec) >= 3
