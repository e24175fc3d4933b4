"""Many scenarios as one set of packed tables, the input of the batch engine.

Scenarios of different sizes are stored back to back ("packed", like a sparse matrix's rows),
in the tables of :mod:`apfnav.physics.structs`: robot ``r`` of scenario ``b`` is row
``robot_offsets[b] + r`` of ``robots``, its disc ``m`` is row ``obstacle_offsets.discs[b] + m``
of ``obstacles.discs`` (each kind of obstacle has its own table and offsets), its scalars are
record ``scalars[b]``. Each scenario's slice holds exactly its own robots and obstacles:
padding is never needed, so nothing masked can ever enter a sum, and a scenario's slices are
the very tables :func:`apfnav.simulate` would pass to the compiled loop.
:meth:`ScenarioBatch.from_arrays` takes the padded form (``(B, M, 2)`` with per-scenario
counts) that Monte Carlo code produces and packs it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Unpack

import numpy as np
from numpy.typing import ArrayLike, NDArray

from apfnav.engine.args import as_scenario
from apfnav.engine.direct import type_key
from apfnav.engine.options import RunOptions, RunOverrides, run_options
from apfnav.engine.scenario_tables import ScenarioArrays, to_arrays
from apfnav.engine.simulate import resolve
from apfnav.physics import structs
from apfnav.physics.laws import side_code
from apfnav.physics.structs import DISC, ROBOT, SCALARS, Obstacles
from apfnav.world.scenario import Scenario

__all__ = ["ScenarioBatch"]


@dataclass(frozen=True, eq=False)
class ScenarioBatch:
    """``B`` scenarios as packed tables (see the module docstring for the layout).

    Attributes
    ----------
    robots : ndarray of ROBOT, shape (sum R_b,)
        Every scenario's robots (:data:`apfnav.physics.structs.ROBOT`); ``target`` holds
        indices local to the scenario (``-1`` for the leader).
    robot_offsets : ndarray of int64, shape (B + 1,)
        Scenario ``b``'s robots are rows ``robot_offsets[b]:robot_offsets[b + 1]``.
    obstacles : Obstacles
        Every scenario's obstacles, one table per kind
        (:class:`apfnav.physics.structs.Obstacles`).
    obstacle_offsets : Obstacles
        The offsets of each kind's table (``B + 1`` int64 each): scenario ``b``'s discs are
        rows ``obstacle_offsets.discs[b]:obstacle_offsets.discs[b + 1]``.
    scalars : ndarray of SCALARS, shape (B,)
        One record per scenario (:data:`apfnav.physics.structs.SCALARS`): goal, repulsion,
        side, step, spatial index, detection and iterations.
    scenarios : tuple of Scenario, optional
        The scenarios themselves, when the batch was built from them.

    :attr:`n_robots` and :attr:`n_obstacles` are computed once, from the offsets (which never
    change after packing; the scalars, iterations among them, may).
    """

    robots: NDArray[Any]
    robot_offsets: NDArray[np.int64]
    obstacles: Obstacles
    obstacle_offsets: Obstacles
    scalars: NDArray[Any]
    scenarios: tuple[Scenario, ...] | None = None

    def __len__(self) -> int:
        return int(self.scalars.shape[0])

    @property
    def iterations(self) -> NDArray[np.int64]:
        """Iterations per scenario, shape ``(B,)``."""
        return np.asarray(self.scalars["iterations"])

    @cached_property
    def n_robots(self) -> NDArray[np.int64]:
        """Robots per scenario, shape ``(B,)``."""
        return np.diff(self.robot_offsets)

    @cached_property
    def n_obstacles(self) -> NDArray[np.int64]:
        """Obstacles per scenario (of every kind), shape ``(B,)``."""
        return np.asarray(np.diff(np.sum(np.stack(self.obstacle_offsets), axis=0)), dtype=np.int64)

    @cached_property
    def type_key(self) -> int:
        """What decides the tables' compiled types (see :func:`apfnav.engine.direct.type_key`)."""
        return type_key(
            (self.robots, self.robot_offsets, self.obstacles, self.obstacle_offsets, self.scalars)
        )

    @property
    def interactions(self) -> int:
        """Robot–obstacle pairs summed over every step of every scenario."""
        # one product of int64 vectors (a sum of products, as np.sum of the three's product)
        return int(np.dot(self.iterations, self.n_robots * self.n_obstacles))

    @classmethod
    def from_scenarios(
        cls,
        scenarios: Sequence[Scenario],
        *,
        options: RunOptions | None = None,
        **overrides: Unpack[RunOverrides],
    ) -> ScenarioBatch:
        """Pack validated scenarios (with the overrides of :func:`apfnav.simulate`).

        Parameters
        ----------
        scenarios : sequence of Scenario
            The scenarios, in order.
        options : RunOptions, optional
            What every scenario overrides (:class:`~apfnav.RunOptions`, as
            :func:`apfnav.simulate` applies it); ``None`` keeps each scenario's own.
        **overrides
            The fields of :class:`~apfnav.RunOptions` as keywords, each replacing the field
            of ``options``.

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
        run = run_options(options, overrides)
        if not run.given():  # the common call: nothing to override, each scenario as it is
            scenarios = [as_scenario(s) for s in scenarios]
        else:
            scenarios = [resolve(s, options=run) for s in scenarios]
        if not scenarios:
            raise ValueError("a batch needs at least one scenario")
        # every scenario's tables (built once per scenario object), back to back
        (robots, robot_offsets), *kinds, (scalars, _) = _join([to_arrays(s) for s in scenarios])
        return cls(
            robots=robots,
            robot_offsets=robot_offsets,
            obstacles=Obstacles(*(k[0] for k in kinds)),
            obstacle_offsets=Obstacles(*(k[1] for k in kinds)),
            scalars=scalars,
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
            ``-1`` automatic (default), ``0`` never, ``1`` always; see
            :data:`apfnav.physics.structs.SCALARS`.

        Returns
        -------
        ScenarioBatch
            The packed batch (``scenarios`` is ``None``).

        Examples
        --------
        >>> import numpy as np
        >>> b = ScenarioBatch.from_arrays(start=np.zeros((3, 1, 2)), goal=[10.0, 10.0],
        ...     obstacles=np.full((3, 2, 2), 5.0) + [[[0, 1]]], n_obstacles=[0, 1, 2])
        >>> b.n_obstacles.tolist(), b.obstacles.discs.shape
        ([0, 1, 2], (3,))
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
        rad = np.broadcast_to(np.asarray(radius, dtype=np.float64), (n_b, n_m))[keep]
        disc_offsets = np.zeros(n_b + 1, dtype=np.int64)
        np.cumsum(counts, out=disc_offsets[1:])
        batch = cls(
            robots=structs.table(
                ROBOT,
                n_b * n_r,
                start=q.reshape(-1, 2),
                target=tgt.reshape(-1),
                k_a=per_robot(k_a),
                min_distance=per_robot(min_distance),
                max_step=per_robot(max_step),
            ),
            robot_offsets=np.arange(0, (n_b + 1) * n_r, n_r, dtype=np.int64),
            obstacles=Obstacles(
                discs=structs.table(DISC, rad.shape[0], centre=obs[keep], radius=rad)
            ),
            obstacle_offsets=Obstacles(
                disc_offsets,
                *([np.zeros(n_b + 1, dtype=np.int64)] * (len(Obstacles._fields) - 1)),
            ),
            scalars=structs.table(
                SCALARS,
                n_b,
                goal=np.broadcast_to(np.asarray(goal, dtype=np.float64), (n_b, 2)),
                tolerance=per_scenario(tolerance),
                k_r=per_scenario(k_r),
                safety_distance=per_scenario(safety_distance),
                epsilon=per_scenario(epsilon),
                influence_radius=per_scenario(influence_radius),
                side=sides,
                dt=per_scenario(dt),
                spatial_index=spatial_index,
                iterations=int(iterations),
            ),
        )
        batch._check()
        return batch

    def _check(self) -> None:
        sc = self.scalars
        robots = self.robots
        finite = {
            "start": robots["start"],
            "obstacles": self.obstacles.discs["centre"],
            "goal": sc["goal"],
            "tolerance": sc["tolerance"],
            "k_r": sc["k_r"],
            "safety_distance": sc["safety_distance"],
            "epsilon": sc["epsilon"],
            "dt": sc["dt"],
            "k_a": robots["k_a"],
            "min_distance": robots["min_distance"],
            "radius": self.obstacles.discs["radius"],
        }
        for name, arr in finite.items():
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite")
        if np.any(self.iterations < 1):
            raise ValueError("iterations must be at least 1")
        positive = ("tolerance", "k_r", "epsilon", "dt", "influence_radius")
        if any(np.any(sc[name] <= 0.0) for name in positive):
            raise ValueError("tolerance, k_r, epsilon, dt and influence_radius must be positive")


def _join(arrays: list[ScenarioArrays]) -> list[tuple[NDArray[Any], NDArray[np.int64]]]:
    # every scenario's tables back to back, each kind with its B + 1 offsets: the robots,
    # each obstacle kind, the scalars; joined from the bytes each scenario keeps (its
    # tables never change), one join per kind
    first = arrays[0]
    templates = (first.robots, *first.obstacles, first.scalars)
    # one pass over the scenarios: column 0 the row counts, column 1 + j table j's bytes
    columns = list(zip(*[a.parts for a in arrays], strict=True))
    sizes = np.frombuffer(b"".join(columns[0]), dtype=np.int64).reshape(len(arrays), -1)
    offsets = np.zeros((len(arrays) + 1, len(templates)), dtype=np.int64)
    np.cumsum(sizes, axis=0, out=offsets[1:])
    out = []
    for j, template in enumerate(templates):
        total = int(offsets[-1, j])
        table = np.empty((total, *template.shape[1:]), dtype=template.dtype)
        if total:
            joined = b"".join(columns[1 + j])
            table.reshape(-1).view(np.uint8)[:] = np.frombuffer(joined, dtype=np.uint8)
        out.append((table, np.ascontiguousarray(offsets[:, j])))
    return out
