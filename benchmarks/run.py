"""``python -m benchmarks.run --out out/bench``: apfnav's performance, and what it is against.

Writes ``perf.md`` (tables), ``perf.json`` (the same numbers) and the plots ``scaling.png``
(interactions per second and time per step against B, R and M, log-log, with the NumPy and
plain-Python baselines) and ``grid.png`` (the spatial index against all pairs). Every number
is the best of several repeats after a warm-up (compilation excluded); every row records the
seed of its random scenarios. Benchmarks report numbers; nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba
import numpy as np

from apfnav import __version__, builtin, simulate, simulate_batch
from apfnav.engine.packing import ScenarioBatch
from apfnav.engine.simulate import to_arrays
from apfnav.physics import kernel
from benchmarks import targets
from benchmarks.baselines import numpy_run, padded, python_run
from benchmarks.cases import grid_case, random_case
from benchmarks.report import plots, report
from benchmarks.sweep import measure as sweep_measure
from benchmarks.sweep import measure_suite as suite_sweep_measure
from benchmarks.targets import best_of, engine

Row = dict[str, Any]


def machine() -> dict[str, Any]:
    """CPU model, core count, threads, versions, load."""
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": model,
        "cores": os.cpu_count(),
        "numba_threads": numba.get_num_threads(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "apfnav": __version__,
        "load_start": os.getloadavg(),
    }


def rate(interactions: int, seconds: float) -> float:
    """Interactions per second, in G/s."""
    return interactions / seconds / 1e9


def baseline(run: Callable[..., Any], batch: ScenarioBatch, repeats: int) -> float:
    """Best wall time of a baseline on a packed batch of one size."""
    arrays = padded(batch)
    return best_of(lambda: run(**arrays), repeats)


def headline(repeats: int) -> list[Row]:
    """The two large cases of the issue, float64, with the NumPy baseline and float32."""
    rows = []
    for name, (b, r, m), seed in (
        ("many small", (10_000, 2, 16), 1),
        ("many obstacles", (100, 10, 1_000), 2),
    ):
        batch = random_case(b, r, m, seed=seed)
        n = batch.interactions
        sim = engine(batch, repeats, with_metrics=False)
        full = engine(batch, repeats)
        single = engine(batch, repeats, with_metrics=False, dtype="float32")
        base = baseline(numpy_run, batch, max(1, repeats // 2))
        wide = simulate_batch(batch, record="full")
        narrow = simulate_batch(batch, record="full", dtype="float32")
        assert wide.trajectories is not None and narrow.trajectories is not None
        deviation = float(np.abs(wide.trajectories - narrow.trajectories).max())
        rows.append(
            {
                "case": name,
                "seed": seed,
                "B": b,
                "R": r,
                "M": m,
                "N": 100,
                "interactions": n,
                "apfnav_s": sim,
                "apfnav_Gps": rate(n, sim),
                "with_metrics_Gps": rate(n, full),
                "numpy_Gps": rate(n, base),
                "ratio_numpy": base / sim,
                "float32_Gps": rate(n, single),
                "float32_speedup": sim / single,
                "float32_max_dev": deviation,
            }
        )
    return rows


def paper_one(repeats: int) -> Row:
    """Paper scenario 1: the compiled loop against a plain-Python loop over the same laws."""
    scenario = builtin("paper-1")
    a = to_arrays(scenario)
    n = a.iterations
    trajectory = np.empty((n + 1, 1, 2))
    force = np.empty((n, 1, 2))

    def loop() -> None:
        kernel.run(a.robots, a.obstacles, a.scalars, trajectory, force)

    t_loop = best_of(loop, repeats * 20)
    t_simulate = best_of(lambda: simulate(scenario), repeats * 4)
    packed = ScenarioBatch.from_scenarios([scenario])
    t_python = baseline(python_run, packed, repeats)
    return {
        "case": "paper-1 (1 robot, 3 obstacles, 100 iterations)",
        "seed": "-",
        "loop_us_per_step": t_loop / n * 1e6,
        "simulate_us_per_step": t_simulate / n * 1e6,
        "python_us_per_step": t_python / n * 1e6,
        "ratio_loop": t_python / t_loop,
        "ratio_simulate": t_python / t_simulate,
    }


def sweeps(repeats: int, quick: bool) -> dict[str, list[Row]]:
    """Interactions per second and time per step against B, R and M."""
    plans: dict[str, list[tuple[int, int, int]]] = {
        "B": [(b, 2, 16) for b in (1, 10, 100, 1_000, 10_000, 100_000)],
        "R": [(100, r, 64) for r in (1, 2, 4, 8, 16, 32)],
        "M": [(100, 2, m) for m in (1, 4, 16, 64, 256, 1_024, 4_096)],
    }
    if quick:
        plans = {k: v[:3] for k, v in plans.items()}
    out: dict[str, list[Row]] = {}
    for axis, plan in plans.items():
        rows = []
        for i, (b, r, m) in enumerate(plan):
            seed = 100 + i
            batch = random_case(b, r, m, seed=seed)
            n = batch.interactions
            row: Row = {"axis": axis, "seed": seed, "B": b, "R": r, "M": m, "N": 100}
            for label, kw in (("float64", {}), ("float32", {"dtype": "float32"})):
                t = engine(batch, repeats, with_metrics=False, **kw)
                row[f"apfnav_{label}_Gps"] = rate(n, t)
                row[f"apfnav_{label}_us_per_step"] = t / 100 * 1e6
            # baselines on as many scenarios as keep them within a few seconds
            b_np = min(b, max(1, 3_000_000 // (r * max(m, 1) * 100)))
            b_py = min(b, max(1, 40_000 // (r * max(m, 1) * 100)))
            for label, run, count in (("numpy", numpy_run, b_np), ("python", python_run, b_py)):
                sub = random_case(count, r, m, seed=seed)
                t = baseline(run, sub, 1 if label == "python" else max(1, repeats // 2))
                row[f"{label}_B"] = count
                row[f"{label}_Gps"] = rate(sub.interactions, t)
                row[f"{label}_us_per_step"] = t / 100 * 1e6 * (b / count)  # for all B
            rows.append(row)
        out[axis] = rows
    return out


def spatial_index(repeats: int, quick: bool) -> list[Row]:
    """Grid against all pairs with a finite influence radius, at a fixed obstacle density."""
    rows = []
    sizes = (16, 32, 64, 128, 256, 1_024, 4_096, 16_384)
    for influence in (2.0, 8.0):
        for i, m in enumerate(sizes[:4] if quick else sizes):
            seed = 300 + i
            row: Row = {"influence_radius": influence, "seed": seed, "B": 20, "R": 2, "M": m}
            for label, index in (("all_pairs", 0), ("grid", 1)):
                batch = grid_case(20, m, seed=seed, influence_radius=influence, spatial_index=index)
                t = engine(batch, repeats, with_metrics=False, threads=1)
                row[f"{label}_us_per_step"] = t / 100 * 1e6
            row["speedup"] = row["all_pairs_us_per_step"] / row["grid_us_per_step"]
            rows.append(row)
    return rows


def memory(quick: bool) -> list[Row]:
    """Peak RSS of B = 100,000 paper-sized scenarios per record option, each in its own process."""
    rows = []
    plan = [(100_000, "metrics"), (100_000, "every:10"), (100_000, "full")]
    # a first small run in a process of its own, so that nothing is left to compile
    subprocess.run(
        [sys.executable, "-m", "benchmarks.memory", "100", "metrics", "7"],
        check=True,
        capture_output=True,
    )
    for b, record in plan[:1] if quick else plan:
        done = subprocess.run(
            [sys.executable, "-m", "benchmarks.memory", str(b), record, "7"],
            capture_output=True,
            text=True,
            check=True,
        )
        rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
    return rows


def issue_targets(repeats: int, cold: bool) -> dict[str, Any]:
    """The figures of the second performance pass (:mod:`benchmarks.targets`)."""
    return {
        "probe": targets.probe(),
        "throughput": targets.throughput(max(2, repeats // 2)),
        "grid_metrics": targets.grid_metrics(1),
        "overhead": targets.overhead(repeats),
        "navigator": targets.navigator(repeats),
        "startup": targets.startup(repeats),
        "compile": targets.compile_once(cold),
    }


def main(argv: list[str] | None = None) -> int:
    """Run every benchmark and write the report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/bench"))
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="a smaller, faster run")
    parser.add_argument("--no-cold", action="store_true", help="skip the empty-cache start")
    parser.add_argument(
        "--sweep-scenarios",
        type=int,
        default=None,
        help="scenarios of the parameter-sweep benchmark (default 10**6; --quick: 10**5)",
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    data: dict[str, Any] = {"machine": machine()}
    steps: list[tuple[str, Callable[[], Any]]] = [
        ("headline", lambda: headline(args.repeats)),
        ("paper1", lambda: paper_one(args.repeats)),
        ("grid", lambda: spatial_index(args.repeats, args.quick)),
        ("sweeps", lambda: sweeps(max(2, args.repeats // 2), args.quick)),
        ("memory", lambda: memory(args.quick)),
        ("targets", lambda: issue_targets(args.repeats, not (args.quick or args.no_cold))),
        ("param_sweep", lambda: sweep_measure(sweep_size)),
        ("suite_sweep", suite_sweep_measure),
    ]
    sweep_size = args.sweep_scenarios or (100_000 if args.quick else 1_000_000)
    for name, step in steps:
        t = time.perf_counter()
        data[name] = step()
        print(f"bench: {name} done in {time.perf_counter() - t:.1f} s", file=sys.stderr)
    data["machine"]["load_end"] = os.getloadavg()
    data["machine"]["total_s"] = time.perf_counter() - t0
    (args.out / "perf.json").write_text(json.dumps(data, indent=1, default=str) + "\n")
    (args.out / "perf.md").write_text(report(data), encoding="utf-8")
    plots(data, args.out)
    print(f"bench: wrote {args.out / 'perf.md'} in {data['machine']['total_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
