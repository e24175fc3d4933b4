"""The sweeps whose scenarios are built by the schema: a suite's, and a base's beyond the paper.

A base beyond the paper's model (:func:`apfnav.sweep.design.paper_model` is false) runs each
scenario as :func:`apfnav.sweep.design.scenario` builds it (:func:`base_design`), so every key
of the base acts in every row. The scenarios of a suite sweep: each case, configured by its
method, with the axis values.

A point of a suite sweep is a case of the suite (``p // per_case``) at a point of the design
(its axis values, drawn by :func:`apfnav.sweep.design.draws` exactly as for a base). Its
scenario is the case as the method runs it (:func:`apfnav.sweep.suite.configured`) with every
axis field set, validated by the scenario schema (a clash is a row of status ``invalid``),
and the valid ones are packed with :meth:`ScenarioBatch.from_scenarios`: the very input that
``simulate_batch`` of those scenarios gets, so the rows equal running them directly.
"""

from __future__ import annotations

import functools
import json
from typing import Any

import numpy as np
from numpy.typing import NDArray

from apfnav.sweep import design as base
from apfnav.sweep.axes import set_field
from apfnav.sweep.design import DETECTION, REDRAWS, Design, draws, gather, value_columns
from apfnav.sweep.spec import Spec
from apfnav.sweep.suite import SuiteBase, configured
from apfnav.world.cache import ScenarioCache
from apfnav.world.method_names import with_method
from apfnav.world.scenario import Scenario, ScenarioError, parse_scenario

__all__ = [
    "base_design",
    "base_scenario",
    "paper_model",
    "parameters",
    "plain",
    "suite_design",
    "suite_scenario",
]


@functools.lru_cache(maxsize=4096)
def _configured(suite: SuiteBase, c: int, method: str) -> tuple[Scenario, str]:
    # case c as the method runs it, and its parameters as JSON (read anew for each change;
    # floats read back exactly)
    s = configured(method, suite.build()[c])
    return s, json.dumps(s.parameters(), allow_nan=False)


def _block(spec: Spec, k: int) -> tuple[dict[str, NDArray[Any]], dict[str, NDArray[Any]]]:
    """Block ``k``'s axis columns (with ``case``) and raw values (with the case index)."""
    assert spec.suite is not None
    p, values = draws(spec, k)
    case = p // spec.per_case
    columns: dict[str, NDArray[Any]] = {"case": np.asarray(spec.suite.cases, dtype=object)[case]}
    raw: dict[str, NDArray[Any]] = {"#case": case}
    for j, (axis, v) in enumerate(zip(spec.axes, values, strict=True)):
        columns.update(value_columns(axis, v))
        raw[f"#{j}"] = v
    return columns, raw


def _data(spec: Spec, c: int, m: int, values: list[Any]) -> tuple[Scenario, dict[str, Any]]:
    """The configured case ``c`` for method ``m``, and its parameters with the axis values."""
    assert spec.suite is not None
    s, params = _configured(spec.suite, c, spec.methods[m])
    data: dict[str, Any] = json.loads(params)
    if not spec.axes:
        return s, data
    for axis, v in zip(spec.axes, values, strict=True):
        set_field(data, axis.path, plain(v))
    return s, data


def _build(spec: Spec, c: int, m: int, values: list[Any]) -> Scenario:
    s, data = _data(spec, c, m, values)
    return s if not spec.axes else parse_scenario(data, source=s.name)


def base_design(spec: Spec, lo: int, hi: int) -> Design:
    """Scenarios ``lo .. hi - 1`` of a base sweep, each built and validated by the schema.

    Each is :func:`apfnav.sweep.design.scenario` of its index (``None`` where the schema
    refuses its values, or its random discs could not be placed clear): what
    ``simulate_batch`` of those scenarios gets, so the rows equal running each alone.

    Parameters
    ----------
    spec : Spec
        A sweep of a base scenario.
    lo, hi : int
        Global scenario indices.

    Returns
    -------
    Design
        Their scenarios and axis columns.
    """
    index, method, (a, columns, raw) = gather(spec, lo, hi, base._block)
    scenarios: list[Scenario | None] = []
    side = np.full(index.shape[0], None, dtype=object)
    for b, (i, m) in enumerate(zip(index.tolist(), method.tolist(), strict=True)):
        data = parameters(spec, i, m, a, raw, b)
        if data["method"] != "classic":
            side[b] = data["side"]
        try:
            scenarios.append(None if raw["#crowded"][b] else parse_scenario(data, source=str(i)))
        except ScenarioError:
            scenarios.append(None)  # a clash of the values: "invalid"
    valid = np.array([s is not None for s in scenarios], dtype=bool)
    n_r = len(spec.base.robots)
    slots = np.broadcast_to(np.arange(n_r, dtype=np.int64), (index.shape[0], n_r))
    leader = np.full(index.shape[0], spec.base.leader_index, dtype=np.int64)
    return Design(index, method, {}, columns, valid, side, slots, leader, tuple(scenarios))


def suite_design(spec: Spec, lo: int, hi: int) -> Design:
    """Scenarios ``lo .. hi - 1`` of a suite sweep (see :func:`apfnav.sweep.design.design`).

    Parameters
    ----------
    spec : Spec
        A sweep with a suite.
    lo, hi : int
        Global scenario indices.

    Returns
    -------
    Design
        Their scenarios (``None`` where the schema refuses the values), columns (``case``
        first) and where each robot's columns are.
    """
    assert spec.suite is not None
    index, method, (columns, raw) = gather(spec, lo, hi, _block)
    case = raw.pop("#case")
    cases = spec.suite.build()
    slot = {name: i for i, name in enumerate(spec.robot_names)}
    n = index.shape[0]
    slots = np.full((n, max(len(c.scenario.robots) for c in cases)), -1, dtype=np.int64)
    leader = np.zeros(n, dtype=np.int64)
    side = np.full(n, None, dtype=object)
    scenarios: list[Scenario | None] = []
    for b in range(n):
        c, m = int(case[b]), int(method[b])
        values = [raw[f"#{j}"][b] for j in range(len(spec.axes))]
        s, data = _data(spec, c, m, values)
        try:
            scenarios.append(s if not spec.axes else parse_scenario(data, source=s.name))
        except ScenarioError:
            scenarios.append(None)  # a clash of the values with this case: "invalid"
        names = [r["name"] for r in data["robots"]]
        slots[b, : len(names)] = [slot[name] for name in names]
        leader[b] = slot[next(r["name"] for r in data["robots"] if r["role"] == "leader")]
        side[b] = None if data["method"] == "classic" else data["side"]
    valid = np.array([s is not None for s in scenarios], dtype=bool)
    return Design(index, method, {}, columns, valid, side, slots, leader, tuple(scenarios))


def suite_scenario(spec: Spec, i: int) -> Scenario:
    """Scenario ``i`` of a suite sweep (see :func:`apfnav.sweep.design.scenario`).

    Parameters
    ----------
    spec : Spec
        A sweep with a suite.
    i : int
        Global scenario index.

    Returns
    -------
    Scenario
        The case as its method runs it, with the axis values.

    Raises
    ------
    ScenarioError
        If the values clash with the case (a row of status ``invalid``).
    """
    _, method, (_, raw) = gather(spec, i, i + 1, _block)
    values = [raw[f"#{j}"][0] for j in range(len(spec.axes))]
    return _build(spec, int(raw["#case"][0]), int(method[0]), values)


def base_scenario(spec: Spec, i: int) -> Scenario:
    """Scenario ``i`` of a base sweep (see :func:`apfnav.sweep.design.scenario`).

    Parameters
    ----------
    spec : Spec
        A sweep of a base scenario.
    i : int
        Global scenario index.

    Returns
    -------
    Scenario
        The base with the method and the axis values of scenario ``i``.

    Raises
    ------
    ScenarioError
        If the values clash, or its random discs could not be placed clear (a row of
        status ``invalid``).
    """
    _, method, (a, _, raw) = gather(spec, i, i + 1, base._block)
    source = f"sweep {spec.name!r} scenario {i}"
    if raw["#crowded"][0]:
        raise ScenarioError(
            f"the random discs could not all be drawn {REDRAWS} times clear of the starts and"
            " the goal (safety distance plus clearance): the row is invalid",
            field="obstacles",
            source=source,
        )
    return parse_scenario(parameters(spec, i, int(method[0]), a, raw, 0), source=source)


def parameters(
    spec: Spec, i: int, m: int, a: dict[str, NDArray[Any]], raw: dict[str, NDArray[Any]], b: int
) -> dict[str, Any]:
    """The parameters of scenario ``i``: the base's, with the method and every axis value set.

    A named method (:mod:`apfnav.world.method_names`: ``auto``, ``apfnav-local``, ...) sets its
    options on the base first (:func:`~apfnav.world.method_names.with_method`), then the axes set
    their values.

    The one definition of a base sweep's scenario: :func:`scenario` validates it, and a base
    beyond the paper's model runs it as validated
    (:func:`apfnav.sweep.schema_scenarios.base_design`).

    Parameters
    ----------
    spec : Spec
        A sweep of a base scenario.
    i : int
        Global scenario index (for its name).
    m : int
        Its method, an index into ``spec.methods``.
    a, raw : dict
        The arrays and raw axis values of :func:`_block` for some points.
    b : int
        Scenario ``i``'s row in them.

    Returns
    -------
    dict
        Data for :func:`~apfnav.world.scenario.parse_scenario`.
    """
    method = spec.methods[m]
    if method in ("classic", "perpendicular"):
        data = spec.base.parameters()
        data["method"] = method
    else:  # the base as the named method runs it (as apfnav bench configures it)
        data = with_method(spec.base, method).parameters()
    data["name"] = f"{spec.name}[{i}]"
    for j, axis in enumerate(spec.axes):
        if axis.kind == "discs":  # every obstacle of the base replaced by the drawn discs
            centres, radii = a["obstacles"][b].tolist(), a["radius"][b].tolist()
            data["obstacles"] = [
                {"position": centres[k], "radius": radii[k]}
                for k in range(int(a["n_obstacles"][b]))
            ]
        elif axis.kind != "side" or data["method"] != "classic":
            set_field(data, axis.path, plain(raw[f"#{j}"][b]))
            if axis.path == "iterations":  # the iterations given replace a duration
                data.pop("duration", None)
    return data


def plain(v: Any) -> Any:
    """A NumPy value as the Python value the scenario schema reads (an array as a list).

    Parameters
    ----------
    v : Any
        A value.

    Returns
    -------
    Any
        ``v.tolist()`` for a NumPy array or scalar, else ``v``.
    """
    return v.tolist() if isinstance(v, np.ndarray | np.generic) else v


#: Fields of a robot that the paper's model has (the arrays of the fast path carry them).
_PAPER_ROBOT = ("name", "role", "start", "k_a", "follows", "min_distance", "max_step")
_PAPER_FORCES = ("k_r", "safety_distance", "epsilon", "influence_radius")
_PAPER: ScenarioCache[bool] = ScenarioCache()


def paper_model(base: Scenario) -> bool:
    """Whether every parameter of ``base`` is one that the paper's model (the arrays of
    :meth:`ScenarioBatch.from_arrays`) carries, all else at its default.

    An allow-list: the base rebuilt from those fields alone must equal it, so any other key
    set (a robot's radius or kinematics, a gate, a guide, a baseline law, polygons, moving
    discs, a duration, options, ... and any key added later) sends the sweep through the
    scenarios themselves (:func:`apfnav.sweep.schema_scenarios.base_design`), never through arrays
    that would drop it.

    Parameters
    ----------
    base : Scenario
        A base scenario.

    Returns
    -------
    bool
        ``True``: its sweeps may run as packed arrays (microseconds a scenario).
    """
    return bool(_PAPER.get(base, _is_paper))


def _is_paper(base: Scenario) -> bool:
    data = base.parameters()
    kept = {k: data[k] for k in ("name", "description", "version", "method", "side", "dt")}
    kept["iterations"] = data.get("iterations", 1)  # a duration: never the paper's model
    kept["forces"] = {k: data["forces"][k] for k in _PAPER_FORCES}
    kept["goal"] = {k: data["goal"][k] for k in ("position", "tolerance")}
    kept["detection"] = {k: data["detection"][k] for k in DETECTION}
    kept["robots"] = [{k: r[k] for k in _PAPER_ROBOT} for r in data["robots"]]
    kept["obstacles"] = [{k: o[k] for k in ("position", "radius")} for o in data["obstacles"]]
    try:
        return bool(parse_scenario(kept).parameters() == data)
    except ScenarioError:  # a polygon or a disc on waypoints has no position
        return False
