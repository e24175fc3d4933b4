"""The BARN worlds as apfnav scenarios, and the challenge's score.

The BARN world files (one JSON document per world: ``world``, ``obstacles``,
``obstacle_radius``, ``start``, ``goal``, ``goal_tolerance``, ``optimal_path_length``,
``time_limit_s``, ``max_speed``) describe the cylinders of each world of the BARN navigation
challenge (Perille et al., "Benchmarking Metric Ground Navigation", 2020) and its protocol: a
run succeeds when the robot gets within the goal tolerance (1 m) with no collision within the
time limit (100 s). The challenge's own files (``world_N.world`` with
``path_files/path_N.npy``) are read as well (:mod:`apfnav.bench.barn_native`), so its worlds
150–299, on which no apfnav parameter was chosen, run as published. :func:`load_world`
converts one world:

* each cylinder is a disc obstacle of the file's radius (0.075 m);
* the robot is a Jackal-sized disc, ``robots[].radius`` = :data:`ROBOT_RADIUS` (0.335 m,
  circumscribed): clearance, collisions and the repulsion are measured between the robot's
  disc and the cylinders' (the safety distance is 0, no extra margin);
* stuck runs are told apart: a standstill over ``stall_window_s`` and, as measured, no
  progress (less than ``progress_threshold`` m nearer the goal over ``progress_window_s``
  while still moving: ``stall_kind = "no_progress"``);
* the top speed 2 m/s is the attraction's gain (``k_a = 2``: a free robot moves at 2 m/s)
  and a speed limit (``max_step = 2 m/s × dt``); the time limit gives ``iterations = 100 s /
  dt``.

The gains (:data:`PARAMETERS`) were chosen on worlds 0–149 only and are used unchanged on
any other folder of world files: see the README's "Benchmarks" section.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from apfnav.bench import barn_native
from apfnav.bench.cases import Case
from apfnav.world.scenario import Scenario, ScenarioError, parse_scenario

__all__ = [
    "PARAMETERS",
    "ROBOT_RADIUS",
    "case_name",
    "cases",
    "default_worlds",
    "load_world",
    "score",
    "world_files",
]

#: Circumscribed radius of the challenge's robot (a Clearpath Jackal, about 0.51 × 0.43 m).
ROBOT_RADIUS = 0.335
#: Time step, gains and detection of the BARN scenarios (chosen on worlds 0–149 only).
PARAMETERS: dict[str, float] = {
    "dt": 0.02,  # s: 4 cm per step at 2 m/s
    "k_r": 0.01,
    "epsilon": 1e-3,
    "influence_reach": 1.0,  # m: the influence radius, from the robot's disc to a cylinder's
    "stall_window_s": 1.0,  # a standstill: less than stall_threshold m over this window
    "stall_threshold": 0.02,  # m
    "progress_window_s": 10.0,  # no progress: less than progress_threshold m nearer the goal
    "progress_threshold": 0.25,  # m over that window while still moving
}
#: The follower of ``barn-team``: this far behind the leader (m), and its ``min_distance``.
FOLLOWER_OFFSET = 1.0
_KEYS = {
    "world": int,
    "obstacles": list,
    "obstacle_radius": float,
    "start": list,
    "goal": list,
    "goal_tolerance": float,
    "optimal_path_length": float,
    "time_limit_s": float,
    "max_speed": float,
}


def default_worlds() -> Path:
    """The default folder of BARN world files: worlds 0–149, shipped in the package.

    The folder ``apfnav/bench/data/barn`` holds the challenge's worlds 0–149 as JSON world
    files (``worlds/world_NNN.json``), with their licence (``LICENSE-BARN``, MIT) and a
    ``README.md`` that says where they come from.

    Returns
    -------
    Path
        The packaged folder (inside the installed package, or the source tree's ``src/``).
    """
    return Path(__file__).resolve().parent / "data" / "barn"


def world_files(folder: str | Path | None = None) -> list[Path]:
    """The world files of a folder (or of its ``worlds/``), sorted.

    A folder's JSON world files (by name), or else the challenge's own ``world_N.world``
    files (by index, each read with its ``path_files/path_N.npy``: see
    :mod:`apfnav.bench.barn_native`).

    Parameters
    ----------
    folder : str or Path, optional
        Default :func:`default_worlds`.

    Returns
    -------
    list of Path
        The files, sorted by name.

    Raises
    ------
    ScenarioError
        If the folder does not exist or holds no world file.
    """
    path = default_worlds() if folder is None else Path(folder)
    if not path.is_dir():
        raise ScenarioError(
            "no such folder of BARN world files (give --worlds DIR)", source=str(path)
        )
    for where in (path, path / "worlds"):
        files = sorted(where.glob("*.json"))
        if not files:  # the challenge's own files, in world order (world_2 before world_10)
            files = sorted(where.glob("world_*.world"), key=barn_native.world_index)
        if files:
            return files
    raise ScenarioError(
        "the folder holds no BARN world file (*.json, or the challenge's world_N.world)",
        source=str(path),
    )


def case_name(path: Path) -> str:
    """A world file's case name: ``world_000`` (three digits) for either kind of file.

    Parameters
    ----------
    path : Path
        A JSON world file or a challenge ``world_N.world``.

    Returns
    -------
    str
        The JSON file's stem, or ``world_`` and the index in three digits.
    """
    if path.suffix == ".world":
        return f"world_{barn_native.world_index(path):03d}"
    return path.stem


def _read(path: Path) -> dict[str, Any]:
    if path.suffix == ".world":
        return barn_native.read_world(path)
    try:
        data = json.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"cannot read the world file: {err}", source=str(path)) from None
    except json.JSONDecodeError as err:
        raise ScenarioError(f"not JSON: {err.msg} (line {err.lineno})", source=str(path)) from None
    if not isinstance(data, dict):
        raise ScenarioError("a world file is a JSON object", source=str(path))
    for key, kind in _KEYS.items():
        if key not in data:
            raise ScenarioError("missing key", field=key, source=str(path))
        value = data[key]
        ok = isinstance(value, kind) or (kind is float and isinstance(value, int))
        if not ok or isinstance(value, bool):
            raise ScenarioError(f"must be {kind.__name__}", field=key, source=str(path))
    if not data["optimal_path_length"] > 0:
        raise ScenarioError("must be positive", field="optimal_path_length", source=str(path))
    return data


def load_world(
    path: str | Path, *, team: bool = False, parameters: dict[str, float] | None = None
) -> Scenario:
    """Convert one BARN world file to a scenario (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The world file.
    team : bool, optional
        Add a follower :data:`FOLLOWER_OFFSET` behind the leader (``barn-team``).
    parameters : dict, optional
        Replace some of :data:`PARAMETERS` (to study them; the benchmark uses the defaults).

    Returns
    -------
    Scenario
        The validated scenario, method ``perpendicular``, side ``right`` (a benchmark
        method sets its own).

    Raises
    ------
    ScenarioError
        If the file is unreadable or not a valid world, naming the file and the field.
    """
    path = Path(path)
    return _scenario(path, _read(path), team, parameters)


def _scenario(
    path: Path, w: dict[str, Any], team: bool, parameters: dict[str, float] | None
) -> Scenario:
    # the scenario of a world record read from ``path`` (see load_world)
    p = PARAMETERS | (parameters or {})
    dt = p["dt"]
    iterations = round(w["time_limit_s"] / dt)
    speed = float(w["max_speed"])
    sx, sy = w["start"]
    gx, gy = w["goal"]
    heading = math.atan2(gy - sy, gx - sx)  # the follower sits behind, away from the goal
    robot = {"k_a": speed, "max_step": speed * dt, "radius": ROBOT_RADIUS}
    robots: list[dict[str, Any]] = [
        {"name": "leader", "role": "leader", "start": [sx, sy], **robot}
    ]
    if team:
        fx = round(sx - FOLLOWER_OFFSET * math.cos(heading), 12)
        fy = round(sy - FOLLOWER_OFFSET * math.sin(heading), 12)
        robots.append(
            {
                "name": "follower",
                "role": "follower",
                "follows": "leader",
                "start": [fx, fy],
                "min_distance": FOLLOWER_OFFSET,
                **robot,
            }
        )
    data = {
        "name": f"barn/{case_name(path)}" + ("-team" if team else ""),
        "version": 1,
        "description": f"BARN world {w['world']}, a Jackal-sized disc",
        "iterations": iterations,
        "dt": dt,
        "forces": {
            "k_r": p["k_r"],
            "safety_distance": 0.0,
            "epsilon": p["epsilon"],
            "influence_radius": p["influence_reach"],
        },
        "goal": {"position": [gx, gy], "tolerance": w["goal_tolerance"]},
        "robots": robots,
        "obstacles": [
            {"position": list(o), "radius": float(w["obstacle_radius"])} for o in w["obstacles"]
        ],
        "detection": {
            "stall_window": max(1, round(p["stall_window_s"] / dt)),
            "stall_threshold": p["stall_threshold"],
            "progress_window": max(1, round(p["progress_window_s"] / dt)),
            "progress_threshold": p["progress_threshold"],
        },
    }
    return parse_scenario(data, source=str(path))


def optimal_path_length(path: str | Path) -> float:
    """The world's reference path length, in metres (from its file).

    Parameters
    ----------
    path : str or Path
        The world file.

    Returns
    -------
    float
        ``optimal_path_length``.
    """
    return float(_read(Path(path))["optimal_path_length"])


def score(success: bool, time_s: float | None, optimal_path_length: float) -> float:
    """The BARN challenge's score of one run.

    ``success * optimal_time / clip(actual_time, 2 * optimal_time, 8 * optimal_time)``,
    with ``optimal_time = optimal_path_length / 2`` (seconds at 2 m/s): at most 0.5 (a run
    in twice the optimal time or less), 0.125 at eight times the optimal time or more, 0 for
    a failed run.

    Parameters
    ----------
    success : bool
        Whether the run succeeded (at the goal, no collision, within the limit).
    time_s : float or None
        Time to the goal, seconds (ignored when the run failed).
    optimal_path_length : float
        The world's reference path length, metres.

    Returns
    -------
    float
        The score.

    Examples
    --------
    >>> score(True, 10.0, 10.0)  # optimal time 5 s: 5 / clip(10, 10, 40)
    0.5
    >>> score(True, 20.0, 10.0), score(True, 100.0, 10.0), score(False, 10.0, 10.0)
    (0.25, 0.125, 0.0)
    """
    if not success or time_s is None:
        return 0.0
    optimal = optimal_path_length / 2.0
    return optimal / min(max(time_s, 2.0 * optimal), 8.0 * optimal)


def cases(folder: str | Path | None, *, seed: int = 0, team: bool = False) -> list[Case]:
    """One case per world file of a folder.

    Parameters
    ----------
    folder : str or Path or None
        The world files' folder (default :func:`default_worlds`).
    seed : int, optional
        The benchmark seed, recorded in each case.
    team : bool, optional
        Leader and follower (``barn-team``).

    Returns
    -------
    list of Case
        In file-name order; ``case`` is the file's stem (``world_000``).
    """
    suite = "barn-team" if team else "barn"
    out = []
    for path in world_files(folder):
        w = _read(path)  # once: a challenge world file is a few hundred kB of XML
        s = _scenario(path, w, team, None)
        length = float(w["optimal_path_length"])
        out.append(Case(suite, case_name(path), seed, s, length, team=team))
    return out
