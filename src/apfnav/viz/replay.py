"""A run again from its result JSON: the scenario it records, simulated, checked against it.

A result JSON (``apfnav run --json``, a line of ``apfnav batch``) keeps the resolved
``parameters`` of the scenario and the robots' trajectories, not the forces. The simulation
is deterministic, so running those parameters again gives the whole :class:`Result` back;
:func:`replay` does so and refuses a file whose recorded trajectories the replay does not
give bit for bit (another apfnav version, or an edited file).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from apfnav.analysis.result import Result

__all__ = ["replay", "replay_record"]


def replay_record(record: Any, *, source: str) -> Result:
    """Replay one result record (the dictionary of :meth:`apfnav.Result.to_dict`).

    Parameters
    ----------
    record : Any
        The parsed JSON.
    source : str
        Where it came from, for error messages.

    Returns
    -------
    Result
        The run of the recorded parameters.

    Raises
    ------
    ValueError
        If the record has no ``parameters``, they are not a valid scenario, or the replay's
        trajectories differ from the recorded ones.
    """
    from apfnav.engine.simulate import simulate
    from apfnav.world.scenario import parse_scenario

    if not isinstance(record, dict) or not isinstance(record.get("parameters"), dict):
        raise ValueError(f"{source}: not a result JSON (no 'parameters' object)")
    scenario = parse_scenario(record["parameters"], source=f"{source}: parameters")
    result = simulate(scenario)
    stride = int(record.get("trajectory_stride", 1))
    for i, robot in enumerate(record.get("robots", [])):
        kept = robot.get("trajectory") if isinstance(robot, dict) else None
        if kept is None:
            continue
        if not np.array_equal(np.asarray(kept, dtype=np.float64), result.trajectory[::stride, i]):
            raise ValueError(
                f"{source}: robots[{i}].trajectory: differs from a replay of the recorded"
                " parameters (written by another apfnav version, or edited)"
            )
    return result


def replay(path: str | Path) -> Result:
    """Load a result JSON file and replay it (:func:`replay_record`).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Result
        The run.

    Raises
    ------
    ValueError
        If the file cannot be read, is not JSON or not a result JSON, or does not replay.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ValueError(f"{path}: cannot read: {getattr(err, 'strerror', None) or err}") from None
    try:
        record = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON: {err.msg} (line {err.lineno})") from None
    return replay_record(record, source=str(path))
