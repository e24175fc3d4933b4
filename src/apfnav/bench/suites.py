"""The benchmark suites: named, versioned, seeded sets of cases.

Every suite builds the same cases from the same seed, on every machine; a suite whose cases
change gets a new version (as a built-in scenario does), so that numbers measured with one
version stay comparable. Each case is a validated :class:`~apfnav.Scenario` named
``SUITE/CASE``; a method of :mod:`apfnav.bench.methods` configures it before it runs.

Two scales appear: the paper's (``paper``: 100 × 100 units, unit speed, ``dt = 2``,
``k_r = 100``, tolerance 2) and a 10 m room (``room``: the same case shrunk tenfold, ``dt
= 0.2`` s, ``k_r = 1``, tolerance 0.2 m, ``epsilon = 1e-4``), so that a method's outcome
can be seen not to hang on the units. The suites of metre-sized scenes (``gnron``,
``clutter``, ``traps``) use the gains in :data:`METRIC_FORCES`: unit speed (1 m/s), ``dt =
0.05`` s, a 1 m influence radius, speed limited to 2 m/s.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from apfnav.bench import barn
from apfnav.bench.cases import Case, case_seed, exact_direction
from apfnav.world.registry import builtin
from apfnav.world.scenario import Scenario, parse_scenario

__all__ = [
    "HEADINGS",
    "METRIC_FORCES",
    "SUITES",
    "Suite",
    "build_suite",
]

#: Headings of the aligned lines, degrees (multiples of 45° stay aligned through every step).
HEADINGS = (0, 30, 45, 60, 90, 120, 135, 150, 180, 225, 270, 315)
#: Positions of the obstacles along the line (the goal is at 100, the leader at 0).
_ALONG = (30, 50, 70, 40, 60)
#: The two scales: line parameter -> length of the unit of t, and the gains.
_SCALES: dict[str, dict[str, float]] = {
    "paper": {"unit": math.sqrt(2.0), "dt": 2.0, "k_r": 100.0, "tol": 2.0, "eps": 1e-3},
    "room": {"unit": math.sqrt(2.0) / 10, "dt": 0.2, "k_r": 1.0, "tol": 0.2, "eps": 1e-4},
}
#: Near-alignment offsets, in units of the scale's side (100 or 10).
DELTAS = (1e-9, 1e-6, 1e-3, 1e-1, 1.0)
#: Gains of the metre-sized suites (gnron, clutter, traps).
METRIC_FORCES: dict[str, float] = {
    "k_r": 0.05,
    "safety_distance": 0.05,
    "epsilon": 1e-3,
    "influence_radius": 1.0,
}
_METRIC_DT = 0.05


@dataclass(frozen=True)
class Suite:
    """A named, versioned set of cases.

    Attributes
    ----------
    name : str
        The suite's name, as ``apfnav bench`` takes it.
    version : int
        Changes whenever a case changes.
    description : str
        One line.
    build : callable
        ``build(seed, worlds) -> list of Case``; ``worlds`` is the folder of BARN world
        files (used by the BARN suites only).
    reads_worlds : bool
        Whether ``build`` reads the folder of world files (then no output may go there).
    """

    name: str
    version: int
    description: str
    build: Callable[[int, Path | None], list[Case]]
    reads_worlds: bool = False


def _scenario(name: str, version: int, description: str, **fields: Any) -> Scenario:
    return parse_scenario(
        {"name": name, "version": version, "description": description, **fields}, source=name
    )


def _leader(start: Sequence[float], k_a: float = 1.0, **extra: Any) -> dict[str, Any]:
    return {"name": "leader", "role": "leader", "start": list(start), "k_a": k_a, **extra}


def _follower(start: Sequence[float], min_distance: float, **extra: Any) -> dict[str, Any]:
    return {
        "name": "follower",
        "role": "follower",
        "follows": "leader",
        "start": list(start),
        "min_distance": min_distance,
        **extra,
    }


# --------------------------------------------------------------------------------------------
# sarog and near-sarog: robot, obstacles and goal on one line
# --------------------------------------------------------------------------------------------
def _line_case(
    suite: str, version: int, heading: int, scale: str, n: int, team: bool, offset: float
) -> tuple[str, Scenario]:
    g = _SCALES[scale]
    ux, uy = exact_direction(heading, g["unit"])
    norm = math.hypot(ux, uy)
    px, py = -uy / norm * offset, ux / norm * offset  # perpendicular offset, left of the line
    side = 100.0 if scale == "paper" else 10.0
    obstacles = [{"position": [t * ux + px * side, t * uy + py * side]} for t in sorted(_ALONG[:n])]
    robots = [_leader([0.0, 0.0])]
    if team:  # paper scenario 2's layout: the follower ahead of the leader, on the line
        robots.append(_follower([10 * ux, 10 * uy], min_distance=g["tol"]))
    name = f"h{heading:03d}-{scale}-n{n}-{'team' if team else 'solo'}"
    if offset:
        name += f"-d{abs(offset):g}-{'left' if offset > 0 else 'right'}"
    return name, _scenario(
        f"{suite}/{name}",
        version,
        f"{n} obstacle(s) on the line at {heading} deg, {scale} scale"
        + (f", offset {offset:g} x side" if offset else ", exactly aligned"),
        iterations=200,
        dt=g["dt"],
        forces={"k_r": g["k_r"], "epsilon": g["eps"]},
        goal={"position": [100 * ux, 100 * uy], "tolerance": g["tol"]},
        robots=robots,
        obstacles=obstacles,
    )


def _sarog(seed: int, worlds: Path | None) -> list[Case]:
    out = []
    for heading in HEADINGS:
        for scale in _SCALES:
            for team in (False, True):
                for n in range(1, 6):
                    name, s = _line_case("sarog", 1, heading, scale, n, team, 0.0)
                    out.append(Case("sarog", name, seed, s))
    return out


def _near_sarog(seed: int, worlds: Path | None) -> list[Case]:
    out = []
    for heading in (0, 30, 45, 90):
        for scale in _SCALES:
            for team in (False, True):
                for n in (1, 3, 5):
                    for delta in DELTAS:
                        for sign in (1.0, -1.0):
                            name, s = _line_case(
                                "near-sarog", 1, heading, scale, n, team, sign * delta
                            )
                            out.append(Case("near-sarog", name, seed, s))
    return out


# --------------------------------------------------------------------------------------------
# gnron: goals near obstacles
# --------------------------------------------------------------------------------------------
def _metric_scene(
    name: str,
    description: str,
    start: Sequence[float],
    goal: Sequence[float],
    obstacles: list[dict[str, Any]],
    *,
    iterations: int,
    follower: Sequence[float] | None = None,
    tolerance: float = 0.1,
    detection: dict[str, Any] | None = None,
    version: int = 1,
) -> Scenario:
    limit = 2.0 * _METRIC_DT  # 2 m/s
    robots = [_leader(start, max_step=limit)]
    if follower is not None:
        robots.append(_follower(follower, min_distance=0.5, max_step=limit))
    return _scenario(
        name,
        version,
        description,
        iterations=iterations,
        dt=_METRIC_DT,
        forces=dict(METRIC_FORCES),
        goal={"position": list(goal), "tolerance": tolerance},
        robots=robots,
        obstacles=obstacles,
        **({} if detection is None else {"detection": detection}),
    )


def _gnron(seed: int, worlds: Path | None) -> list[Case]:
    out = [
        Case(
            "gnron",
            "lee-nam-hong-2010",
            seed,
            _metric_scene(
                "gnron/lee-nam-hong-2010",
                "Lee, Nam & Hong (2010): robot (1,1), obstacle (5,5), goal (5.4,4.6)",
                (1.0, 1.0),
                (5.4, 4.6),
                [{"position": [5.0, 5.0]}],
                iterations=600,
            ),
        )
    ]
    # the goal 6 m east of the start, one obstacle r from the goal at angle phi from the
    # approach direction (0: beyond the goal, 180: between robot and goal)
    for r in (0.3, 0.6, 0.9):
        for phi in (0, 45, 90, 135, 180):
            ox = round(6.0 + r * math.cos(math.radians(phi)), 12)
            oy = round(r * math.sin(math.radians(phi)), 12)
            name = f"r{r:g}-phi{phi:03d}"
            out.append(
                Case(
                    "gnron",
                    name,
                    seed,
                    _metric_scene(
                        f"gnron/{name}",
                        f"goal {r} m from an obstacle at {phi} deg from the approach",
                        (0.0, 0.0),
                        (6.0, 0.0),
                        [{"position": [ox, oy]}],
                        iterations=600,
                    ),
                )
            )
    return out


# --------------------------------------------------------------------------------------------
# clutter: random disc fields
# --------------------------------------------------------------------------------------------
#: Area fractions covered by discs, and fields per density.
DENSITIES = (0.02, 0.05, 0.10, 0.15, 0.20)
_FIELDS = 10


def _clutter_case(name: str, density: float, seed: int) -> Scenario:
    rng = np.random.default_rng(case_seed("clutter", name, seed))
    start, goal, follower = (1.0, 1.0), (9.0, 9.0), (0.5, 0.5)
    keep_clear = np.array([start, goal, follower])
    discs: list[dict[str, Any]] = []
    area = 0.0
    while area < density * 100.0:
        c = rng.uniform(0.0, 10.0, 2)
        r = float(rng.uniform(0.1, 0.3))
        if np.min(np.hypot(*(keep_clear - c).T)) < r + 0.6:
            continue  # the start, the follower and the goal stay clear
        discs.append({"position": [round(float(c[0]), 6), round(float(c[1]), 6)], "radius": r})
        area += math.pi * r * r
    return _metric_scene(
        f"clutter/{name}",
        f"random discs covering {density:.0%} of a 10 m room, leader and follower",
        start,
        goal,
        discs,
        iterations=600,
        follower=follower,
        tolerance=0.25,
    )


def _clutter(seed: int, worlds: Path | None) -> list[Case]:
    out = []
    for density in DENSITIES:
        for k in range(_FIELDS):
            name = f"d{density:.2f}-s{k:02d}"
            out.append(Case("clutter", name, seed, _clutter_case(name, density, seed)))
    return out


# --------------------------------------------------------------------------------------------
# traps: concave disc walls across the straight path
# --------------------------------------------------------------------------------------------
_WALL_RADIUS = 0.2
_WALL_SPACING = 0.25  # < 2 * (radius + safety distance): no gap a point robot could pass


def _chain(a: Sequence[float], b: Sequence[float]) -> list[list[float]]:
    # disc centres from a to b (both included), at most _WALL_SPACING apart
    n = max(1, math.ceil(math.dist(a, b) / _WALL_SPACING))
    return [[a[0] + (b[0] - a[0]) * i / n, a[1] + (b[1] - a[1]) * i / n] for i in range(n + 1)]


def trap_walls(kind: str, size: float, depth: float) -> list[list[list[float]]]:
    """The polylines of a trap, before rotation, opening towards a robot west of it.

    Parameters
    ----------
    kind : {"U", "V"}
        A U (back wall across the path at x = 6, two arms reaching ``depth`` back towards
        the robot) or a V (apex on the path at x = 6, arms at ``depth`` degrees from the
        path, ``size`` long).
    size : float
        U: width of the back wall; V: length of each arm (metres).
    depth : float
        U: length of the arms (metres); V: half-angle of the V (degrees).

    Returns
    -------
    list of polylines
        Each a list of ``[x, y]`` corner points; the discs sit along them.

    Examples
    --------
    >>> trap_walls("U", 2.0, 1.0)
    [[[5.0, -1.0], [6.0, -1.0], [6.0, 1.0], [5.0, 1.0]]]
    """
    if kind == "U":
        h = size / 2
        return [[[6.0 - depth, -h], [6.0, -h], [6.0, h], [6.0 - depth, h]]]
    a = math.radians(depth)
    dx, dy = size * math.cos(a), size * math.sin(a)
    return [[[6.0 - dx, -dy], [6.0, 0.0], [6.0 - dx, dy]]]


#: The traps' stuck runs are told apart (version 2): besides a standstill, no progress (less
#: than 0.25 m nearer the goal over 10 s while still moving), as measured on BARN runs.
TRAP_DETECTION = {"progress_window": round(10.0 / _METRIC_DT), "progress_threshold": 0.25}


def _traps(seed: int, worlds: Path | None) -> list[Case]:
    out = []
    shapes = [("U", w, d) for w in (2.0, 3.0, 4.0) for d in (1.0, 2.0)]
    shapes += [("V", s, a) for s in (2.0, 3.0) for a in (30.0, 45.0, 60.0)]
    for kind, size, depth in shapes:
        for heading in (0, 90):
            c, s = (1.0, 0.0) if heading == 0 else (0.0, 1.0)
            centres = []
            for line in trap_walls(kind, size, depth):
                for a, b in itertools.pairwise(line):
                    for p in _chain(a, b):
                        q = [round(c * p[0] - s * p[1], 9), round(s * p[0] + c * p[1], 9)]
                        if q not in centres:
                            centres.append(q)
            name = f"{kind}-{size:g}-{depth:g}-h{heading:03d}"
            goal = (10.0 * c, 10.0 * s)
            scene = _metric_scene(
                f"traps/{name}",
                f"{kind}-shaped disc wall across the path at {heading} deg",
                (0.0, 0.0),
                goal,
                [{"position": p, "radius": _WALL_RADIUS} for p in centres],
                iterations=600,
                detection=TRAP_DETECTION,
                version=2,
            )
            out.append(Case("traps", name, seed, scene))
    return out


# --------------------------------------------------------------------------------------------
# peers: scenes of other implementations, and the paper's
# --------------------------------------------------------------------------------------------
#: PythonRobotics' potential-field example: start, goal and point obstacles.
PYTHONROBOTICS_START = (0.0, 10.0)
PYTHONROBOTICS_GOAL = (30.0, 30.0)
PYTHONROBOTICS_OBSTACLES = ((15.0, 25.0), (5.0, 15.0), (20.0, 26.0), (25.0, 25.0))


def _peers(seed: int, worlds: Path | None) -> list[Case]:
    base: dict[str, Any] = {
        "iterations": 200,
        "goal": {"position": list(PYTHONROBOTICS_GOAL)},
        "robots": [_leader(PYTHONROBOTICS_START)],
        "obstacles": [{"position": list(p)} for p in PYTHONROBOTICS_OBSTACLES],
    }
    out = [
        Case(
            "peers",
            "pythonrobotics",
            seed,
            _scenario(
                "peers/pythonrobotics",
                1,
                "PythonRobotics' APF example scene, apfnav's default gains, its 5 m reach",
                forces={"influence_radius": 5.0},
                **base,
            ),
        ),
        Case(
            "peers",
            "pythonrobotics-unbounded",
            seed,
            _scenario(
                "peers/pythonrobotics-unbounded",
                1,
                "PythonRobotics' APF example scene, apfnav's default gains (no cutoff)",
                **base,
            ),
        ),
    ]
    for name in ("paper-1", "paper-2"):
        s = builtin(name)
        out.append(Case("peers", name, seed, s.with_overrides(name=f"peers/{name}")))
    return out


# --------------------------------------------------------------------------------------------
# the registry
# --------------------------------------------------------------------------------------------
def _barn(seed: int, worlds: Path | None) -> list[Case]:
    return barn.cases(worlds, seed=seed, team=False)


def _barn_team(seed: int, worlds: Path | None) -> list[Case]:
    return barn.cases(worlds, seed=seed, team=True)


#: The suites, by name.
SUITES: dict[str, Suite] = {
    s.name: s
    for s in (
        Suite("sarog", 1, "robot, 1-5 obstacles and goal exactly on one line", _sarog),
        Suite("near-sarog", 1, "the sarog lines, obstacles off by 1e-9 to 1 x side", _near_sarog),
        Suite("gnron", 1, "goals near obstacles (GNRON), with Lee, Nam & Hong's layout", _gnron),
        Suite("clutter", 1, "random disc fields of rising density, leader and follower", _clutter),
        Suite("traps", 2, "U- and V-shaped disc walls across the straight path", _traps),
        Suite("peers", 1, "PythonRobotics' APF example scene and the paper's scenarios", _peers),
        Suite("barn", 1, "the BARN worlds, a Jackal-sized robot", _barn, reads_worlds=True),
        Suite(
            "barn-team",
            1,
            "the BARN worlds, a follower 1 m behind the leader",
            _barn_team,
            reads_worlds=True,
        ),
    )
}


def build_suite(
    name: str, *, seed: int = 0, worlds: str | Path | None = None, limit: int | None = None
) -> list[Case]:
    """Build the cases of one suite.

    Parameters
    ----------
    name : str
        One of :data:`SUITES`.
    seed : int, optional
        The benchmark seed (default 0).
    worlds : str or Path, optional
        Folder of BARN world files (BARN suites; default :func:`apfnav.bench.barn.default_worlds`).
    limit : int, optional
        Keep only the first ``limit`` cases.

    Returns
    -------
    list of Case
        The cases, in a fixed order.

    Raises
    ------
    KeyError
        If there is no such suite.

    Examples
    --------
    >>> cases = build_suite("peers")
    >>> [c.case for c in cases]
    ['pythonrobotics', 'pythonrobotics-unbounded', 'paper-1', 'paper-2']
    """
    if name not in SUITES:
        raise KeyError(f"no suite {name!r}; suites: {', '.join(SUITES)}")
    cases = SUITES[name].build(seed, None if worlds is None else Path(worlds))
    return cases if limit is None else cases[:limit]
