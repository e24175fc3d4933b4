"""What the batch engine writes for each scenario it ran: kept rows and metrics, in one place.

Both layouts of the batch engine (:mod:`apfnav.engine.batch`, one scenario at a time, and
:mod:`apfnav.engine.lane_blocks`, many small ones side by side) hand each finished scenario's
trajectory, forces and headings to :func:`finish`, which keeps the rows the record option asks
for and computes the metrics, so the two layouts cannot differ in what they write.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numba
import numba.extending
import numpy as np
from numpy.typing import NDArray

from apfnav.engine.results import _EVERY, _FULL
from apfnav.physics import metrics, structs

__all__ = ["Outputs", "finish", "place", "scratch"]


class Outputs(NamedTuple):
    """What the batch entry writes, and how (one place for every output of a batch)."""

    mode: int  # _FULL, _EVERY or _METRICS
    stride: int  # keep positions and forces 0, stride, 2 stride, ...
    with_metrics: bool
    trajectories: NDArray[Any]  # flat, in the run's precision (which it sets)
    trajectory_offsets: NDArray[np.int64]  # scenario b's kept positions start here
    forces: NDArray[Any]
    force_offsets: NDArray[np.int64]
    headings: NDArray[Any]  # flat, as the trajectories: one value per kept robot position
    heading_offsets: NDArray[np.int64]
    metrics: NDArray[np.float64]  # (sum R_b, len(METRIC_NAMES))
    iterations_run: NDArray[np.int64]  # (B,)


def _as_float64(trajectory: NDArray[Any], scratch: NDArray[np.float64]) -> NDArray[np.float64]:
    """The trajectory in float64: itself, or (float32) its exact copy in ``scratch``."""
    return np.asarray(trajectory, dtype=np.float64)


@numba.extending.overload(_as_float64, inline="always")
def _as_float64_overload(trajectory: Any, scratch: Any) -> Any:
    if trajectory.dtype == numba.types.float64:

        def same(trajectory: Any, scratch: Any) -> Any:
            return trajectory

        return same

    def upcast(trajectory: Any, scratch: Any) -> Any:
        out = scratch[: trajectory.size].reshape(trajectory.shape)
        for k in range(trajectory.shape[0]):
            for r in range(trajectory.shape[1]):
                out[k, r, 0] = trajectory[k, r, 0]
                out[k, r, 1] = trajectory[k, r, 1]
        return out

    if trajectory.ndim == 2:  # headings

        def upcast2(trajectory: Any, scratch: Any) -> Any:
            out = scratch[: trajectory.size].reshape(trajectory.shape)
            for k in range(trajectory.shape[0]):
                for r in range(trajectory.shape[1]):
                    out[k, r] = trajectory[k, r]
            return out

        return upcast2

    return upcast


@numba.njit(cache=True, nogil=True, inline="always")
def finish(
    mode: int,
    stride: int,
    with_metrics: bool,
    n: int,
    trajectory: NDArray[Any],
    force: NDArray[Any],
    heading: NDArray[Any],
    traj_out: NDArray[Any],
    t0: int,
    force_out: NDArray[Any],
    f0: int,
    head_out: NDArray[Any],
    h0: int,
    team: NDArray[Any],
    world: structs.Obstacles,
    sc: NDArray[Any],
    rows: NDArray[np.float64],
    scratch_64: NDArray[np.float64],
    scratch_h64: NDArray[np.float64],
) -> None:
    """Keep one finished scenario's rows (``record="every:K"``) and compute its metrics.

    Parameters
    ----------
    mode, stride, with_metrics
        As in :class:`Outputs`.
    n : int
        Iterations the scenario ran.
    trajectory, force, heading : ndarray
        Its whole run, ``(N + 1, R, 2)``, ``(N, R, 2)`` and ``(N + 1, R)``.
    traj_out, force_out, head_out : ndarray
        The flat kept rows of the batch; the scenario's start at ``t0``, ``f0`` and ``h0``.
    team, world, sc
        Its robots, obstacles and one-row scalars table.
    rows : ndarray of float64, shape (R, len(METRIC_NAMES))
        Written: its metrics (when ``with_metrics``).
    scratch_64, scratch_h64 : ndarray of float64
        Room for a float64 copy of a float32 run (its trajectory and headings).

    Returns
    -------
    None
        The results are written into the outputs.
    """
    n_r = trajectory.shape[1]
    if mode == _EVERY:
        t_at = t0
        for k in range(0, n + 1, stride):
            for r in range(n_r):
                traj_out[t_at] = trajectory[k, r, 0]
                traj_out[t_at + 1] = trajectory[k, r, 1]
                t_at += 2
        if head_out.shape[0] > 0:  # headings kept (some robot turns)
            h_at = h0
            for k in range(0, n + 1, stride):
                for r in range(n_r):
                    head_out[h_at] = heading[k, r]
                    h_at += 1
        f_at = f0
        for k in range(0, n, stride):
            for r in range(n_r):
                force_out[f_at] = force[k, r, 0]
                force_out[f_at + 1] = force[k, r, 1]
                f_at += 2
    if with_metrics:
        metrics.compute(
            _as_float64(trajectory[: n + 1], scratch_64),
            team,
            world,
            sc,
            rows,
            _as_float64(heading[: n + 1], scratch_h64),
        )


@numba.njit(cache=True, nogil=True, inline="always")
def scratch(
    need: int, rows: bool, headings: bool, like: NDArray[Any]
) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any], NDArray[np.float64], NDArray[np.float64]]:
    """A thread's buffers for one scenario at a time, of ``need`` numbers of its trajectory.

    Parameters
    ----------
    need : int
        Numbers of the largest trajectory (``(N + 1) R 2``) the thread will run.
    rows : bool
        Whether the trajectories and forces need room (they are not written in place).
    headings : bool
        Whether the headings need room.
    like : ndarray
        An array of the run's precision.

    Returns
    -------
    tuple of ndarray
        Room for a trajectory, its forces and its headings, in the run's precision, and for
        a float64 copy of a float32 trajectory and its headings (empty where not needed).
    """
    single = like.itemsize == 4
    return (
        np.empty(need if rows else 0, dtype=like.dtype),
        np.empty(need if rows else 0, dtype=like.dtype),
        np.empty(need // 2 if headings else 0, dtype=like.dtype),
        np.empty(need if single else 0, dtype=np.float64),
        np.empty(need // 2 if single else 0, dtype=np.float64),
    )


@numba.njit(cache=True, nogil=True, inline="always")
def place(
    b: int,
    n: int,
    n_r: int,
    mode: int,
    own_h: bool,
    out: tuple[
        NDArray[Any],
        NDArray[np.int64],
        NDArray[Any],
        NDArray[np.int64],
        NDArray[Any],
        NDArray[np.int64],
    ],
    room: tuple[NDArray[Any], NDArray[Any], NDArray[Any]],
) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any], int, int, int]:
    """Where scenario ``b``'s run is written: in place in the kept rows, or in scratch.

    Parameters
    ----------
    b, n, n_r : int
        The scenario, its iterations and its robots.
    mode : int
        The record mode (:class:`Outputs`); with ``record="full"`` the trajectory and forces
        are written in place.
    own_h : bool
        Whether the headings are written in place (kept, with ``record="full"``).
    out : tuple of ndarray
        The kept trajectories, forces and headings, each with its offsets.
    room : tuple of ndarray
        The thread's scratch for a trajectory, its forces and its headings (:func:`scratch`).

    Returns
    -------
    tuple
        The trajectory ``(N + 1, R, 2)``, forces ``(N, R, 2)`` and headings ``(N + 1, R)``
        to write, and the scenario's offsets into the three kept buffers.
    """
    traj_out, traj_off, force_out, force_off, head_out, head_off = out
    scratch_t, scratch_f, scratch_h = room
    size_t = (n + 1) * n_r * 2
    size_f = n * n_r * 2
    t0 = traj_off[b]
    f0 = force_off[b]
    h0 = head_off[b]
    if mode == _FULL:
        trajectory = traj_out[t0 : t0 + size_t].reshape((n + 1, n_r, 2))
        force = force_out[f0 : f0 + size_f].reshape((n, n_r, 2))
    else:
        trajectory = scratch_t[:size_t].reshape((n + 1, n_r, 2))
        force = scratch_f[:size_f].reshape((n, n_r, 2))
    if own_h:
        heading = head_out[h0 : h0 + size_t // 2].reshape((n + 1, n_r))
    else:
        heading = scratch_h[: size_t // 2].reshape((n + 1, n_r))
    return trajectory, force, heading, t0, f0, h0
