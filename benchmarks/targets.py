"""The figures of the second performance pass, each against a reference of the same run.

Every throughput is a ratio against :mod:`benchmarks.reference` (an independent fused
kernel of the same law, best of its two layouts) measured in the same process, or against
apfnav itself (metrics on / off, one thread / two, float32 / float64); the sqrt+division
peak of the machine is measured by a probe beside them. Benchmarks report numbers; the tests
check only that the reference computes the same motion.
"""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from apfnav import builtin, simulate, simulate_batch
from apfnav.engine.packing import ScenarioBatch
from benchmarks.baselines import padded
from benchmarks.cases import grid_case, random_case
from benchmarks.reference import Prepared, peak

Row = dict[str, Any]

#: The sizes of the issue: (B, R, M).
SIZES = ((10_000, 2, 16), (100, 10, 1_000), (10, 2, 10_000))


def best_of(fn: Callable[[], Any], repeats: int) -> float:
    """Least wall time of ``repeats`` calls (after one warm-up call)."""
    return interleaved({"call": fn}, repeats)["call"]


def engine(batch: ScenarioBatch, repeats: int, **kw: Any) -> float:
    """Best wall time of ``simulate_batch`` on a packed batch (metrics only kept)."""
    return best_of(lambda: simulate_batch(batch, record="metrics", **kw), repeats)


def interleaved(calls: dict[str, Callable[[], Any]], rounds: int) -> dict[str, float]:
    """Least wall time of each call over ``rounds`` rounds that run every call in turn.

    On a shared machine the slow spells last seconds: timed in turn, every figure of a ratio
    meets the same spells, where timed one after the other a figure's repeats could all fall
    into one. Each call runs once first (the warm-up).
    """
    for fn in calls.values():
        fn()
    best = dict.fromkeys(calls, float("inf"))
    for _ in range(rounds):
        for name, fn in calls.items():
            t = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t)
    return best


def throughput(repeats: int) -> list[Row]:
    """Items 1-4: apfnav against the reference, metrics, threads, float32, at each size."""
    rows = []
    for i, (b, r, m) in enumerate(SIZES):
        batch = random_case(b, r, m, seed=400 + i)
        n = batch.interactions
        arrays = padded(batch)

        def call(batch: ScenarioBatch = batch, **kw: Any) -> Callable[[], Any]:
            return lambda: simulate_batch(batch, record="metrics", **kw)

        calls: dict[str, Callable[[], Any]] = {
            "sim": call(with_metrics=False),
            # the kernel's own layout alone (what "auto" picks from: the scenario lanes or this)
            "kernel_layout": call(with_metrics=False, layout="obstacles"),
            "full": call(),
            "one": call(with_metrics=False, threads=1),
            "f32": call(with_metrics=False, dtype="float32"),
        }
        for layout in ("scenarios", "obstacles"):
            calls[f"ref_{layout}"] = Prepared(arrays, layout, np.float64).run
            calls[f"ref32_{layout}"] = Prepared(arrays, layout, np.float32).run
        t = interleaved(calls, max(8, repeats))
        ref = {layout: t[f"ref_{layout}"] for layout in ("scenarios", "obstacles")}
        best = min(ref.values())
        best32 = min(t["ref32_scenarios"], t["ref32_obstacles"])
        sim = t["sim"]
        rows.append(
            {
                "B": b,
                "R": r,
                "M": m,
                "seed": 400 + i,
                "apfnav_Gps": n / sim / 1e9,
                "apfnav_obstacle_layout_Gps": n / t["kernel_layout"] / 1e9,
                "reference_Gps": n / best / 1e9,
                "reference_layout": min(ref, key=ref.__getitem__),
                "reference_scenarios_Gps": n / ref["scenarios"] / 1e9,
                "reference_obstacles_Gps": n / ref["obstacles"] / 1e9,
                "ratio_reference": best / sim,
                "with_metrics_Gps": n / t["full"] / 1e9,
                "ratio_metrics": sim / t["full"],
                "two_threads_speedup": t["one"] / sim,
                "float32_speedup": sim / t["f32"],
                "reference_float32_speedup": best / best32,
            }
        )
    return rows


def grid_metrics(repeats: int) -> Row:
    """Item 1, spatial index: the metrics' cost at 10,000 obstacles (influence radius 2)."""
    batch = grid_case(10, 10_000, seed=450, influence_radius=2.0, spatial_index=1)
    sim = engine(batch, repeats, with_metrics=False)
    full = engine(batch, repeats)
    cost = (full - sim) / sim
    return {"B": 10, "R": 2, "M": 10_000, "seed": 450, "metrics_over_simulation": cost}


def _once(fn: Callable[[], Any]) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def overhead(repeats: int) -> Row:
    """Item 5: the Python around the compiled code.

    A scenario's tables and parameters are derived once per scenario object, so the first
    packing and the first summaries of fresh objects (``*_first``, measured once) cost more
    than the repeated ones (best of ``repeats``, at least five: one slow spell of this
    machine would otherwise decide a figure). Each is timed alone, in a steady state: timed in
    turn with the others, each would also pay for the garbage and the cold memory the
    others leave (packing 10 -> 21 ms, the summaries 9.4 -> 11.7 us).
    """
    paper = builtin("paper-2")
    fresh = [paper.model_copy() for _ in range(10_000)]  # distinct objects, as from files
    pack_first = _once(lambda: ScenarioBatch.from_scenarios(fresh))
    scenarios = [paper.model_copy() for _ in range(10_000)]
    pack = best_of(lambda: ScenarioBatch.from_scenarios(scenarios), max(5, repeats))
    call = best_of(lambda: simulate_batch(scenarios, record="metrics"), max(5, repeats))
    first = simulate_batch(fresh, record="metrics")
    summaries_first = _once(lambda: list(first.summaries()))
    out = simulate_batch(scenarios, record="metrics")
    summaries = best_of(lambda: list(out.summaries()), max(5, repeats))
    one = builtin("paper-1")
    t_sim = best_of(lambda: simulate(one), repeats * 20)
    tiny = ScenarioBatch.from_scenarios([one.with_overrides(iterations=1)])
    fixed = best_of(lambda: simulate_batch(tiny, record="metrics"), repeats * 20)
    return {
        "B": 10_000,
        "pack_s": pack,
        "call_s": call,
        "pack_share": pack / call,
        "pack_first_s": pack_first,
        "pack_first_share": pack_first / (call - pack + pack_first),
        "summaries_us": summaries / len(scenarios) * 1e6,
        "summaries_first_us": summaries_first / len(fresh) * 1e6,
        "simulate_paper1_us": t_sim * 1e6,
        "batch_fixed_us": fixed * 1e6,
    }


def _wall(args: list[str], repeats: int) -> tuple[float, float]:
    """Best wall time and best CPU time (user + system) of a fresh process running ``args``.

    The CPU time is what the command costs; on a shared machine its wall time also counts
    the waits for a core.
    """
    wall = cpu = float("inf")
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        subprocess.run([sys.executable, *args], capture_output=True, check=False)
        wall = min(wall, time.perf_counter() - t)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        used = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        cpu = min(cpu, used)
    return wall, cpu


def startup(repeats: int) -> Row:
    """Item 6: fresh processes, warm cache (best of ``repeats``), wall and CPU seconds."""
    cli = ["-m", "apfnav"]
    _wall([*cli, "run", "paper-1"], 1)
    row: Row = {}
    for key, args in (
        ("bare_python", ["-c", "pass"]),
        ("help", [*cli, "--help"]),
        ("version", [*cli, "--version"]),
        ("list", [*cli, "list"]),
        ("usage_error", [*cli, "run", "paper-1", "--bogus"]),
        ("import", ["-c", "import apfnav"]),
        ("run_paper1", [*cli, "run", "paper-1"]),
    ):
        row[f"{key}_s"], row[f"{key}_cpu_s"] = _wall(args, repeats)
    return row


def _warmup(env: dict[str, str]) -> tuple[float, float, str]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "apfnav", "warmup"],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout + done.stderr


def compile_once(cold: bool) -> Row:
    """Item 7: ``apfnav warmup`` from an empty cache (CPU seconds) and from a warm one."""
    row: Row = {}
    if cold:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            wall, cpu, text = _warmup(env)
            counts = re.findall(r"(\d+) (?:compiled functions|specialisations)", text)
            numbers = [int(x) for x in counts]
            row.update(
                cold_wall_s=wall,
                cold_cpu_s=cpu,
                ready=numbers[0],
                compiled=numbers[1],
                notice="compiling kernels" in text,
            )
            wall, cpu, text = _warmup(env)
            row.update(warm_wall_s=wall, warm_cpu_s=cpu, warm_notice="compiling kernels" in text)
    else:
        wall, cpu, text = _warmup(dict(os.environ))
        row.update(warm_wall_s=wall, warm_cpu_s=cpu)
    return row


def probe() -> Row:
    """The machine's sqrt+division rate on every thread, float64 and float32."""
    return {"float64_Gps": peak(np.float64), "float32_Gps": peak(np.float32)}


def navigator(repeats: int) -> Row:
    """Issue 25: the step-by-step navigator's Python per step, against the compiled loop's step.

    A leader and a follower among 16 discs (a 4 x 4 lattice), 200 iterations: the compiled
    loop's time per step (``kernel.run``), the navigator's closed loop per step (``step`` and
    the command's ``apply``, what a controller calls at each tick) and the difference, the
    Python around the one compiled step.
    """
    from apfnav.engine.navigator import Navigator
    from apfnav.engine.simulate import to_arrays
    from apfnav.physics import kernel
    from apfnav.world.scenario import parse_scenario

    discs = [{"position": [4.0 + 4 * (m % 4), -6.0 + 4 * (m // 4)], "radius": 0.5}
             for m in range(16)]  # fmt: skip
    scene = parse_scenario(
        {
            "name": "navigator-2x16",
            "iterations": 200,
            "method": "perpendicular",
            "side": "right",
            "forces": {"k_r": 5.0, "safety_distance": 0.2},
            "goal": {"position": [22.0, 0.0], "tolerance": 0.5},
            "robots": [
                {"name": "leader", "role": "leader", "start": [0.0, 0.0], "max_step": 0.5},
                {
                    "name": "f",
                    "role": "follower",
                    "follows": "leader",
                    "start": [-2.0, 0.0],
                    "min_distance": 1.5,
                    "max_step": 0.5,
                },
            ],
            "obstacles": discs,
        }
    )
    a = to_arrays(scene)
    n = scene.iterations
    trajectory = np.empty((n + 1, 2, 2))
    force = np.empty((n, 2, 2))
    t_loop = best_of(lambda: kernel.run(a.robots, a.obstacles, a.scalars, trajectory, force), 20)
    nav = Navigator(scene)
    start = trajectory[0].copy()

    def closed() -> None:
        nav.reset()
        q = start
        for _ in range(n):
            q, _h = nav.step(q).apply(q)

    t_nav = best_of(closed, max(5, repeats))
    loop_us, nav_us = t_loop / n * 1e6, t_nav / n * 1e6
    return {
        "case": "2 robots, 16 discs, 200 iterations",
        "loop_us_per_step": loop_us,
        "navigator_us_per_step": nav_us,
        "overhead_us_per_step": nav_us - loop_us,
        "ratio_loop": nav_us / loop_us,
    }
