"""perf.md and the plots from the measured numbers (see :mod:`benchmarks.run`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

Row = dict[str, Any]

__all__ = ["plots", "report"]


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
        "## Start-up",
        "",
        _table(
            [data["startup"]],
            [
                ("run_paper1_best_s", "`apfnav run paper-1`, fresh process, best s", ".2f"),
                ("run_paper1_median_s", "median s", ".2f"),
                ("import_best_s", "`import apfnav` s", ".2f"),
                ("cold_run_s", "first run, empty cache s", ".1f"),
                ("cold_notice", "said it was compiling", ""),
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
