"""Run suites with methods through the batch engine and write what they measured."""

from __future__ import annotations

import errno
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from apfnav.bench import barn, outdir, records
from apfnav.bench.cases import Case
from apfnav.bench.methods import METHODS, configure
from apfnav.bench.suites import SUITES, build_suite
from apfnav.engine.batch import BatchResult, simulate_batch
from apfnav.world.scenario import ScenarioError

__all__ = ["BenchResult", "Run", "check_output_folder", "run"]

#: Rows kept per trajectory (about): enough to draw a path and to measure net progress.
_KEPT_ROWS = 250


@dataclass(frozen=True)
class Run:
    """One case run with one method: its record and its kept path.

    Attributes
    ----------
    case : Case
        The case.
    method : str
        The method.
    record : dict
        The JSONL record (see the README's "Benchmarks" section).
    path : ndarray, shape (rows, R, 2)
        Kept positions: every ``stride``-th, the last one included.
    """

    case: Case
    method: str
    record: dict[str, Any]
    path: NDArray[np.float64]


@dataclass(frozen=True)
class BenchResult:
    """What :func:`run` measured.

    Attributes
    ----------
    runs : dict
        Suite name -> its runs, cases in order, every method per case.
    summary : list of dict
        One row per (suite, method), see :func:`apfnav.bench.records.summarise`.
    files : list of Path
        The files written (empty without ``out``).
    """

    runs: dict[str, list[Run]]
    summary: list[dict[str, Any]]
    files: list[Path]


def stride(iterations: int) -> int:
    """The largest divisor of ``iterations`` at most ``iterations // 250`` (at least 1).

    So that the kept rows include the last position and the start of the progress window.

    Examples
    --------
    >>> stride(2000), stride(600), stride(100)
    (8, 2, 1)
    """
    top = max(1, iterations // _KEPT_ROWS)
    return max(k for k in range(1, top + 1) if iterations % k == 0)


def _net_progress(case: Case, path: NDArray[np.float64], step: int, n: int) -> list[float]:
    # each robot's net progress toward its target over the last PROGRESS_WINDOW of the run
    s = case.scenario
    window = max(step, int(n * records.PROGRESS_WINDOW) // step * step)
    last = n // step
    first = max(0, last - window // step)
    names = s.robot_names
    goal = np.asarray(s.goal.position)
    out = []
    for i, robot in enumerate(s.robots):
        if robot.follows is None:
            t0 = t1 = goal
        else:
            j = names.index(robot.follows)
            t0, t1 = path[first, j], path[last, j]
        out.append(float(np.hypot(*(path[first, i] - t0)) - np.hypot(*(path[last, i] - t1))))
    return out


def _record(case: Case, method: str, out: BatchResult, b: int, step: int) -> Run:
    summary = out.summary(b)
    s = case.scenario
    robots = summary["robots"]
    leader = robots[s.leader_index]
    n = int(out.iterations_run[b])
    path = np.asarray(out.trajectory(b), dtype=np.float64)
    status = summary["status"]
    success = status == "reached" and (
        not case.team or all(r["status"] == "reached" for r in robots)
    )
    progress = _net_progress(case, path, step, n)
    straight = math.dist(s.goal.position, s.leader.start)
    # the leader's progress while it is away from the goal, else its followers'
    away = [i for i, r in enumerate(robots) if r["status"] != "reached"]
    if s.leader_index in away:
        away = [s.leader_index]
    stuck = status == "stalled" or (
        status == "max_iterations"
        and all(progress[i] < records.PROGRESS_FRACTION * straight for i in away)
    )
    clearances = [r["min_clearance"] for r in robots if r["min_clearance"] is not None]
    kinds = [r["stall_kind"] for r in robots if r["stall_kind"] is not None]
    reached_at = leader["reached_at"]  # the first iteration at the goal, as in a result
    time_s = None if reached_at is None else reached_at * s.dt
    record = {
        "suite": case.suite,
        "case": case.case,
        "method": method,
        "seed": case.seed,
        "case_seed": case.case_seed,
        "status": status,
        "success": success,
        "stall_kind": kinds[0] if status == "stalled" and kinds else None,
        "stuck": stuck,
        "reached_at": reached_at,
        "time_s": time_s,
        "path_length": leader["path_length"],
        "path_ratio": leader["path_ratio"],
        "min_clearance": min(clearances) if clearances else None,
        "collided": status == "collided",
        "final_distance": leader["final_distance"],
        "net_progress": min(progress),
        "iterations": n,
        "dt": s.dt,
        "barn_score": None
        if case.optimal_path_length is None
        else barn.score(success, time_s, case.optimal_path_length),
    }
    return Run(case, method, record, path)


def _check(suites: Sequence[str], methods: Sequence[str]) -> None:
    for name in suites:
        if name not in SUITES:
            raise KeyError(f"no suite {name!r}; suites: {', '.join(SUITES)}")
    for name in methods:
        if name not in METHODS:
            raise KeyError(f"no method {name!r}; methods: {', '.join(METHODS)}")


def check_output_folder(
    out: str | Path | None, suites: Sequence[str], worlds: str | Path | None
) -> None:
    """Refuse an output folder inside the folder of world files that a suite reads.

    Its ``summary.json`` would be read as a world file by the next run over that folder
    (and a world file could be overwritten). Suites that read no world file are not
    concerned. Symbolic links are followed on both sides.

    Parameters
    ----------
    out : str or Path or None
        The output folder (``None``: nothing is written).
    suites : sequence of str
        The suites to run.
    worlds : str or Path or None
        Their folder of BARN world files (default :func:`apfnav.bench.barn.default_worlds`).

    Raises
    ------
    ScenarioError
        Naming both folders.
    """
    if out is None or not any(SUITES[s].reads_worlds for s in suites if s in SUITES):
        return
    folder = (barn.default_worlds() if worlds is None else Path(worlds)).resolve()
    target = Path(out).resolve()
    if target == folder or folder in target.parents:
        raise ScenarioError(
            f"the output folder {out} is inside the folder of BARN world files {folder}"
            " (its files would be read as worlds): write elsewhere",
            source=str(out),
        )


def run(
    suites: Sequence[str],
    *,
    methods: Sequence[str] | None = None,
    out: str | Path | None = None,
    seed: int = 0,
    worlds: str | Path | None = None,
    limit: int | None = None,
    progress: Callable[[int], object] | None = None,
    threads: int | None = None,
    fmt: str = "png",
    html: bool = False,
    replace: bool = False,
) -> BenchResult:
    """Run every case of every suite with every method; optionally write the outputs.

    Each (suite, method) is one :func:`apfnav.simulate_batch` call. With ``out`` the folder
    receives ``SUITE.jsonl`` per suite, ``summary.json``, ``summary.csv``, ``summary.md``,
    ``SUITE-success.png`` (success rate per method with 95% Wilson intervals) and
    ``SUITE-worst.png`` (the worst runs, paths over the obstacles), ``.svg`` or ``.pdf``
    instead with ``fmt``. The folder holds that call's files only: it must be new or empty,
    or with ``replace`` an earlier benchmark's folder, which is then replaced whole once the
    new one is complete; an interrupted or failed run leaves it as it was
    (:mod:`apfnav.bench.outdir`).

    Parameters
    ----------
    suites : sequence of str
        Names from :data:`apfnav.bench.suites.SUITES`.
    methods : sequence of str, optional
        Names from :data:`apfnav.bench.methods.METHODS` (default: all of them). A suite or
        method named twice runs once (the first place it is named).
    out : str or Path, optional
        Output folder; nothing is written without it.
    seed : int, optional
        Benchmark seed (default 0).
    worlds : str or Path, optional
        Folder of BARN world files for ``barn`` and ``barn-team``.
    limit : int, optional
        Run only the first ``limit`` cases of each suite.
    progress : callable, optional
        Called with the number of runs finished after each batch (as ``tqdm.update``).
    threads : int, optional
        Threads of the batch engine (default: Numba's).
    fmt : {"png", "svg", "pdf"}, optional
        Format of the figures (default ``"png"``).
    html : bool, optional
        Also write ``report.html`` (:func:`apfnav.viz.report.write_report` of the folder).
    replace : bool, optional
        Replace an earlier benchmark's output folder whole (default: refuse it).

    Returns
    -------
    BenchResult
        Runs, summary rows and the files written.

    Raises
    ------
    KeyError
        An unknown suite or method.
    apfnav.ScenarioError
        A BARN world file that does not load, or ``out`` inside the folder of world files
        (:func:`check_output_folder`).
    FileNotFoundError
        ``out`` is an empty path (checked before anything runs).
    apfnav.bench.outdir.OutputFolderError
        ``out`` holds files, and is not an earlier benchmark's folder given with ``replace``
        (checked before anything runs).

    Examples
    --------
    >>> res = run(["peers"], methods=["classic", "perpendicular-right"])
    >>> [(r["method"], r["success_rate"]) for r in res.summary]
    [('classic', 0.25), ('perpendicular-right', 0.75)]
    """
    if out is not None and not str(out):
        raise FileNotFoundError(errno.ENOENT, "an empty output folder", "")
    names = list(dict.fromkeys(METHODS if methods is None else methods))  # once each, in order
    suites = list(dict.fromkeys(suites))
    _check(suites, names)
    check_output_folder(out, suites, worlds)
    if out is not None:
        outdir.check_folder(out, replace=replace)
    built = {s: build_suite(s, seed=seed, worlds=worlds, limit=limit) for s in suites}
    runs: dict[str, list[Run]] = {}
    rows = []
    for suite, cases in built.items():
        by_method: dict[str, list[Run]] = {}
        for method in names:
            t0 = time.perf_counter()
            scenarios = [configure(method, c) for c in cases]
            step = stride(math.gcd(*(s.iterations for s in scenarios)))
            result = simulate_batch(scenarios, record=f"every:{step}", threads=threads)
            by_method[method] = [_record(c, method, result, b, step) for b, c in enumerate(cases)]
            wall = time.perf_counter() - t0
            rows.append(records.summarise([r.record for r in by_method[method]], wall))
            if progress is not None:
                progress(len(cases))
        runs[suite] = [by_method[m][i] for i in range(len(cases)) for m in names]
    files: list[Path] = []
    if out is not None:
        with outdir.staged(out) as staged:
            written = _write(staged, runs, rows, fmt)
            if html:
                written.append(_write_html(staged, Path(out)))
        files = [Path(out) / p.name for p in written]
    return BenchResult(runs=runs, summary=rows, files=files)


def _write_html(staged: Path, out: Path) -> Path:
    # the report of the staged folder, naming the folder it is moved to
    from apfnav.io.atomic import atomic_write_text
    from apfnav.viz.report import build_report, render_report

    report = build_report([staged])
    report.sources = [str(out)]
    return atomic_write_text(staged / "report.html", render_report(report))


def _write(
    folder: Path, runs: dict[str, list[Run]], rows: list[dict[str, Any]], fmt: str = "png"
) -> list[Path]:
    from apfnav.viz import benchfig

    files = []
    for suite, suite_runs in runs.items():
        files.append(records.write_jsonl(folder / f"{suite}.jsonl", [r.record for r in suite_runs]))
    files += records.write_summaries(folder, rows)
    for suite, suite_runs in runs.items():
        suite_rows = [r for r in rows if r["suite"] == suite]
        origins = {r["method"]: METHODS[r["method"]].origin for r in suite_rows}
        files.append(
            benchfig.save_success_figure(suite_rows, folder / f"{suite}-success.{fmt}", origins)
        )
        worst = worst_runs(suite_runs)
        if worst:
            files.append(benchfig.save_gallery(worst, folder / f"{suite}-worst.{fmt}"))
    return files


def worst_runs(runs: Sequence[Run], count: int = 6) -> list[Run]:
    """The worst failures of a suite, at most one per case: collisions first, then the
    runs that end farthest from the goal relative to where they started.

    Parameters
    ----------
    runs : sequence of Run
        The suite's runs.
    count : int, optional
        How many (default 6).

    Returns
    -------
    list of Run
        The worst failed runs, worst first (empty when every run succeeded).
    """

    def badness(r: Run) -> tuple[bool, float]:
        s = r.case.scenario
        straight = math.dist(s.goal.position, s.leader.start) or 1.0
        return (r.record["collided"], r.record["final_distance"] / straight)

    failed = sorted((r for r in runs if not r.record["success"]), key=badness, reverse=True)
    out: list[Run] = []
    seen: set[str] = set()
    for r in failed:
        if r.case.case not in seen:
            out.append(r)
            seen.add(r.case.case)
        if len(out) == count:
            break
    return out
