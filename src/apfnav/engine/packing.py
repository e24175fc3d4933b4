"""Many scenarios as one set of packed arrays, the input of the batch engine.

Scenarios of different sizes are stored back to back ("packed", like a sparse matrix's rows):
robot ``r`` of scenario ``b`` is row ``robot_offsets[b] + r`` of the robot arrays, obstacle
``m`` is row ``obstacle_offsets[b] + m`` of the obstacle arrays. Each scenario's slice holds
exactly its own robots and obstacles: padding is never needed, so nothing masked can ever
enter a sum, and a scenario's slices are the very arrays :func:`apfnav.simulate` would pass
to the compiled loop. :meth:`ScenarioBatch.from_arrays` takes the padded form (``(B, M, 2)``
with per-scenario counts) that Monte Carlo code produces and packs it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfnav.engine.simulate import detection_row, resolve, to_arrays
from apfnav.physics import kernel
from apfnav.physics.laws import side_code
from apfnav.world.scenario import Detection, Scenario

__all__ = ["ScenarioBatch"]


def _offsets(counts: NDArray[np.int64]) -> NDArray[np.int64]:
    out = np.zeros(counts.shape[0] + 1, dtype=np.int64)
    np.cumsum(counts, out=out[1:])
    return out


@dataclass(frozen=True, eq=False)
class ScenarioBatch:
    """``B`` scenarios as packed arrays (see the module docstring for the layout).

    Attributes
    ----------
    start, target, k_a, min_distance, max_step : ndarray
        Robot arrays, ``(sum R_b, 2)`` and ``(sum R_b,)``; ``target`` holds indices local
        to the scenario (``-1`` for the leader).
    robot_offsets : ndarray of int64, shape (B + 1,)
        Scenario ``b``'s robots are rows ``robot_offsets[b]:robot_offsets[b + 1]``.
    obstacles, radius : ndarray
        Obstacle arrays, ``(sum M_b, 2)`` and ``(sum M_b,)``.
    obstacle_offsets : ndarray of int64, shape (B + 1,)
        Scenario ``b``'s obstacles are rows ``obstacle_offsets[b]:obstacle_offsets[b + 1]``.
    params : ndarray, shape (B, len(PARAM_NAMES))
        One parameter vector per scenario, see :data:`apfnav.physics.kernel.PARAM_NAMES`.
    iterations : ndarray of int64, shape (B,)
        Iterations per scenario.
    detection : ndarray, shape (B, len(DETECTION_NAMES))
        Stall and oscillation detection per scenario, columns :data:`DETECTION_NAMES`
        (``stop_at_stall`` as 0 or 1); the defaults of :class:`apfnav.world.scenario.Detection`
        when omitted.
    scenarios : tuple of Scenario, optional
        The scenarios themselves, when the batch was built from them.
    """

    start: NDArray[np.float64]
    target: NDArray[np.int64]
    k_a: NDArray[np.float64]
    min_distance: NDArray[np.float64]
    max_step: NDArray[np.float64]
    robot_offsets: NDArray[np.int64]
    obstacles: NDArray[np.float64]
    radius: NDArray[np.float64]
    obstacle_offsets: NDArray[np.int64]
    params: NDArray[np.float64]
    iterations: NDArray[np.int64]
    detection: NDArray[np.float64] | None = None
    scenarios: tuple[Scenario, ...] | None = None

    def __post_init__(self) -> None:
        if self.detection is None:
            row = detection_row(Detection())
            object.__setattr__(self, "detection", np.tile(row, (len(self), 1)))

    def __len__(self) -> int:
        return int(self.iterations.shape[0])

    @property
    def n_robots(self) -> NDArray[np.int64]:
        """Robots per scenario, shape ``(B,)``."""
        return np.diff(self.robot_offsets)

    @property
    def n_obstacles(self) -> NDArray[np.int64]:
        """Obstacles per scenario, shape ``(B,)``."""
        return np.diff(self.obstacle_offsets)

    @property
    def interactions(self) -> int:
        """Robot–obstacle pairs summed over every step of every scenario."""
        return int(np.sum(self.iterations * self.n_robots * self.n_obstacles))

    @classmethod
    def from_scenarios(
        cls,
        scenarios: Sequence[Scenario],
        *,
        method: Literal["classic", "perpendicular"] | None = None,
        side: Literal["right", "left"] | None = None,
        iterations: int | None = None,
        **detection: Any,
    ) -> ScenarioBatch:
        """Pack validated scenarios (with the overrides of :func:`apfnav.simulate`).

        Parameters
        ----------
        scenarios : sequence of Scenario
            The scenarios, in order.
        method, side, iterations : optional
            Override every scenario's method, side or number of iterations.
        **detection
            Detection overrides, as the keyword arguments of :func:`apfnav.simulate`
            (``stall_window``, ``stall_threshold``, ``oscillation_period``,
            ``oscillation_tolerance``, ``stop_at_stall``); ``None`` keeps the scenario's.

        Returns
        -------
        ScenarioBatch
            The packed batch; its ``scenarios`` are the scenarios as run.

        Examples
        --------
        >>> from apfnav import builtin
        >>> b = ScenarioBatch.from_scenarios([builtin("paper-1"), builtin("paper-2")])
        >>> len(b), b.n_robots.tolist(), b.n_obstacles.tolist()
        (2, [1, 2], [3, 4])
        """
        scenarios = [
            resolve(s, method=method, side=side, iterations=iterations, **detection)
            for s in scenarios
        ]
        arrays = [to_arrays(s) for s in scenarios]
        if not arrays:
            raise ValueError("a batch needs at least one scenario")
        return cls(
            start=np.concatenate([a.start for a in arrays]),
            target=np.concatenate([a.target for a in arrays]),
            k_a=np.concatenate([a.k_a for a in arrays]),
            min_distance=np.concatenate([a.min_distance for a in arrays]),
            max_step=np.concatenate([a.max_step for a in arrays]),
            robot_offsets=_offsets(np.array([a.start.shape[0] for a in arrays], np.int64)),
            obstacles=np.concatenate([a.obstacles for a in arrays]).reshape(-1, 2),
            radius=np.concatenate([a.radius for a in arrays]),
            obstacle_offsets=_offsets(np.array([a.radius.shape[0] for a in arrays], np.int64)),
            params=np.stack([a.params for a in arrays]),
            iterations=np.array([a.iterations for a in arrays], dtype=np.int64),
            detection=np.stack([detection_row(s.detection) for s in scenarios]),
            scenarios=tuple(scenarios),
        )

    @classmethod
    def from_arrays(
        cls,
        *,
        start: ArrayLike,
        goal: ArrayLike,
        obstacles: ArrayLike,
        n_obstacles: ArrayLike | None = None,
        radius: ArrayLike = 0.0,
        target: ArrayLike | None = None,
        k_a: ArrayLike = 1.0,
        min_distance: ArrayLike = 0.0,
        max_step: ArrayLike = math.inf,
        k_r: ArrayLike = 100.0,
        safety_distance: ArrayLike = 0.0,
        epsilon: ArrayLike = 1e-3,
        influence_radius: ArrayLike = math.inf,
        tolerance: ArrayLike = 2.0,
        side: ArrayLike | str | None = "right",
        dt: ArrayLike = 1.0,
        iterations: int = 100,
        spatial_index: int = -1,
    ) -> ScenarioBatch:
        """Pack padded arrays: ``B`` scenarios with ``R`` robots and up to ``M`` obstacles.

        For Monte Carlo studies, where building millions of validated
        :class:`~apfnav.Scenario` objects would cost more than simulating them. The arrays
        are checked for shape and finiteness only: the team rules of the scenario schema
        (one leader, no cycles) are the caller's responsibility.

        Parameters
        ----------
        start : array_like, shape (B, R, 2)
            Start positions.
        goal : array_like, shape (B, 2) or (2,)
            Goal of each scenario.
        obstacles : array_like, shape (B, M, 2)
            Obstacle centres, padded.
        n_obstacles : array_like of int, shape (B,), optional
            Obstacles actually present per scenario (the first ``n_obstacles[b]`` rows);
            default all ``M``.
        radius : array_like, shape (B, M) or scalar
            Obstacle radii.
        target : array_like of int, shape (R,) or (B, R), optional
            Robot each robot follows, ``-1`` for the leader; default: robot 0 leads and
            every other robot follows it.
        k_a, min_distance, max_step : array_like, shape (B, R), (R,) or scalar
            Per-robot gains, ``l_s`` and speed limits.
        k_r, safety_distance, epsilon, influence_radius, tolerance, dt : array_like
            Per-scenario parameters, shape ``(B,)`` or scalar.
        side : {"right", "left", None} or array_like of int
            ``None`` is the classic method; or codes ``+1``/``-1``/``0`` per scenario.
        iterations : int, optional
            Iterations (the same for every scenario). Default 100.
        spatial_index : int, optional
            See :func:`apfnav.physics.kernel.pack_params`.

        Returns
        -------
        ScenarioBatch
            The packed batch (``scenarios`` is ``None``).

        Examples
        --------
        >>> import numpy as np
        >>> b = ScenarioBatch.from_arrays(start=np.zeros((3, 1, 2)), goal=[10.0, 10.0],
        ...     obstacles=np.full((3, 2, 2), 5.0) + [[[0, 1]]], n_obstacles=[0, 1, 2])
        >>> b.n_obstacles.tolist(), b.obstacles.shape
        ([0, 1, 2], (3, 2))
        """
        q = np.asarray(start, dtype=np.float64)
        if q.ndim != 3 or q.shape[2] != 2:
            raise ValueError(f"start must be shaped (B, R, 2), got {q.shape}")
        n_b, n_r = q.shape[0], q.shape[1]
        if n_b == 0 or n_r == 0:
            raise ValueError("a batch needs at least one scenario and one robot")
        obs = np.asarray(obstacles, dtype=np.float64)
        if obs.ndim != 3 or obs.shape[0] != n_b or obs.shape[2] != 2:
            raise ValueError(f"obstacles must be shaped ({n_b}, M, 2), got {obs.shape}")
        n_m = obs.shape[1]
        counts = np.full(n_b, n_m, np.int64) if n_obstacles is None else np.asarray(n_obstacles)
        if counts.shape != (n_b,) or np.any(counts < 0) or np.any(counts > n_m):
            raise ValueError(f"n_obstacles must be {n_b} integers in [0, {n_m}]")
        counts = counts.astype(np.int64)
        keep = np.arange(n_m)[None, :] < counts[:, None]
        if target is None:
            tgt = np.zeros(n_r, dtype=np.int64)
            tgt[0] = -1
        else:
            tgt = np.asarray(target, dtype=np.int64)
        tgt = np.broadcast_to(tgt, (n_b, n_r))
        if np.any(tgt >= n_r) or np.any(tgt < -1) or np.any(tgt == np.arange(n_r)):
            raise ValueError("target entries must be -1 or the index of another robot")

        def per_robot(v: ArrayLike) -> NDArray[np.float64]:
            return np.broadcast_to(np.asarray(v, dtype=np.float64), (n_b, n_r)).reshape(-1)

        def per_scenario(v: Any) -> NDArray[np.float64]:
            return np.broadcast_to(np.asarray(v, dtype=np.float64), (n_b,))

        if side is None or isinstance(side, str):
            sides = per_scenario(float(side_code(side)))
        else:
            sides = per_scenario(side)
        g = np.broadcast_to(np.asarray(goal, dtype=np.float64), (n_b, 2))
        columns = {
            "goal_x": g[:, 0],
            "goal_y": g[:, 1],
            "tolerance": per_scenario(tolerance),
            "k_r": per_scenario(k_r),
            "safety_distance": per_scenario(safety_distance),
            "epsilon": per_scenario(epsilon),
            "influence_radius": per_scenario(influence_radius),
            "side": sides,
            "dt": per_scenario(dt),
            "spatial_index": per_scenario(float(spatial_index)),
        }
        params = np.stack([columns[name] for name in kernel.PARAM_NAMES], axis=1)
        rad = np.broadcast_to(np.asarray(radius, dtype=np.float64), (n_b, n_m))[keep]
        batch = cls(
            start=q.reshape(-1, 2).copy(),
            target=tgt.reshape(-1).copy(),
            k_a=per_robot(k_a).copy(),
            min_distance=per_robot(min_distance).copy(),
            max_step=per_robot(max_step).copy(),
            robot_offsets=_offsets(np.full(n_b, n_r, np.int64)),
            obstacles=obs[keep].reshape(-1, 2),
            radius=np.ascontiguousarray(rad),
            obstacle_offsets=_offsets(counts),
            params=np.ascontiguousarray(params),
            iterations=np.full(n_b, int(iterations), dtype=np.int64),
        )
        batch._check()
        return batch

    def _check(self) -> None:
        finite = {
            "start": self.start,
            "obstacles": self.obstacles,
            "goal/tolerance/k_r/safety_distance/epsilon/dt": self.params[:, [0, 1, 2, 3, 4, 5, 8]],
            "k_a": self.k_a,
            "min_distance": self.min_distance,
            "radius": self.radius,
        }
        for name, arr in finite.items():
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite")
        if np.any(self.iterations < 1):
            raise ValueError("iterations must be at least 1")
        if np.any(self.params[:, [2, 3, 5, 8]] <= 0.0) or np.any(self.params[:, 6] <= 0.0):
            raise ValueError("tolerance, k_r, epsilon, dt and influence_radius must be positive")
