"""A run again from its result JSON: the scenario it records, simulated, checked against it.

A result JSON (``apfnav run --json``, a line of ``apfnav batch``) keeps the resolved
``parameters`` of the scenario and the robots' trajectories, not the forces. The simulation
is deterministic, so running those parameters again gives the whole :class:`Result` back;
:func:`replay` does so and refuses a file whose recorded trajectories the replay does not
give bit for bit (another apfnav version, or an edited file).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from apfnav.viz.tables import check_result, read_json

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
    ScenarioError
        If the record has no ``parameters``, they are not a valid scenario, it holds what a
        result does not (:func:`apfnav.viz.tables.check_result`), or the replay's
        trajectories differ from the recorded ones.
    """
    from apfnav.engine.simulate import simulate
    from apfnav.world.scenario import ScenarioError, parse_scenario

    if not isinstance(record, dict) or not isinstance(record.get("parameters"), dict):
        raise ScenarioError("not a result JSON (no 'parameters' object)", source=source)
    check_result(record, source)
    scenario = parse_scenario(record["parameters"], source=f"{source}: parameters")
    result = simulate(scenario)
    stride = record.get("trajectory_stride", 1)
    for i, robot in enumerate(record["robots"]):
        kept = robot.get("trajectory") if isinstance(robot, dict) else None
        if kept is None:
            continue
        if not _same(kept, result.trajectory[::stride, i]):
            raise ScenarioError(
                "differs from a replay of the recorded parameters (written by another apfnav"
                " version, or edited)",
                field=f"robots[{i}].trajectory",
                source=source,
            )
    return result


def _same(kept: Any, replayed: Any) -> bool:
    # a recorded trajectory that is not an array of numbers of the replay's shape differs
    try:
        return bool(np.array_equal(np.asarray(kept, dtype=np.float64), replayed))
    except (TypeError, ValueError):
        return False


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
    ScenarioError
        If the file cannot be read, is not JSON or not a result JSON, or does not replay.
    """
    return replay_record(read_json(Path(path)), source=str(path))
