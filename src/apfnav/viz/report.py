"""One self-contained HTML report of runs, batches or a benchmark.

:func:`build_report` reads any mix of

* a result JSON (``apfnav run --json``): one row, and for a single run its paths, its
  animation and its field figure;
* a batch JSONL (``apfnav batch``): one row per scenario, the success rate per method and
  the paths of the worst cases (when the lines keep trajectories);
* a benchmark folder (``apfnav bench --out DIR``): its ``summary.json`` (one row per suite
  and method), the success rate per method of each suite with 95% Wilson intervals, the
  worst cases of its ``SUITE.jsonl`` files, and the figures it holds;

and :func:`write_report` renders it with the Jinja2 template ``templates/report.html.j2``
into one HTML file: figures are inlined as ``data:`` URIs (SVG, and the animation as GIF),
the small sorting script is inline, and a Content-Security-Policy forbids every other source,
so the page loads nothing from the network. The tables and the records they are read from
are :mod:`apfnav.viz.tables`'s (its public names are importable from here too).
"""

from __future__ import annotations

import base64
import io
import math
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from apfnav._extras import require
from apfnav.io.atomic import atomic_write_text
from apfnav.viz.plotting import figure, outside_legend, plot_paths, plot_scene, robot_colour
from apfnav.viz.scene import family_legend, method_colour, method_family
from apfnav.viz.tables import (
    BENCH_COLUMNS,
    CASE_COLUMNS,
    RUN_COLUMNS,
    Cell,
    Report,
    ReportFigure,
    ReportTable,
    badness,
    check_case,
    check_result,
    check_summary_row,
    method_label,
    new_table,
    read_json,
    read_jsonl,
    run_row,
    table_row,
    wilson,
)
from apfnav.world.base import ScenarioError

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from apfnav.analysis.result import Result

__all__ = [
    "Cell",
    "Report",
    "ReportFigure",
    "ReportTable",
    "build_report",
    "render_report",
    "wilson",
    "write_report",
]

_WORST = 4  # paths drawn
_WORST_ROWS = 20  # rows of the worst-case table


def _uri(fig: Figure) -> str:
    fig.savefig(buf := io.BytesIO(), format="svg", metadata={"Date": None, "Creator": None})
    return "data:image/svg+xml;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _file_uri(path: Path) -> str:
    mime = {".png": "image/png", ".svg": "image/svg+xml", ".gif": "image/gif"}[path.suffix.lower()]
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _success_figure(groups: dict[str, dict[str, tuple[int, int]]], title: str) -> Figure:
    """Bars of success rate per method with Wilson intervals, one panel per group."""
    fig = figure(
        figsize=(max(4.0, 1.3 * max(len(g) for g in groups.values()) + 2), 3.2 * len(groups))
    )
    axes = fig.subplots(len(groups), 1, squeeze=False)[:, 0]
    for ax, (name, methods) in zip(axes, groups.items(), strict=True):
        labels = list(methods)
        rates = [s / n if n else 0.0 for s, n in methods.values()]
        bounds = [wilson(s, n) for s, n in methods.values()]
        err = [
            [max(0.0, r - lo) for r, (lo, _) in zip(rates, bounds, strict=True)],
            [max(0.0, hi - r) for r, (_, hi) in zip(rates, bounds, strict=True)],
        ]
        ax.bar(labels, rates, yerr=err, capsize=4, color=[method_colour(m) for m in labels])
        family_legend(ax, [method_family(m) for m in labels])
        for x, ((won, n), rate) in enumerate(zip(methods.values(), rates, strict=True)):
            ax.annotate(f"{won}/{n}", (x, min(rate, 0.9) + 0.03), ha="center", fontsize="small")
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("success rate")
        ax.set_title(f"{name}: {title}", fontsize="medium")
        ax.tick_params(axis="x", labelrotation=20)
    return fig


def _worst_paths(records: list[tuple[str, dict[str, Any]]]) -> Figure | None:
    """The paths of the worst runs that keep trajectories, over their obstacles."""
    from apfnav.world.scenario import parse_scenario

    drawn = [
        (src, r)
        for src, r in records
        if all(isinstance(rb.get("trajectory"), list) for rb in r.get("robots", []))
        and isinstance(r.get("parameters"), dict)
    ]
    drawn.sort(key=lambda sr: badness(run_row(sr[1], sr[0], sr[0])))
    drawn = drawn[:_WORST]
    if not drawn:
        return None
    fig = figure(figsize=(4.2 * len(drawn) + 1.5, 4.4))
    axes = fig.subplots(1, len(drawn), squeeze=False)[0]
    for ax, (src, record) in zip(axes, drawn, strict=True):
        scenario = parse_scenario(record["parameters"], source=src)
        plot_scene(ax, scenario)
        for i, robot in enumerate(record["robots"]):
            xy = list(zip(*robot["trajectory"], strict=True))
            ax.plot(xy[0], xy[1], color=robot_colour(i), linewidth=1.4, label=robot.get("name"))
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(
            f"{record.get('scenario')}: {method_label(record)}\n{record.get('status')}",
            fontsize="small",
        )
    outside_legend(axes[-1])
    return fig


def _single_run(result: Result, report: Report, *, animation: bool) -> None:
    from apfnav.viz.animate import frame_indices, save_animation
    from apfnav.viz.field import plot_field

    s = result.scenario
    fig = figure()
    plot_paths(result, fig.add_subplot())
    report.figures.append(ReportFigure("paths", f"Paths: {s.name}", _uri(fig)))
    if animation:
        every = max(1, math.ceil(result.trajectory.shape[0] / 100))  # at most ~100 frames
        with tempfile.TemporaryDirectory() as tmp:
            gif = save_animation(result, Path(tmp) / "run.gif", every=every, dpi=60.0)
            n = len(frame_indices(result.trajectory.shape[0], every))
            report.figures.append(
                ReportFigure(
                    "animation",
                    f"Animation: {s.name}",
                    _file_uri(gif),
                    f"{n} frames, one per {every} iteration(s)",
                )
            )
    field = plot_field(s, robot=s.leader_index, resolution=81)
    report.figures.append(
        ReportFigure(
            "field",
            f"Field of the leader: {s.name}",
            _uri(field.figure),
            "Left the classic APF, right the perpendicular force: heat map the classic potential"
            " (log scale), streamlines the total force, and the path each method takes.",
        )
    )


def _own_files(folder: Path, *patterns: str) -> list[Path]:
    """The folder's own regular files matching the patterns, sorted: a symbolic link (to a
    file elsewhere, or anywhere) and anything not a file are left out, never read."""
    found = {p for pattern in patterns for p in folder.glob(pattern)}
    return sorted(p for p in found if not p.is_symlink() and p.is_file())


def build_report(
    sources: Iterable[str | Path],
    *,
    title: str = "apfnav report",
    animation: bool = True,
    progress: Callable[[int], object] | None = None,
) -> Report:
    """Read result JSONs, batch JSONLs and benchmark folders into a :class:`Report`.

    Parameters
    ----------
    sources : iterable of str or Path
        Files (``.json`` a result, ``.jsonl`` a batch or a benchmark suite) and folders (a
        benchmark output: ``summary.json``, ``SUITE.jsonl`` files and figures).
    title : str, optional
        The page title.
    animation : bool, optional
        For a single result JSON, include its animation (default).
    progress : callable, optional
        Called with 1 after each source is read.

    Returns
    -------
    Report
        The tables and figures.

    Raises
    ------
    ScenarioError
        If a source is missing or not one of those formats, or a record holds what the page
        cannot read (a string where a metric belongs: see
        :func:`apfnav.viz.tables.check_result`); the message names the file, the line, the
        field and the reason. Inside a benchmark folder only its own regular files are read
        (a symbolic link is left out).
    """
    from apfnav.viz.replay import replay_record

    report = Report(title=title)
    runs = new_table("runs", "Runs", RUN_COLUMNS)
    summary = new_table("summary", "Benchmark summary", BENCH_COLUMNS)
    worst = new_table("worst", "Worst benchmark cases", CASE_COLUMNS)
    records: list[tuple[str, dict[str, Any]]] = []
    cases: list[dict[str, Any]] = []
    singles: list[tuple[str, dict[str, Any]]] = []
    folders: list[Path] = []
    for src in sources:
        path = Path(src)
        report.sources.append(str(src))
        if not path.exists():
            raise ScenarioError("no such file or folder", source=str(path))
        if path.is_dir():
            folders.append(path)
            own = _own_files(path, "summary.json")
            data = read_json(own[0]) if own else None
            if not isinstance(data, list):
                raise ScenarioError(
                    "not a benchmark folder (needs summary.json of its own, a list of rows)",
                    source=str(path),
                )
            for n, row in enumerate(data):
                check_summary_row(row, str(path / "summary.json"), f"[{n}]")
                summary.rows.append(table_row(row, BENCH_COLUMNS))
            cases += _bench_cases(path, data)
        elif path.suffix.lower() == ".jsonl":
            for n, record in enumerate(read_jsonl(path), 1):
                if "suite" in record and "case" in record:
                    check_case(record, str(path), f"line {n}")
                    cases.append(record)
                else:
                    check_result(record, str(path), f"line {n}")
                    runs.rows.append(
                        table_row(run_row(record, path.name, f"{path}: line {n}"), RUN_COLUMNS)
                    )
                    records.append((f"{path}: line {n}", record))
        else:
            record = read_json(path)
            if not isinstance(record, dict):
                raise ScenarioError("not a result JSON (not an object)", source=str(path))
            check_result(record, str(path))
            runs.rows.append(table_row(run_row(record, path.name, str(path)), RUN_COLUMNS))
            records.append((str(path), record))
            singles.append((str(path), record))
        if progress is not None:
            progress(1)
    if summary.rows:
        report.tables.append(summary)
        groups: dict[str, dict[str, tuple[int, int]]] = {}
        for row in summary.rows:
            suite, method, count, rate = (row[i].value for i in range(4))
            cases_n = int(count) if count else 0
            groups.setdefault(suite, {})[method] = (round(float(rate or 0) * cases_n), cases_n)
        report.figures.append(
            ReportFigure(
                "bench-success",
                "Success rate per method",
                _uri(_success_figure(groups, "success rate (95% Wilson interval)")),
            )
        )
    failed = sorted((r for r in cases if r.get("status") != "reached"), key=badness)
    if cases:
        worst.rows = [table_row(r, CASE_COLUMNS) for r in failed[:_WORST_ROWS]]
        worst.note = (
            f"{len(failed)} of {len(cases)} cases did not reach; the worst"
            f" {len(worst.rows)}: collided first, then stalled, then out of iterations, by"
            " least clearance within each."
        )
        report.tables.append(worst)
    if runs.rows:
        report.tables.append(runs)
    if len(records) > 1 or (records and not singles):  # a lone result JSON: see below
        by_method: dict[str, tuple[int, int]] = {}
        for _, r in records:
            s, n = by_method.get(method_label(r), (0, 0))
            by_method[method_label(r)] = (s + (r.get("status") == "reached"), n + 1)
        report.figures.append(
            ReportFigure(
                "run-success",
                "Runs reaching the goal, per method",
                _uri(
                    _success_figure({"runs": by_method}, "status 'reached' (95% Wilson interval)")
                ),
            )
        )
        worst_fig = _worst_paths(records)
        if worst_fig is not None:
            report.figures.append(
                ReportFigure("worst-paths", "Paths of the worst runs", _uri(worst_fig))
            )
    for folder in folders:
        for img in _own_files(folder, "*.svg", "*.png"):
            report.figures.append(
                ReportFigure(f"bench-{img.stem}", f"{folder.name}/{img.name}", _file_uri(img))
            )
    if len(singles) == 1 and len(records) == 1:  # one run: its paths, animation and field
        src, record = singles[0]
        _single_run(replay_record(record, source=src), report, animation=animation)
    return report


def _bench_cases(folder: Path, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The records of a benchmark folder, refused if its files come from different runs.

    Each ``SUITE.jsonl`` must hold the (suite, method) pairs of ``summary.json`` for that
    suite, and each figure must be of a suite of ``summary.json``: a folder that an older
    version's second ``apfnav bench`` left half replaced is named, never mixed.
    """
    pairs = {(row["suite"], row["method"]) for row in rows}
    suites = {suite for suite, _ in pairs}
    hint = "files of different 'apfnav bench' runs; rerun it into a new folder (or --force)"
    cases: list[dict[str, Any]] = []
    for jl in _own_files(folder, "*.jsonl"):
        records = []
        for n, r in enumerate(read_jsonl(jl), 1):
            if "suite" in r and "case" in r:
                check_case(r, str(jl), f"line {n}")
                records.append(r)
        found = {(r["suite"], r.get("method")) for r in records}
        expected = {p for p in pairs if p[0] == jl.stem}
        if found != expected:
            raise ScenarioError(f"not the run of {folder / 'summary.json'}: {hint}", source=str(jl))
        cases += records
    for img in sorted(folder.iterdir()):
        stem, dash, kind = img.stem.rpartition("-")
        if dash and kind in ("success", "worst") and stem not in suites:
            raise ScenarioError(
                f"a figure of suite {stem!r}, not in summary.json: {hint}", source=str(img)
            )
    return cases


def render_report(report: Report) -> str:
    """Render a report with the package's Jinja2 template.

    Parameters
    ----------
    report : Report
        The report.

    Returns
    -------
    str
        The HTML page.
    """
    require("report")
    import jinja2

    from apfnav._version import __version__

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("apfnav.viz", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    return env.get_template("report.html.j2").render(
        title=report.title,
        version=__version__,
        sources=report.sources,
        tables=report.tables,
        figures=report.figures,
    )


def write_report(sources: Iterable[str | Path], path: str | Path, **kwargs: Any) -> Path:
    """Build (:func:`build_report`) and render a report, and write it atomically.

    Parameters
    ----------
    sources : iterable of str or Path
        As in :func:`build_report`.
    path : str or Path
        The HTML file.
    **kwargs
        Passed on to :func:`build_report`.

    Returns
    -------
    Path
        The file written.
    """
    require("report")
    return atomic_write_text(path, render_report(build_report(sources, **kwargs)))
