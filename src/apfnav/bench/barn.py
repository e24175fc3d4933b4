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

import difflib
import math
from pathlib import Path
from typing import Any

from apfnav.bench import barn_native
from apfnav.bench.cases import Case
from apfnav.world.base import LIMIT
from apfnav.world.files import parse_text, read_bounded
from apfnav.world.scenario import Scenario, ScenarioError, parse_scenario

__all__ = [
    "PARAMETERS",
    "ROBOT_RADIUS",
    "case_name",
    "cases",
    "check_record",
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
#: The keys of a world record, in the order of the files.
_KEYS = (
    "world",
    "obstacle_radius",
    "obstacles",
    "start",
    "goal",
    "goal_tolerance",
    "optimal_path_length",
    "time_limit_s",
    "max_speed",
)
#: Most iterations a scenario may have (the schema's bound on ``iterations``).
_MAX_ITERATIONS = next(
    int(m.le) for m in Scenario.model_fields["iterations"].metadata if getattr(m, "le", None)
)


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
            seen: dict[str, Path] = {}
            for f in files:  # world_1.world and world_01.world: one case, read twice
                first = seen.setdefault(case_name(f), f)
                if first != f:
                    raise ScenarioError(
                        f"{first.name} and {f.name} are both case {case_name(f)}",
                        field="world",
                        source=str(f),
                    )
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
    # one world record, from either kind of file, checked key by key (check_record)
    if path.suffix == ".world":
        return check_record(barn_native.read_world(path), str(path))
    raw = read_bounded(path)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ScenarioError(f"not UTF-8 text (byte {err.start})", source=str(path)) from None
    return check_record(parse_text(text, "json", source=str(path)), str(path))


def _number(value: Any, key: str, source: str, *, least: float | None = 0.0) -> float:
    # a finite number (not a boolean), |value| <= LIMIT, above ``least`` (None: any sign)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(
            f"must be a number, not {type(value).__name__}", field=key, source=source
        )
    if not (abs(value) <= LIMIT and math.isfinite(value)):  # a huge int: no float overflow
        raise ScenarioError(
            f"must be finite, at most {LIMIT:g} in magnitude", field=key, source=source
        )
    if least is not None and not value > least:
        raise ScenarioError(f"must be greater than {least:g}", field=key, source=source)
    return float(value)


def _point(value: Any, key: str, source: str) -> list[float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ScenarioError("must be a pair [x, y] of numbers", field=key, source=source)
    return [_number(v, key, source, least=None) for v in value]


def check_record(data: Any, source: str) -> dict[str, Any]:
    """Check a world record (a parsed JSON world file, or a challenge file's record).

    Every key of the format must be there and no other; ``world`` is an index (an integer,
    0 to ``LIMIT``); ``obstacles`` a list of ``[x, y]`` pairs; ``start`` and ``goal`` pairs;
    ``obstacle_radius`` at least 0; ``goal_tolerance``, ``optimal_path_length``,
    ``time_limit_s`` and ``max_speed`` positive. Every number is finite, at most
    :data:`apfnav.world.base.LIMIT` in magnitude, and not a boolean.

    Parameters
    ----------
    data : Any
        The parsed record.
    source : str
        The file, for error messages.

    Returns
    -------
    dict
        The record, its numbers as floats (``world`` an int).

    Raises
    ------
    ScenarioError
        Naming the file, the key (``obstacles[3]``) and the reason.
    """
    if not isinstance(data, dict):
        raise ScenarioError("a world file is a JSON object", source=source)
    for key in data:
        if key not in _KEYS:
            close = difflib.get_close_matches(str(key), _KEYS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ScenarioError(f"unknown key{hint}", field=str(key), source=source)
    for key in _KEYS:
        if key not in data:
            raise ScenarioError("missing key", field=key, source=source)
    world = data["world"]
    if isinstance(world, bool) or not isinstance(world, int) or not 0 <= world <= LIMIT:
        raise ScenarioError(
            f"must be a world index, an integer from 0 to {LIMIT:g}", field="world", source=source
        )
    obstacles = data["obstacles"]
    if not isinstance(obstacles, list):
        raise ScenarioError("must be a list of [x, y] pairs", field="obstacles", source=source)
    out: dict[str, Any] = {
        "world": world,
        "obstacle_radius": _number(data["obstacle_radius"], "obstacle_radius", source, least=None),
        "obstacles": [_point(o, f"obstacles[{i}]", source) for i, o in enumerate(obstacles)],
        "start": _point(data["start"], "start", source),
        "goal": _point(data["goal"], "goal", source),
    }
    if out["obstacle_radius"] < 0:
        raise ScenarioError("must be at least 0", field="obstacle_radius", source=source)
    for key in ("goal_tolerance", "optimal_path_length", "time_limit_s", "max_speed"):
        out[key] = _number(data[key], key, source)
    return out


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
    if not 1 <= iterations <= _MAX_ITERATIONS:
        raise ScenarioError(
            f"gives {iterations} steps of {dt:g} s (1 to {_MAX_ITERATIONS} allowed)",
            field="time_limit_s",
            source=str(path),
        )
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
    seen: dict[int, Path] = {}
    for path in world_files(folder):
        w = _read(path)  # once: a challenge world file is a few hundred kB of XML
        first = seen.setdefault(w["world"], path)
        if first != path:
            raise ScenarioError(
                f"world {w['world']} is also {first.name}: a folder holds each world once",
                field="world",
                source=str(path),
            )
        s = _scenario(path, w, team, None)
        length = float(w["optimal_path_length"])
        out.append(Case(suite, case_name(path), seed, s, length, team=team))
    return out
