"""The in-process references of the benchmark: an independent fused kernel and a peak probe.

* :func:`fused_run` is the same synchronous Euler step as apfnav's loop, written again
  independently as one fused Numba kernel (strict IEEE, no ``fastmath``), in the two
  layouts a hand-written kernel would pick: ``"scenarios"`` keeps the scenarios innermost
  (structure of arrays ``(R or M, B)``: the vector lanes are scenarios of the same shape)
  and ``"obstacles"`` keeps one scenario's obstacles innermost (lanes are obstacles). It is
  a re-statement of the law for comparison only, kept in the benchmarks (never in ``src/``);
  a test checks that it gives apfnav's trajectories to 1e-12, so it cannot drift from the
  physics it is compared with.
* :func:`peak` measures how many ``sqrt`` + division pairs per second the machine does on
  all its threads, the two operations every interaction needs once (the bound of the loop).

The kernels here are not apfnav's: they are cached by Numba beside this file.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = ["fused_run", "peak"]

_TINY = 2.2250738585072014e-308
_TINY32 = 1.1754943508222875e-38
_opts: dict[str, Any] = {"cache": True, "nogil": True, "parallel": True, "error_model": "numpy"}
#: Scenarios per parallel task in the scenario layout.
_BLOCK = 64
#: Partial sums (vector lanes) over the obstacles in the obstacle layout.
_W = 8


@numba.njit(**_opts)
def _scenario_lanes(
    qx0: Any, qy0: Any, target: Any, k_a: Any, min_d: Any, max_step: Any,
    ox: Any, oy: Any, rad: Any, par: Any, iterations: int, out: Any, tiny: Any,
) -> None:  # fmt: skip
    # q*: (R, B); o*, rad: (M, B); par: (9, B) gx gy tol k_r d_s eps infl side dt
    n_r, n_b = qx0.shape
    n_m = ox.shape[0]
    n_blocks = (n_b + _BLOCK - 1) // _BLOCK
    zero = tiny - tiny
    one = tiny / tiny
    for blk in numba.prange(n_blocks):
        b0 = blk * _BLOCK
        b1 = min(n_b, b0 + _BLOCK)
        w = b1 - b0
        qx = qx0[:, b0:b1].copy()
        qy = qy0[:, b0:b1].copy()
        nx = np.empty_like(qx)
        ny = np.empty_like(qy)
        held = np.zeros((n_r, w), dtype=np.bool_)
        fx = np.empty(w, dtype=qx.dtype)
        fy = np.empty(w, dtype=qx.dtype)
        # the block's parameters and obstacles, contiguous: every inner loop reads unit
        # strides only, the lanes being the block's scenarios
        p = par[:, b0:b1].copy()
        gx, gy, tol, k_r, d_s, eps, infl, side, dt = (
            p[0],
            p[1],
            p[2],
            p[3],
            p[4],
            p[5],
            p[6],
            p[7],
            p[8],
        )
        oxb = ox[:, b0:b1].copy()
        oyb = oy[:, b0:b1].copy()
        rb = rad[:, b0:b1].copy()
        kab = k_a[:, b0:b1].copy()
        mdb = min_d[:, b0:b1].copy()
        msb = max_step[:, b0:b1].copy()
        keep = out.shape[0] > 1
        if keep:
            out[0, :, 0, b0:b1] = qx
            out[0, :, 1, b0:b1] = qy
        for k in range(iterations):
            for i in range(n_r):
                j = target[i]
                qxi = qx[i]
                qyi = qy[i]
                gain_i = kab[i]
                for ln in range(w):
                    if j < 0:
                        dx = gx[ln] - qxi[ln]
                        dy = gy[ln] - qyi[ln]
                        dist = math.sqrt(dx * dx + dy * dy)
                        if dist <= tol[ln]:
                            held[i, ln] = True
                        gain = gain_i[ln]
                    else:
                        dx = qx[j, ln] - qxi[ln]
                        dy = qy[j, ln] - qyi[ln]
                        dist = math.sqrt(dx * dx + dy * dy)
                        gain = gain_i[ln] if dist >= mdb[i, ln] else zero
                    n = max(dist, tiny)
                    fx[ln] = gain * (dx / n)
                    fy[ln] = gain * (dy / n)
                for m in range(n_m):
                    oxm = oxb[m]
                    oym = oyb[m]
                    rm = rb[m]
                    for ln in range(w):  # the lanes: scenarios
                        rx = qxi[ln] - oxm[ln]
                        ry = qyi[ln] - oym[ln]
                        c = math.sqrt(rx * rx + ry * ry)
                        dd = c - rm[ln]
                        s = max(dd - d_s[ln], zero) + eps[ln]
                        g = k_r[ln] / (s * s * (c if c > zero else one))
                        g = zero if (dd > infl[ln] or c <= zero) else g
                        fx[ln] += g * (rx - side[ln] * ry)
                        fy[ln] += g * (ry + side[ln] * rx)
                if j < 0:
                    for r in range(n_r):
                        if r == i:
                            continue
                        qxr = qx[r]
                        qyr = qy[r]
                        for ln in range(w):
                            rx = qxi[ln] - qxr[ln]
                            ry = qyi[ln] - qyr[ln]
                            c = math.sqrt(rx * rx + ry * ry)
                            s = max(c - d_s[ln], zero) + eps[ln]
                            g = k_r[ln] / (s * s * (c if c > zero else one))
                            g = zero if (c > infl[ln] or c <= zero) else g
                            fx[ln] += g * (rx - side[ln] * ry)
                            fy[ln] += g * (ry + side[ln] * rx)
                nxi = nx[i]
                nyi = ny[i]
                for ln in range(w):
                    sx = dt[ln] * fx[ln]
                    sy = dt[ln] * fy[ln]
                    n = math.sqrt(sx * sx + sy * sy)
                    if n > msb[i, ln]:
                        sx = sx * (msb[i, ln] / n)
                        sy = sy * (msb[i, ln] / n)
                    if held[i, ln]:
                        sx = zero
                        sy = zero
                    nxi[ln] = qxi[ln] + sx
                    nyi[ln] = qyi[ln] + sy
            qx, nx = nx, qx
            qy, ny = ny, qy
            if keep:
                out[k + 1, :, 0, b0:b1] = qx
                out[k + 1, :, 1, b0:b1] = qy
        if not keep:
            out[0, :, 0, b0:b1] = qx
            out[0, :, 1, b0:b1] = qy


@numba.njit(**_opts)
def _obstacle_lanes(
    qx0: Any, qy0: Any, target: Any, k_a: Any, min_d: Any, max_step: Any,
    ox: Any, oy: Any, rad: Any, par: Any, iterations: int, out: Any, tiny: Any,
) -> None:  # fmt: skip
    # q*: (B, R); o*, rad: (B, M); par: (B, 9); one scenario per task, obstacles innermost
    n_b, n_r = qx0.shape
    n_m = ox.shape[1]
    zero = tiny - tiny
    one = tiny / tiny
    for b in numba.prange(n_b):
        qx = qx0[b].copy()
        qy = qy0[b].copy()
        nx = np.empty_like(qx)
        ny = np.empty_like(qy)
        held = np.zeros(n_r, dtype=np.bool_)
        accx = np.empty(_W, dtype=qx.dtype)
        accy = np.empty(_W, dtype=qx.dtype)
        keep = out.shape[0] > 1
        k_r, d_s, eps, infl, side, dt = (
            par[b, 3],
            par[b, 4],
            par[b, 5],
            par[b, 6],
            par[b, 7],
            par[b, 8],
        )
        if keep:
            out[0, :, 0, b] = qx
            out[0, :, 1, b] = qy
        for k in range(iterations):
            for i in range(n_r):
                j = target[i]
                if j < 0:
                    dx = par[b, 0] - qx[i]
                    dy = par[b, 1] - qy[i]
                    dist = math.sqrt(dx * dx + dy * dy)
                    if dist <= par[b, 2]:
                        held[i] = True
                    gain = k_a[b, i]
                else:
                    dx = qx[j] - qx[i]
                    dy = qy[j] - qy[i]
                    dist = math.sqrt(dx * dx + dy * dy)
                    gain = k_a[b, i] if dist >= min_d[b, i] else zero
                n = max(dist, tiny)
                fx = gain * (dx / n)
                fy = gain * (dy / n)
                px = qx[i]
                py = qy[i]
                # the lanes: obstacles, into _W partial sums (strict IEEE allows no other
                # vectorised sum), added in order at the end
                accx[:] = zero
                accy[:] = zero
                for m0 in range(0, n_m, _W):
                    for u in range(min(_W, n_m - m0)):
                        m = m0 + u
                        rx = px - ox[b, m]
                        ry = py - oy[b, m]
                        c = math.sqrt(rx * rx + ry * ry)
                        dd = c - rad[b, m]
                        s = max(dd - d_s, zero) + eps
                        g = k_r / (s * s * (c if c > zero else one))
                        g = zero if (dd > infl or c <= zero) else g
                        accx[u] += g * (rx - side * ry)
                        accy[u] += g * (ry + side * rx)
                for u in range(_W):
                    fx += accx[u]
                    fy += accy[u]
                if j < 0:
                    for r in range(n_r):
                        if r == i:
                            continue
                        rx = px - qx[r]
                        ry = py - qy[r]
                        c = math.sqrt(rx * rx + ry * ry)
                        s = max(c - d_s, zero) + eps
                        g = k_r / (s * s * (c if c > zero else one))
                        g = zero if (c > infl or c <= zero) else g
                        fx += g * (rx - side * ry)
                        fy += g * (ry + side * rx)
                sx = dt * fx
                sy = dt * fy
                n = math.sqrt(sx * sx + sy * sy)
                if n > max_step[b, i]:
                    sx = sx * (max_step[b, i] / n)
                    sy = sy * (max_step[b, i] / n)
                if held[i]:
                    sx = zero
                    sy = zero
                nx[i] = px + sx
                ny[i] = py + sy
            qx, nx = nx, qx
            qy, ny = ny, qy
            if keep:
                out[k + 1, :, 0, b] = qx
                out[k + 1, :, 1, b] = qy
        if not keep:
            out[0, :, 0, b] = qx
            out[0, :, 1, b] = qy


class Prepared:
    """The arrays of one benchmark case in a layout and a precision, ready to run."""

    def __init__(self, arrays: dict[str, Any], layout: str, dtype: type[np.floating[Any]]):
        self.layout = layout
        self.dtype = dtype
        self.iterations = int(arrays["iterations"])
        start = np.asarray(arrays["start"])
        n_b, n_r, _ = start.shape
        self.shape = (n_b, n_r)
        sc = arrays["scalars"]
        names = ("tolerance", "k_r", "safety_distance", "epsilon", "influence_radius")
        par = np.stack(
            [sc["goal"][:, 0], sc["goal"][:, 1], *(sc[n] for n in names), sc["side"], sc["dt"]],
            axis=1,
        ).astype(np.float64)
        self.target = np.ascontiguousarray(arrays["target"], dtype=np.int64)
        self.tiny = dtype(_TINY32 if dtype == np.float32 else _TINY)

        def lay(a: NDArray[Any], scenarios_inner: bool) -> NDArray[Any]:
            a = np.asarray(a)
            return np.ascontiguousarray(a.T if scenarios_inner else a, dtype=dtype)

        inner = layout == "scenarios"
        self.args = (
            lay(start[..., 0], inner),
            lay(start[..., 1], inner),
            self.target,
            lay(arrays["k_a"], inner),
            lay(arrays["min_distance"], inner),
            lay(arrays["max_step"], inner),
            lay(np.asarray(arrays["obstacles"])[..., 0], inner),
            lay(np.asarray(arrays["obstacles"])[..., 1], inner),
            lay(arrays["radius"], inner),
            lay(par, inner),
            self.iterations,
        )
        self.kernel = _scenario_lanes if inner else _obstacle_lanes

    def run(self, keep: bool = False) -> NDArray[Any]:
        """Run the case; ``(N + 1, B, R, 2)`` positions if ``keep``, else the last ones."""
        n_b, n_r = self.shape
        out = np.empty((self.iterations + 1 if keep else 1, n_r, 2, n_b), dtype=self.dtype)
        self.kernel(*self.args, out, self.tiny)
        return np.transpose(out, (0, 3, 1, 2))


def fused_run(
    start: Any,
    target: Any,
    k_a: Any,
    min_distance: Any,
    max_step: Any,
    obstacles: Any,
    radius: Any,
    scalars: Any,
    iterations: int,
    *,
    layout: str = "scenarios",
    dtype: type[np.floating[Any]] = np.float64,
) -> NDArray[Any]:
    """The independent fused kernel on padded arrays; ``(N + 1, B, R, 2)`` positions.

    Takes the arrays of :func:`benchmarks.baselines.padded`.
    """
    arrays = {
        "start": start, "target": target, "k_a": k_a, "min_distance": min_distance,
        "max_step": max_step, "obstacles": obstacles, "radius": radius, "scalars": scalars,
        "iterations": iterations,
    }  # fmt: skip
    return Prepared(arrays, layout, dtype).run(keep=True)


@numba.njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _probe(x: Any, reps: int, n_t: int) -> Any:
    acc = np.zeros((n_t, x.shape[0]), dtype=x.dtype)
    for t in numba.prange(n_t):
        a = acc[t]
        for r in range(reps):
            c = x[r % x.shape[0]]  # a value of the array's own type
            for i in range(x.shape[0]):  # independent lanes: one sqrt, one division each
                a[i] += x[i] / (x[i] * math.sqrt(x[i] + c))
    return acc.sum()


def peak(dtype: type[np.floating[Any]] = np.float64, seconds: float = 0.5) -> float:
    """Pairs of ``sqrt`` and division per second on every thread, in G/s (best of three)."""
    threads = numba.get_num_threads()
    x = np.linspace(1.0, 2.0, 1024).astype(dtype)
    _probe(x, 1, threads)
    reps = 256
    while True:
        t = time.perf_counter()
        _probe(x, reps, threads)
        took = time.perf_counter() - t
        if took > seconds / 3:
            break
        reps *= 2
    best = took
    for _ in range(2):
        t = time.perf_counter()
        _probe(x, reps, threads)
        best = min(best, time.perf_counter() - t)
    return float(threads * reps * x.shape[0] / best / 1e9)
