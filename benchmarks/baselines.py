"""Baselines for the benchmark: what a user would write without apfnav's engine.

* :func:`numpy_run` is plain NumPy broadcasting of the same synchronous Euler step over
  ``(B, R, M)`` arrays. It is a re-statement of the laws for comparison only, kept in the
  benchmarks (never in ``src/``); a test checks that it gives apfnav's trajectories to
  1e-12, so it cannot drift from the physics it is compared with.
* :func:`python_run` is a plain-Python loop over the laws' own scalar source: it calls the
  ``.py_func`` of :mod:`apfnav.physics.scalar`'s compiled laws (with every law they call also
  taken as its ``.py_func``), so the physics is apfnav's, run by the interpreter.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from apfnav.engine.packing import ScenarioBatch
from apfnav.physics import scalar

__all__ = ["numpy_run", "padded", "python_run"]

Array = NDArray[np.float64]


def padded(batch: ScenarioBatch) -> dict[str, Any]:
    """The arrays of a batch whose scenarios all have the same ``R`` and ``M``, unpacked."""
    n_b = len(batch)
    n_r = int(batch.n_robots[0])
    n_m = int(batch.n_obstacles[0])
    if np.any(batch.n_robots != n_r) or np.any(batch.n_obstacles != n_m):
        raise ValueError("the baselines need scenarios of one size")
    if np.any(batch.iterations != batch.iterations[0]):
        raise ValueError("the baselines need one number of iterations")
    robots = batch.robots
    discs = batch.obstacles.discs
    return {
        "start": robots["start"].reshape(n_b, n_r, 2),
        "target": robots["target"].reshape(n_b, n_r)[0],
        "k_a": robots["k_a"].reshape(n_b, n_r),
        "min_distance": robots["min_distance"].reshape(n_b, n_r),
        "max_step": robots["max_step"].reshape(n_b, n_r),
        "obstacles": discs["centre"].reshape(n_b, n_m, 2),
        "radius": discs["radius"].reshape(n_b, n_m),
        "scalars": batch.scalars,
        "iterations": int(batch.iterations[0]),
    }


def numpy_run(
    start: Array,
    target: NDArray[np.int64],
    k_a: Array,
    min_distance: Array,
    max_step: Array,
    obstacles: Array,
    radius: Array,
    scalars: NDArray[Any],
    iterations: int,
) -> Array:
    """Plain NumPy broadcasting of the Euler loop; returns ``(N + 1, B, R, 2)`` positions."""
    n_b, n_r, _ = start.shape
    infl = scalars["influence_radius"][:, None, None]
    side = scalars["side"].astype(np.float64)[:, None, None]
    dt = scalars["dt"][:, None]
    goal = scalars["goal"][:, None, :]
    tolerance = scalars["tolerance"]
    k_r = scalars["k_r"][:, None, None]
    d_s = scalars["safety_distance"][:, None, None]
    eps = scalars["epsilon"][:, None, None]
    leader = target < 0
    follows = np.where(leader, 0, target)
    others = leader[:, None] & ~np.eye(n_r, dtype=bool)  # leader i is repelled by robot r
    obstacles_x = np.ascontiguousarray(obstacles[..., 0])[:, None, :]
    obstacles_y = np.ascontiguousarray(obstacles[..., 1])[:, None, :]
    out = np.empty((iterations + 1, n_b, n_r, 2))
    out[0] = start
    held = np.zeros((n_b, n_r), dtype=bool)
    q = start.copy()
    for k in range(iterations):
        to_goal = goal - q
        held |= leader & (np.sqrt((to_goal**2).sum(-1)) <= tolerance[:, None])
        # attraction: to the goal (leader) or to the robot followed, off below l_s
        d = np.where(leader[None, :, None], to_goal, q[:, follows] - q)
        dist = np.sqrt((d**2).sum(-1))
        gain = np.where(leader | (dist >= min_distance), k_a, 0.0)
        f = gain[..., None] * (d / np.maximum(dist, scalar._TINY)[..., None])
        # obstacles (B, R, M) and, for the leader, the other robots (B, R, R); x and y
        # kept apart (contiguous), the form that NumPy evaluates fastest
        qx = q[..., 0][:, :, None]
        qy = q[..., 1][:, :, None]
        for cx, cy, rad, mask in (
            (obstacles_x, obstacles_y, radius[:, None, :], None),
            (q[..., 0][:, None, :], q[..., 1][:, None, :], 0.0, others),
        ):
            rx = qx - cx
            ry = qy - cy
            c = np.sqrt(rx * rx + ry * ry)
            dd = c - rad
            s = np.maximum(dd - d_s, 0.0) + eps
            g = k_r / (s * s * np.where(c > 0.0, c, 1.0))
            g[(dd > infl) | (c <= 0.0)] = 0.0
            if mask is not None:
                g *= mask[None]
            f[..., 0] += (g * (rx - side * ry)).sum(-1)
            f[..., 1] += (g * (ry + side * rx)).sum(-1)
        step = dt[..., None] * f
        n = np.sqrt((step**2).sum(-1))
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = np.where(n > max_step, max_step / n, 1.0)
        q = np.where(held[..., None], q, q + step * scale[..., None])
        out[k + 1] = q
    return out


def _pure(fn: Any) -> Callable[..., Any]:
    # The law's Python source with every compiled law it calls replaced by its source too.
    env = {
        name: (obj.py_func if isinstance(obj, numba.core.registry.CPUDispatcher) else obj)
        for name, obj in vars(scalar).items()
    }
    for name, obj in list(env.items()):
        if isinstance(obj, types.FunctionType) and obj.__module__ == scalar.__name__:
            env[name] = types.FunctionType(obj.__code__, env, name, obj.__defaults__)
    py = fn.py_func
    return types.FunctionType(py.__code__, env, py.__name__, py.__defaults__)


_ATTRACTION = _pure(scalar._attraction_xy)
_FOLLOWER = _pure(scalar._follower_attraction_xy)
_OBSTACLE = _pure(scalar._obstacle_force_xy)


def python_run(
    start: Array,
    target: NDArray[np.int64],
    k_a: Array,
    min_distance: Array,
    max_step: Array,
    obstacles: Array,
    radius: Array,
    scalars: NDArray[Any],
    iterations: int,
) -> Array:
    """A plain-Python Euler loop over apfnav's scalar laws; ``(N + 1, B, R, 2)`` positions."""
    n_b, n_r, _ = start.shape
    out = np.empty((iterations + 1, n_b, n_r, 2))
    out[0] = start
    for b in range(n_b):
        sc = scalars[b]
        gx, gy = (float(v) for v in sc["goal"])
        tol, k_r, d_s, eps, infl, dt = (
            float(sc[name])
            for name in ("tolerance", "k_r", "safety_distance", "epsilon", "influence_radius", "dt")
        )
        side = int(sc["side"])
        q = [(float(x), float(y)) for x, y in start[b]]
        obs = [
            (float(x), float(y), float(r))
            for (x, y), r in zip(obstacles[b], radius[b], strict=True)
        ]
        held = [False] * n_r
        for k in range(iterations):
            new = []
            for i, (qx, qy) in enumerate(q):
                j = int(target[i])
                if j < 0 and not held[i] and math.hypot(gx - qx, gy - qy) <= tol:
                    held[i] = True
                if held[i]:
                    new.append((qx, qy))
                    continue
                if j < 0:
                    fx, fy = _ATTRACTION(gx - qx, gy - qy, float(k_a[b, i]))
                else:
                    fx, fy = _FOLLOWER(
                        q[j][0] - qx, q[j][1] - qy, float(k_a[b, i]), float(min_distance[b, i])
                    )
                for ox, oy, rad in obs:
                    ax, ay = _OBSTACLE(qx - ox, qy - oy, rad, k_r, d_s, eps, infl, side)
                    fx += ax
                    fy += ay
                if j < 0:
                    for r, (rx, ry) in enumerate(q):
                        if r != i:
                            ax, ay = _OBSTACLE(qx - rx, qy - ry, 0.0, k_r, d_s, eps, infl, side)
                            fx += ax
                            fy += ay
                sx, sy = dt * fx, dt * fy
                lim = float(max_step[b, i])
                n = math.sqrt(sx * sx + sy * sy)
                if lim < math.inf and n > lim:
                    sx, sy = sx * (lim / n), sy * (lim / n)
                new.append((qx + sx, qy + sy))
            q = new
            out[k + 1, b] = q
    return out
