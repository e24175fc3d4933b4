"""The BARN challenge's own world files, read as apfnav's BARN world records.

The challenge distributes each world as a Gazebo world file, ``world_N.world`` (SDF: one
``unit_cylinder_*`` model per cylinder, its ``pose`` the centre), and its reference path as
``path_files/path_N.npy`` (grid cells of the 0.15 m occupancy grid the world was generated
from). :func:`read_world` turns such a pair into the same record as a JSON world file (see
:mod:`apfnav.bench.barn`), with the challenge protocol's start, goal, tolerance, time limit and
speed, and the reference path's length computed as the challenge's evaluation script does
(the cells mapped to metres, the start and the goal added at both ends), rounded to the
micrometre. On worlds 0–149 this gives exactly the project's JSON world files, so
``apfnav bench barn --worlds DIR`` runs the same on a folder of either kind, and the
challenge's worlds 150–299, which no apfnav parameter was chosen on, can be measured as they
are published.
"""

from __future__ import annotations

import io
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from apfnav.world.base import LIMIT
from apfnav.world.files import read_bounded
from apfnav.world.scenario import ScenarioError

__all__ = ["GOAL_OFFSET", "START", "path_length", "read_world", "world_index"]

#: The protocol's start (m, world frame) and the goal's offset from it (m).
START = (-2.25, 3.0)
GOAL_OFFSET = (0.0, 10.0)
#: The cylinders' radius (m), also the half cell of the grid the reference paths are in.
_CELL_RADIUS = 0.075
_PROTOCOL = {"goal_tolerance": 1.0, "time_limit_s": 100.0, "max_speed": 2.0}
_NAME = re.compile(r"world_(\d+)")


def world_index(path: Path) -> int:
    """The world's index from its file name (``world_17.world`` → 17).

    Parameters
    ----------
    path : Path
        The world file.

    Returns
    -------
    int
        The index.

    Raises
    ------
    ScenarioError
        If the name is not ``world_N.world``.
    """
    match = _NAME.fullmatch(path.stem)
    if match is None:
        raise ScenarioError("a BARN world file is named world_N.world", source=str(path))
    return int(match.group(1))


def path_length(cells: Any) -> float:
    """Length (m) of a reference path given in grid cells, from the start to the goal.

    Parameters
    ----------
    cells : array_like, shape (n, 2)
        The path's cells (row, column), as in ``path_N.npy``.

    Returns
    -------
    float
        The polyline's length through the start, the cells' centres and the goal, in the
        challenge's world frame.

    Examples
    --------
    >>> round(path_length([[15, 0], [15, 66]]), 6)  # start, (-2.325, 5.075), (-2.325, 14.975), goal
    13.952779
    """
    c = np.asarray(cells, dtype=np.float64).reshape(-1, 2)
    r = _CELL_RADIUS
    x = c[:, 0] * (2 * r) - r - 30 * (2 * r)
    y = c[:, 1] * (2 * r) + r + 5
    gx, gy = START[0] + GOAL_OFFSET[0], START[1] + GOAL_OFFSET[1]
    px = [START[0], *x.tolist(), gx]
    py = [START[1], *y.tolist(), gy]
    return float(sum(math.hypot(px[k + 1] - px[k], py[k + 1] - py[k]) for k in range(len(px) - 1)))


def _cylinders(path: Path) -> tuple[list[list[float]], float]:
    try:
        root = ET.fromstring(read_bounded(path))
    except ET.ParseError as err:
        raise ScenarioError(f"cannot read the world file: {err}", source=str(path)) from None
    world = root.find("world")
    if world is None:
        raise ScenarioError("no <world> element (not a Gazebo world file)", source=str(path))
    centres: list[list[float]] = []
    radii = set()
    for model in world.findall("model"):
        if not model.get("name", "").startswith("unit_cylinder"):
            continue
        name = model.get("name", "")
        pose = model.findtext("pose")
        radius = model.findtext("link/collision/geometry/cylinder/radius")
        try:
            x, y = (float(v) for v in (pose or "").split()[:2])
            r = float(radius or "")
        except ValueError:
            raise ScenarioError(
                "a cylinder needs a numeric pose and radius", field=name, source=str(path)
            ) from None
        if not all(math.isfinite(v) and abs(v) <= LIMIT for v in (x, y, r)) or r < 0:
            raise ScenarioError(
                f"a cylinder's pose and radius are finite (at most {LIMIT:g} in magnitude),"
                " its radius at least 0",
                field=name,
                source=str(path),
            )
        radii.add(r)
        centres.append([x, y])
    if not centres:
        raise ScenarioError("the world has no unit_cylinder model", source=str(path))
    if len(radii) != 1:
        raise ScenarioError(f"cylinders of several radii {sorted(radii)}", source=str(path))
    return centres, radii.pop()


#: Most cells of a reference path read (the challenge's grid has fewer than 2,000).
MAX_CELLS = 1_000_000


def _cells(cells_file: Path) -> NDArray[np.float64]:
    # the (n, 2) cells of a path file: real, finite, at most LIMIT in magnitude
    source = str(cells_file)
    try:
        raw = read_bounded(cells_file, source=source)
    except ScenarioError as err:
        raise ScenarioError(f"the world's reference path: {err.reason}", source=source) from None
    try:
        cells = np.load(io.BytesIO(raw), allow_pickle=False)
    except (OSError, ValueError, EOFError) as err:
        raise ScenarioError(
            f"cannot read the world's reference path: {' '.join(str(err).split())}", source=source
        ) from None
    if not isinstance(cells, np.ndarray) or cells.ndim != 2 or cells.shape[1] != 2:
        raise ScenarioError("a reference path is an (n, 2) array of cells", source=source)
    if cells.dtype.kind not in "iuf":
        raise ScenarioError(
            f"a reference path's cells are real numbers (integers or floats), not {cells.dtype}",
            source=source,
        )
    if not 1 <= cells.shape[0] <= MAX_CELLS:
        raise ScenarioError(
            f"a reference path has at least one cell and at most {MAX_CELLS}", source=source
        )
    out = cells.astype(np.float64)
    if not (np.all(np.isfinite(out)) and np.all(np.abs(out) <= LIMIT)):
        raise ScenarioError(
            f"a reference path's cells are finite, at most {LIMIT:g} in magnitude", source=source
        )
    return out


def read_world(path: str | Path) -> dict[str, Any]:
    """Read a challenge world file and its reference path as a BARN world record.

    Parameters
    ----------
    path : str or Path
        ``world_N.world``; its path is ``path_files/path_N.npy`` beside it.

    Returns
    -------
    dict
        The keys of a JSON world file: ``world``, ``obstacles``, ``obstacle_radius``,
        ``start``, ``goal``, ``goal_tolerance``, ``optimal_path_length``, ``time_limit_s``,
        ``max_speed``.

    Raises
    ------
    ScenarioError
        If the world file or its path file is missing or malformed, naming the file (and
        the cylinder): a path file is an (n, 2) array of 1 to :data:`MAX_CELLS` real,
        finite cells; a cylinder's pose and radius are finite.
    """
    path = Path(path)
    index = world_index(path)
    obstacles, radius = _cylinders(path)
    cells = _cells(path.parent / "path_files" / f"path_{index}.npy")
    goal = [START[0] + GOAL_OFFSET[0], START[1] + GOAL_OFFSET[1]]
    return {
        "world": index,
        "obstacles": obstacles,
        "obstacle_radius": radius,
        "start": list(START),
        "goal": goal,
        "optimal_path_length": round(path_length(cells), 6),
        **_PROTOCOL,
    }
