"""perf.md and the plots from the measured numbers (see :mod:`benchmarks.run`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

Row = dict[str, Any]

__all__ = ["plots", "report", "targets"]


def _table(rows: list[Row], columns: list[tuple[str, str, str]]) -> str:
    head = "| " + " | ".join(title for _, title, _ in columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    body = []
    for row in rows:
        cells = []
        for key, _, fmt in columns:
            v = row.get(key, "")
            cells.append(format(v, fmt) if isinstance(v, int | float) and fmt else str(v))
        body.append("| " + " | ".join(cells) + " |")
    return "\n".join([head, rule, *body])


def _met(ok: bool) -> str:
    return "yes" if ok else "**no**"


def _first(row: dict[str, Any], key: str, show: Callable[[float], str]) -> str:
    # the first call on fresh scenario objects, when the run measured it
    return f"; fresh objects, first call: {show(row[key])}" if key in row else ""


def targets(data: dict[str, Any]) -> list[str]:
    """The figures of the second performance pass, each as a ratio measured in this run."""
    t = data["targets"]
    rows: list[tuple[str, str, str, str]] = []
    peak64 = t["probe"]["float64_Gps"]
    for r in t["throughput"]:
        size = f"({r['B']:,}, {r['R']}, {r['M']:,})"
        goal = {(10_000, 2, 16): 0.8, (100, 10, 1_000): 0.9}.get((r["B"], r["R"], r["M"]))
        rows.append(
            (
                f"2. simulation only {size}: apfnav / reference ({r['reference_layout']} lanes)",
                f"≥ {goal}" if goal else "—",
                f"{r['apfnav_Gps']:.3f} / {r['reference_Gps']:.3f} G/s = {r['ratio_reference']:.2f}"
                f" (apfnav at {r['apfnav_Gps'] / peak64:.2f} of the sqrt+div peak; its"
                f" obstacle layout alone {r.get('apfnav_obstacle_layout_Gps', math.nan):.3f} G/s)",
                (_met(r["ratio_reference"] >= goal) + " (against this reference)") if goal else "—",
            )
        )
    for r in t["throughput"]:
        size = f"({r['B']:,}, {r['R']}, {r['M']:,})"
        rows.append(
            (
                f"1. defaults (metrics on) / simulation only {size}",
                "≥ 0.8",
                f"{r['with_metrics_Gps']:.3f} / {r['apfnav_Gps']:.3f} G/s"
                f" = {r['ratio_metrics']:.2f}",
                _met(r["ratio_metrics"] >= 0.8),
            )
        )
    g = t["grid_metrics"]
    rows.append(
        (
            "1. metrics cost over the simulation, grid, 10,000 obstacles",
            "≪ 100×",
            f"{g['metrics_over_simulation']:.2g}×",
            _met(g["metrics_over_simulation"] < 10),
        )
    )
    small = next(r for r in t["throughput"] if r["B"] == 10)
    rows.append(
        (
            "3. two threads / one, (10, 2, 10,000)",
            "≥ 1.8",
            f"{small['two_threads_speedup']:.2f}",
            _met(small["two_threads_speedup"] >= 1.8),
        )
    )
    for r in t["throughput"]:
        goal = {(100, 10, 1_000): 2.0, (10_000, 2, 16): 1.5}.get((r["B"], r["R"], r["M"]))
        if goal is None:
            continue
        rows.append(
            (
                f"4. float32 / float64 ({r['B']:,}, {r['R']}, {r['M']:,})",
                f"≥ {goal}",
                f"{r['float32_speedup']:.2f} (reference: {r['reference_float32_speedup']:.2f})",
                _met(r["float32_speedup"] >= goal),
            )
        )
    o = t["overhead"]
    rows += [
        (
            "5. packing 10,000 `Scenario`s / the `simulate_batch` call",
            "≤ 15%",
            f"{o['pack_share']:.0%} ({o['pack_s']:.3f} of {o['call_s']:.3f} s)"
            + _first(o, "pack_first_share", lambda v: f"{v:.0%}"),
            _met(o["pack_share"] <= 0.15),
        ),
        (
            "5. `BatchResult.summaries()` per scenario",
            "≤ 10 µs",
            f"{o['summaries_us']:.1f} µs"
            + _first(o, "summaries_first_us", lambda v: f"{v:.1f} µs"),
            _met(o["summaries_us"] <= 10),
        ),
        (
            "5. `simulate(paper-1)` per call",
            "≤ 8 µs",
            f"{o['simulate_paper1_us']:.1f} µs",
            _met(o["simulate_paper1_us"] <= 8),
        ),
        (
            "5. `simulate_batch` of one packed scenario (1 iteration)",
            "≤ 10 µs",
            f"{o['batch_fixed_us']:.1f} µs",
            _met(o["batch_fixed_us"] <= 10),
        ),
    ]
    if "navigator" in t:  # issue 25: the navigator's Python per step
        nv = t["navigator"]
        rows.append(
            (
                f"25. `Navigator.step` + `Command.apply`, Python per step ({nv['case']})",
                "≤ 30 µs",
                f"{nv['overhead_us_per_step']:.1f} µs ({nv['ratio_loop']:.0f}x the compiled"
                f" loop's {nv['loop_us_per_step']:.2f} µs)",
                _met(nv["overhead_us_per_step"] <= 30),
            )
        )
    st = t["startup"]
    for key, what, goal in (
        ("help", "`apfnav --help`", 0.15),
        ("version", "`apfnav --version`", 0.15),
        ("list", "`apfnav list`", 0.15),
        ("usage_error", "`apfnav run paper-1 --bogus` (argument error)", 0.15),
        ("import", "`import apfnav`", 0.3),
        ("run_paper1", "`apfnav run paper-1`, warm cache", 0.4),
    ):
        wall, cpu = st[f"{key}_s"], st[f"{key}_cpu_s"]
        rows.append(
            (
                f"6. {what}, fresh process: wall (CPU)",
                f"≤ {goal} s",
                f"{wall:.3f} s ({cpu:.3f} s)",
                "yes" if wall <= goal else ("in CPU time" if cpu <= goal else "**no**"),
            )
        )
    c = t["compile"]
    if "cold_cpu_s" in c:
        rows.append(
            (
                "7. `apfnav warmup`, empty cache: CPU (wall)",
                "≤ 60 s CPU",
                f"{c['cold_cpu_s']:.1f} s ({c['cold_wall_s']:.1f} s); {c['compiled']}"
                f" specialisations compiled, {c['ready']} entry points ready",
                _met(c["cold_cpu_s"] <= 60),
            )
        )
        rows.append(
            (
                "7. `apfnav warmup` again (cache loads only), notice shown",
                "no notice",
                f"{c['warm_wall_s']:.2f} s, notice: {c['warm_notice']}",
                _met(not c["warm_notice"]),
            )
        )
    full = [r for r in data.get("memory", []) if r["record"] == "full"]
    if full:
        rows.append(
            (
                '8. `record="full"`, B = 100,000 paper-sized, peak RSS',
                "≤ 700 MiB",
                f"{full[0]['peak_mib']:.0f} MiB",
                _met(full[0]["peak_mib"] <= 700),
            )
        )
    head = [
        "## Targets of the second performance pass",
        "",
        "Each throughput is a ratio against a reference measured in this run: the independent"
        " fused kernel of the same law in `benchmarks/reference.py` (best of its two layouts;"
        " tested to give apfnav's trajectories to 1e-12), or apfnav itself. The machine's"
        f" sqrt+division peak (probe, every thread): {peak64:.3f} G/s float64,"
        f" {t['probe']['float32_Gps']:.3f} G/s float32. Sizes are (B, R, M), 100 iterations.",
        "",
        "On a shared machine a fresh process also waits for a core: the start-up rows give"
        ' the CPU time the command used beside its wall time, and "in CPU time" where only'
        " that meets the target.",
        "",
        "| what | target | measured | met |",
        "|---|---|---|---|",
    ]
    return [*head, *("| " + " | ".join(r) + " |" for r in rows), ""]


def report(data: dict[str, Any]) -> str:
    """perf.md from the measured data."""
    m = data["machine"]
    lines = [
        "# apfnav performance",
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores (`os.cpu_count()`), {m['numba_threads']} Numba"
        f" threads; Python {m['python']}, NumPy {m['numpy']}, Numba {m['numba']}, apfnav"
        f" {m['apfnav']}. Load average (1, 5, 15 min) at the start"
        f" {tuple(round(x, 2) for x in m['load_start'])}, at the end"
        f" {tuple(round(x, 2) for x in m['load_end'])}: on a shared machine the numbers are"
        " pessimistic. Each figure is the best of several repeats after a warm-up run"
        " (compilation excluded); one interaction is one robot–obstacle pair in one step.",
        "",
        *targets(data),
        "## Large batches (float64)",
        "",
        "`simulation` times the engine alone (`with_metrics=False`); `with metrics` adds"
        " `metrics.compute` for every robot. The NumPy baseline broadcasts the same step over"
        " `(B, R, M)` arrays (`benchmarks/baselines.py`, checked against apfnav to 1e-12).",
        "",
        _table(
            data["headline"],
            [
                ("case", "case", ""),
                ("seed", "seed", ""),
                ("B", "B", ""),
                ("R", "R", ""),
                ("M", "M", ""),
                ("interactions", "interactions", ".3g"),
                ("apfnav_s", "simulation s", ".3f"),
                ("apfnav_Gps", "simulation G/s", ".3f"),
                ("with_metrics_Gps", "with metrics G/s", ".3f"),
                ("numpy_Gps", "NumPy G/s", ".4f"),
                ("ratio_numpy", "apfnav / NumPy", ".1f"),
            ],
        ),
        "",
        "## float32",
        "",
        _table(
            data["headline"],
            [
                ("case", "case", ""),
                ("seed", "seed", ""),
                ("apfnav_Gps", "float64 G/s", ".3f"),
                ("float32_Gps", "float32 G/s", ".3f"),
                ("float32_speedup", "speed-up", ".2f"),
                ("float32_max_dev", "max trajectory deviation", ".2g"),
            ],
        ),
        "",
        "## One small scenario: paper scenario 1 against a plain-Python loop",
        "",
        "The plain-Python loop calls the `.py_func` of apfnav's own scalar laws (the same"
        " source). `kernel.run` is one call of the compiled loop from Python; `simulate`"
        " adds the scenario handling, the metrics and the result object.",
        "",
        _table(
            [data["paper1"]],
            [
                ("case", "case", ""),
                ("loop_us_per_step", "kernel.run µs/step", ".3f"),
                ("simulate_us_per_step", "simulate µs/step", ".2f"),
                ("python_us_per_step", "plain Python µs/step", ".2f"),
                ("ratio_loop", "Python / kernel.run", ".0f"),
                ("ratio_simulate", "Python / simulate", ".1f"),
            ],
        ),
        "",
        "## Memory: B = 100,000 paper-sized scenarios (2 robots, 4 obstacles, 100 iterations)",
        "",
        "Each in a process of its own; the peak is VmHWM (`getrusage`'s `ru_maxrss` counts the"
        " benchmark process it was forked from). The process itself (Python, NumPy, Numba,"
        " the compiled kernels) is about 160 MiB of it.",
        "",
        _table(
            data["memory"],
            [
                ("B", "B", ""),
                ("record", "record", ""),
                ("seed", "seed", ""),
                ("seconds", "s", ".2f"),
                ("peak_before_mib", "peak RSS before the batch MiB", ".0f"),
                ("peak_mib", "peak RSS MiB", ".0f"),
                ("ru_maxrss_mib", "getrusage ru_maxrss MiB", ".0f"),
            ],
        ),
        "",
        "## Parameter sweep: in-process against a 2-worker Dask cluster",
        "",
        "`apfnav.sweep.run` of a metrics-only random sweep (`benchmarks/sweep.py`: paper"
        " scenario 2, a random leader start, three gains, both methods) into a fresh Parquet"
        " store, here (every Numba thread) and on a `LocalCluster` of 2 worker processes of one"
        " thread each; `generate + engine` is the same scenarios generated and run by"
        " `simulate_batch` without a store. The ratio is Dask's wall time over in-process"
        " (cluster start-up apart). Both stores hold the same rows (`same rows`).",
        "",
        _table(
            [data["param_sweep"]],
            [
                ("scenarios", "scenarios", ""),
                ("chunk", "chunk", ""),
                ("seed", "seed", ""),
                ("engine_per_s", "generate + engine scenarios/s", ".3g"),
                ("in_process_per_s", "in-process scenarios/s", ".3g"),
                ("dask_per_s", "Dask scenarios/s", ".3g"),
                ("dask_over_in_process", "Dask / in-process", ".2f"),
                ("cluster_start_s", "cluster start s", ".1f"),
                ("dask_with_start_over_in_process", "with start", ".2f"),
                ("same_rows", "same rows", ""),
            ],
        ),
        "",
        "A bench suite as the sweep's base (`benchmarks/sweep.py --suite`): every `sarog` case"
        " crossed with 10 gains and both methods, in-process: building the scenarios from the"
        " suite's cases, the engine alone on them, and the whole sweep into a store.",
        "",
        _table(
            [data["suite_sweep"]] if "suite_sweep" in data else [],
            [
                ("scenarios", "scenarios", ""),
                ("build_per_s", "built scenarios/s", ".3g"),
                ("engine_per_s", "engine scenarios/s", ".3g"),
                ("in_process_per_s", "stored scenarios/s", ".3g"),
            ],
        ),
        "",
        "## Spatial index: grid against all pairs (finite influence radius)",
        "",
        "Obstacles at a fixed density (0.05 per unit area), so the field grows with M; B = 20"
        " scenarios of 2 robots, 100 iterations, one thread (the algorithm, not the threading)."
        " Both give equal trajectories (tested).",
        "",
        _table(
            data["grid"],
            [
                ("influence_radius", "influence radius", ""),
                ("seed", "seed", ""),
                ("M", "M", ""),
                ("all_pairs_us_per_step", "all pairs µs/step", ".2f"),
                ("grid_us_per_step", "grid µs/step", ".2f"),
                ("speedup", "speed-up", ".2f"),
            ],
        ),
        "",
        "## Scaling (scaling.png)",
        "",
        "Time per step is for the whole batch; the baselines ran on the first `B` scenarios"
        " shown in their column and are scaled to the batch.",
    ]
    for axis, rows in data["sweeps"].items():
        lines += [
            "",
            f"### Against {axis}",
            "",
            _table(
                rows,
                [
                    ("seed", "seed", ""),
                    ("B", "B", ""),
                    ("R", "R", ""),
                    ("M", "M", ""),
                    ("apfnav_float64_Gps", "apfnav G/s", ".3g"),
                    ("apfnav_float64_us_per_step", "apfnav µs/step", ".3g"),
                    ("apfnav_float32_Gps", "float32 G/s", ".3g"),
                    ("numpy_B", "NumPy B", ""),
                    ("numpy_Gps", "NumPy G/s", ".3g"),
                    ("python_B", "Python B", ""),
                    ("python_Gps", "Python G/s", ".3g"),
                ],
            ),
        ]
    return "\n".join(lines) + "\n"


def plots(data: dict[str, Any], out: Path) -> None:
    """scaling.png and grid.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(14, 8), constrained_layout=True)
    series = (
        ("apfnav_float64", "apfnav float64", "o-"),
        ("apfnav_float32", "apfnav float32", "s--"),
        ("numpy", "NumPy broadcasting", "^-"),
        ("python", "plain Python", "v-"),
    )
    for col, (axis, rows) in enumerate(data["sweeps"].items()):
        x = [row[axis] for row in rows]
        for key, label, style in series:
            axes[0, col].loglog(x, [row[f"{key}_Gps"] for row in rows], style, label=label)
            axes[1, col].loglog(x, [row[f"{key}_us_per_step"] for row in rows], style)
        fixed = {"B": "R = 2, M = 16", "R": "B = 100, M = 64", "M": "B = 100, R = 2"}[axis]
        axes[0, col].set_title(f"against {axis} ({fixed})")
        axes[1, col].set_xlabel(axis)
    axes[0, 0].set_ylabel("G interactions / s")
    axes[1, 0].set_ylabel("time per step, µs (whole batch)")
    axes[0, 0].legend()
    fig.savefig(out / "scaling.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    for influence in sorted({row["influence_radius"] for row in data["grid"]}):
        rows = [row for row in data["grid"] if row["influence_radius"] == influence]
        x = [row["M"] for row in rows]
        ax.loglog(
            x,
            [row["all_pairs_us_per_step"] for row in rows],
            "o-",
            label=f"all pairs, r={influence}",
        )
        ax.loglog(x, [row["grid_us_per_step"] for row in rows], "s--", label=f"grid, r={influence}")
    ax.set_xlabel("M (obstacles, fixed density)")
    ax.set_ylabel("time per step, µs (B = 20, one thread)")
    ax.legend()
    fig.savefig(out / "grid.png", dpi=110)
    plt.close(fig)
