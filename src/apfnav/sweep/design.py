"""The design: scenario ``i`` of a sweep, from the spec and ``i`` alone.

Scenario ``i`` is design point ``p = i // len(methods)`` run with method
``i % len(methods)``, so every method sees the same draws. With a suite, point ``p`` is case
``p // per_case`` at the case's design point ``p % per_case``. A grid point's listed values
come from it by mixed radix (the spec's last axis fastest, ``repeat`` innermost). Every random
number of point ``p`` is drawn from a ``numpy.random.Generator`` seeded with
``(seed, p // BLOCK)``: a block of points fixed by the spec, never by the chunk, so a chunk
of any size, run anywhere, produces the same scenarios bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from apfnav.engine.packing import ScenarioBatch
from apfnav.physics.codes import STEER_SIDE_CODES
from apfnav.sweep.spec import Axis, Spec
from apfnav.world.scenario import Detection, Scenario

__all__ = [
    "BLOCK",
    "Design",
    "design",
    "draws",
    "scenario",
    "value_columns",
]

#: The detection settings, in the order of a design's ``detection`` column.
DETECTION = tuple(Detection.model_fields)
#: Points per random block (part of the design: changing it changes every random draw).
BLOCK = 1024
#: Rounds of redrawing the discs that land too close to a start or the goal.
REDRAWS = 100
#: The side codes of the compiled loop (``None``: the classic method).
SIDE_CODES = STEER_SIDE_CODES
#: Coordinates below this magnitude are set to 0 (the scenario schema's resolution).
_RESOLUTION = 1e-12


@dataclass(frozen=True)
class Design:
    """Scenarios ``lo .. hi - 1`` of a sweep: padded arrays (a base) or scenarios (a suite).

    Attributes
    ----------
    index : ndarray of int64, shape (B,)
        Global scenario indices.
    method : ndarray of int64, shape (B,)
        Index into ``spec.methods``.
    arrays : dict
        A base: keyword arguments of :meth:`ScenarioBatch.from_arrays`, one row per
        scenario, plus ``iterations`` ``(B,)`` and ``detection`` ``(B, 5)``; a suite: empty.
    columns : dict
        The axis values of each scenario, by column name (``case`` of a suite,
        ``forces.k_r``, ``robots[0].start.x``, ``obstacles.count``).
    valid : ndarray of bool, shape (B,)
        Scenarios the schema's geometry accepts (no start or goal inside an obstacle's
        safety distance, no two interacting robots starting within it).
    side : ndarray of object, shape (B,)
        The side as run: ``"right"``, ``"left"``, ``"auto"``, or ``None`` (classic).
    slots : ndarray of int64, shape (B, R)
        Robot ``j`` of scenario ``b`` is robot ``slots[b, j]`` of ``spec.robot_names``;
        ``-1`` past a scenario's last robot.
    leader : ndarray of int64, shape (B,)
        The leader's entry of ``spec.robot_names``.
    scenarios : tuple of (Scenario or None)
        A suite: the scenarios as run (``None`` where invalid); a base: empty.
    """

    index: NDArray[np.int64]
    method: NDArray[np.int64]
    arrays: dict[str, NDArray[Any]]
    columns: dict[str, NDArray[Any]]
    valid: NDArray[np.bool_]
    side: NDArray[Any]
    slots: NDArray[np.int64]
    leader: NDArray[np.int64]
    scenarios: tuple[Scenario | None, ...] = ()

    def batch(self) -> ScenarioBatch | None:
        """The valid scenarios as a packed batch (``None`` if none is valid)."""
        keep = self.valid
        if not keep.any():
            return None
        if self.scenarios:
            return ScenarioBatch.from_scenarios([s for s in self.scenarios if s is not None])
        a: dict[str, Any] = {k: v[keep] for k, v in self.arrays.items()}
        iterations, detection = a.pop("iterations"), a.pop("detection")
        packed = ScenarioBatch.from_arrays(**a, iterations=int(iterations.max()))
        return _per_scenario(packed, iterations.astype(np.int64), detection)


def _per_scenario(
    packed: ScenarioBatch, iterations: NDArray[np.int64], detection: NDArray[np.float64]
) -> ScenarioBatch:
    """Set each scenario's iterations and detection, which ``from_arrays`` takes for all.

    The one place that knows a packed batch beyond ``from_arrays``: its table of each
    scenario's scalars, whose detection fields are named as
    :class:`~apfnav.world.scenario.Detection`'s.
    """
    packed.scalars["iterations"] = iterations
    for j, name in enumerate(DETECTION):
        packed.scalars[name] = detection[:, j]
    return packed


def _base_arrays(spec: Spec) -> dict[str, NDArray[Any]]:
    s = spec.base
    index = {r.name: i for i, r in enumerate(s.robots)}
    robots, obstacles, f = s.robots, s.obstacles, s.forces
    return {
        "start": np.array([r.start for r in robots], dtype=np.float64),
        "goal": np.array(s.goal.position, dtype=np.float64),
        # a polygon or a disc on waypoints has no position: never read (the fast path has
        # static discs only, and a discs axis replaces every obstacle)
        "obstacles": np.array(
            [o.position or (np.nan, np.nan) for o in obstacles], dtype=np.float64
        ).reshape(-1, 2),
        "radius": np.array([o.radius for o in obstacles], dtype=np.float64),
        "n_obstacles": np.array(len(obstacles), dtype=np.int64),
        "target": np.array([-1 if r.follows is None else index[r.follows] for r in robots]),
        "k_a": np.array([r.k_a for r in robots], dtype=np.float64),
        "min_distance": np.array([r.min_distance for r in robots], dtype=np.float64),
        "max_step": np.array([r.max_step for r in robots], dtype=np.float64),
        "k_r": np.array(f.k_r),
        "safety_distance": np.array(f.safety_distance),
        "epsilon": np.array(f.epsilon),
        "influence_radius": np.array(f.influence_radius),
        "tolerance": np.array(s.goal.tolerance),
        "dt": np.array(s.dt),
        "iterations": np.array(s.iterations, dtype=np.int64),
        "detection": np.array([float(getattr(s.detection, name)) for name in DETECTION]),
    }


#: Where a scalar field path lands in the arrays: (array, index within a row).
_TARGET = {
    "dt": "dt",
    "iterations": "iterations",
    "forces.k_r": "k_r",
    "forces.safety_distance": "safety_distance",
    "forces.epsilon": "epsilon",
    "forces.influence_radius": "influence_radius",
    "goal.tolerance": "tolerance",
    "goal.position": "goal",
    "robots[#].start": "start",
    "robots[#].k_a": "k_a",
    "robots[#].min_distance": "min_distance",
    "robots[#].max_step": "max_step",
    "obstacles[#].position": "obstacles",
    "obstacles[#].radius": "radius",
}


def _pattern(axis: Axis) -> str:
    return axis.path if axis.index is None else axis.path.replace(f"[{axis.index}]", "[#]")


def draws(spec: Spec, k: int) -> tuple[NDArray[np.int64], list[Any]]:
    """Every axis's values at the points of block ``k``, drawn in the spec's order.

    Parameters
    ----------
    spec : Spec
        The sweep.
    k : int
        The block: points ``k * BLOCK`` to ``(k + 1) * BLOCK - 1`` (fewer at the end).

    Returns
    -------
    points : ndarray of int64
        The block's design points.
    values : list
        Per axis: its values, ``(n,)`` or ``(n, 2)`` (a vector); a ``discs`` axis gives
        ``(counts, centres, radii)``, shaped ``(n,)``, ``(n, M, 2)`` and ``(n, M)``.
    """
    p = np.arange(k * BLOCK, min((k + 1) * BLOCK, spec.points), dtype=np.int64)
    n = p.shape[0]
    rng = None if spec.seed is None else np.random.default_rng([spec.seed, k])
    # grid digits within the point's case: the last axis fastest, ``repeat`` innermost
    rest = (p % spec.per_case) // spec.repeat
    digits: dict[int, NDArray[np.int64]] = {}
    for j in range(len(spec.axes) - 1, -1, -1):
        digits[j] = rest % spec.axes[j].levels
        rest = rest // spec.axes[j].levels
    out: list[Any] = []
    for j, axis in enumerate(spec.axes):
        level = digits[j]
        if spec.design == "random" and axis.levels > 1:
            assert rng is not None
            level = rng.integers(0, axis.levels, size=n)
        if axis.kind == "discs":
            assert rng is not None and axis.low is not None and axis.high is not None
            most = max(axis.count)
            centres = _scale(rng.random((n, most, 2)), axis.low, axis.high)
            r0, r1 = axis.radius
            radii = np.full((n, most), r0) if r0 == r1 else r0 + (r1 - r0) * rng.random((n, most))
            out.append((np.asarray(axis.count, dtype=np.int64)[level], centres, radii))
            continue
        values: NDArray[Any]
        if axis.values is None:
            assert rng is not None and axis.low is not None and axis.high is not None
            values = _scale(rng.random((n, len(axis.low))), axis.low, axis.high)
            if axis.kind != "vector":
                values = values[:, 0]
        elif axis.kind in ("vector", "float"):
            values = np.asarray(axis.values, dtype=np.float64)[level]
        elif axis.kind in ("int", "bool"):
            values = np.asarray(axis.values)[level]
        else:
            values = np.asarray(axis.values, dtype=object)[level]
        out.append(values)
    return p, out


def value_columns(axis: Axis, values: Any) -> dict[str, NDArray[Any]]:
    """The store's columns of one axis from its :func:`draws` values.

    Parameters
    ----------
    axis : Axis
        The axis.
    values : Any
        Its values at some points.

    Returns
    -------
    dict of str to ndarray
        ``{path: values}``; a vector as ``path.x`` and ``path.y``; discs as
        ``obstacles.count``.
    """
    if axis.kind == "discs":
        return {"obstacles.count": values[0]}
    if axis.kind == "vector":
        return {f"{axis.path}.x": values[:, 0], f"{axis.path}.y": values[:, 1]}
    return {axis.path: values}


def _block(
    spec: Spec, k: int
) -> tuple[dict[str, NDArray[Any]], dict[str, NDArray[Any]], dict[str, NDArray[Any]]]:
    """Every point of block ``k`` of a base: its arrays (one row per point), axis columns and
    raw axis values (``#j`` for axis ``j``; ``#crowded``: the random discs that still lie
    within the clearance of a start or the goal after every redraw)."""
    p, values = draws(spec, k)
    n = p.shape[0]
    a = {key: np.array(np.broadcast_to(v, (n, *v.shape))) for key, v in _base_arrays(spec).items()}
    a["side"] = np.full(n, spec.base.side, dtype=object)
    columns: dict[str, NDArray[Any]] = {}
    raw: dict[str, NDArray[Any]] = {"#crowded": np.zeros(n, dtype=bool)}
    discs = None
    for j, (axis, v) in enumerate(zip(spec.axes, values, strict=True)):
        columns.update(value_columns(axis, v))
        pattern = _pattern(axis)
        if axis.kind == "discs":
            discs = axis
            a["n_obstacles"], a["obstacles"], a["radius"] = v
            continue
        raw[f"#{j}"] = v
        if axis.kind == "side":
            a["side"] = v
        elif pattern.startswith("detection."):
            a["detection"][:, DETECTION.index(pattern.split(".")[1])] = v
        elif axis.index is None:
            a[_TARGET[pattern]][:] = v
        else:
            a[_TARGET[pattern]][:, axis.index] = v
    if discs is not None:
        assert spec.seed is not None and discs.low is not None and discs.high is not None
        redraw = np.random.default_rng([spec.seed, k, 1])
        for _ in range(REDRAWS):
            where = np.nonzero(_too_close(a, discs.clearance))
            if where[0].shape[0] == 0:
                break
            a["obstacles"][where] = _scale(
                redraw.random((where[0].shape[0], 2)), discs.low, discs.high
            )
        # a point whose discs could not all be placed clear is "invalid", never run crowded
        raw["#crowded"] = np.asarray(_too_close(a, discs.clearance).any(axis=1))
    return a, columns, raw


def _scale(u: NDArray[np.float64], low: tuple[float, ...], high: tuple[float, ...]) -> Any:
    lo, hi = np.asarray(low), np.asarray(high)
    v = lo + (hi - lo) * u
    return np.where(np.abs(v) < _RESOLUTION, 0.0, v)


def design(spec: Spec, lo: int, hi: int) -> Design:
    """Scenarios ``lo .. hi - 1`` of the sweep (any range: the same rows for any chunking).

    Parameters
    ----------
    spec : Spec
        The sweep.
    lo, hi : int
        Global scenario indices, ``0 <= lo < hi <= spec.total``.

    Returns
    -------
    Design
        Their arrays, axis values and validity.

    Examples
    --------
    >>> from apfnav.sweep.spec import parse_spec
    >>> spec = parse_spec({"base": "paper-1", "methods": ["classic", "perpendicular"],
    ...                    "axes": {"forces.k_r": [1, 10, 100]}})
    >>> d = design(spec, 1, 5)
    >>> d.index.tolist(), d.method.tolist(), d.columns["forces.k_r"].tolist()
    ([1, 2, 3, 4], [1, 0, 1, 0], [1.0, 10.0, 10.0, 100.0])
    """
    if not 0 <= lo < hi <= spec.total:
        raise ValueError(f"scenarios {lo}..{hi} out of range for a sweep of {spec.total}")
    if spec.suite is not None:
        # the suite's path (schema-built scenarios)
        from apfnav.sweep.schema_scenarios import suite_design

        return suite_design(spec, lo, hi)
    from apfnav.sweep.schema_scenarios import base_design, paper_model

    named = any(m not in ("classic", "perpendicular") for m in spec.methods)
    if named or not paper_model(spec.base):  # beyond the paper: schema-built scenarios
        return base_design(spec, lo, hi)
    index, method, (a, columns, raw) = gather(spec, lo, hi, _block)
    classic = np.asarray(spec.methods, dtype=object)[method] == "classic"
    side = np.where(classic, np.full(classic.shape, None, dtype=object), a["side"])
    a["side"] = np.array([SIDE_CODES[s] for s in side.tolist()], dtype=np.float64)
    n, n_r = index.shape[0], len(spec.base.robots)
    slots = np.broadcast_to(np.arange(n_r, dtype=np.int64), (n, n_r))
    leader = np.full(n, spec.base.leader_index, dtype=np.int64)
    valid = _valid(a) & ~raw["#crowded"]
    return Design(index, method, a, columns, valid, side, slots, leader)


def gather(
    spec: Spec, lo: int, hi: int, block: Any
) -> tuple[NDArray[np.int64], NDArray[np.int64], tuple[dict[str, NDArray[Any]], ...]]:
    """Scenario indices, methods, and the dicts of ``block(spec, k)`` at their points.

    ``block`` returns dicts of arrays with one row per point of block ``k``; the rows of
    the scenarios ``lo .. hi - 1`` are picked from the blocks they fall in.
    """
    n_m = len(spec.methods)
    index = np.arange(lo, hi, dtype=np.int64)
    point, method = index // n_m, index % n_m
    first = int(point[0]) // BLOCK
    blocks = [block(spec, k) for k in range(first, int(point[-1]) // BLOCK + 1)]
    at = point - first * BLOCK
    parts = tuple(
        {key: _concat([b[j][key] for b in blocks])[at] for key in blocks[0][j]}
        for j in range(len(blocks[0]))
    )
    return index, method, parts


def _concat(parts: list[NDArray[Any]]) -> NDArray[Any]:
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _too_close(a: dict[str, Any], clearance: float) -> NDArray[np.bool_]:
    # obstacles (present ones) whose boundary is within d_s + clearance of a start or the goal
    reach = a["radius"] + (a["safety_distance"] + clearance)[:, None]
    present = np.arange(a["obstacles"].shape[1])[None, :] < a["n_obstacles"][:, None]
    rel = a["obstacles"] - a["goal"][:, None, :]
    near = np.hypot(rel[..., 0], rel[..., 1]) <= reach
    for r in range(a["start"].shape[1]):
        rel = a["obstacles"] - a["start"][:, r, None, :]
        near |= np.hypot(rel[..., 0], rel[..., 1]) <= reach
    return np.asarray(near & present)


def _valid(a: dict[str, NDArray[Any]]) -> NDArray[np.bool_]:
    bad = _too_close(a, 0.0).any(axis=1)
    target, start, d_s = a["target"][0], a["start"], a["safety_distance"]
    leader = int(np.flatnonzero(target == -1)[0])
    for i in range(start.shape[1]):
        others = {leader} if i != leader else set()
        if target[i] >= 0:
            others.add(int(target[i]))
        for j in sorted(others):
            rel = start[:, i] - start[:, j]
            bad |= np.hypot(rel[:, 0], rel[:, 1]) <= d_s
    return np.asarray(~bad)


def scenario(spec: Spec, i: int) -> Scenario:
    """Scenario ``i`` of the sweep as a validated :class:`~apfnav.Scenario`, to rerun alone.

    Parameters
    ----------
    spec : Spec
        The sweep.
    i : int
        Global scenario index.

    Returns
    -------
    Scenario
        The scenario (its ``method`` and ``side`` as run).

    Raises
    ------
    ScenarioError
        If the scenario is one the sweep marks ``invalid``.

    Examples
    --------
    >>> from apfnav.sweep.spec import parse_spec
    >>> spec = parse_spec({"base": "paper-1", "axes": {"forces.k_r": [1, 10, 100]}})
    >>> scenario(spec, 2).forces.k_r
    100.0
    """
    if spec.suite is not None:
        from apfnav.sweep.schema_scenarios import suite_scenario

        return suite_scenario(spec, i)
    from apfnav.sweep.schema_scenarios import base_scenario

    return base_scenario(spec, i)
