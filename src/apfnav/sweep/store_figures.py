"""Read a sweep store back as figures: a rate or a metric over one axis or two.

The success rate (status ``reached``) of each group of scenarios comes with its Wilson score
interval (95%, :func:`apfnav.viz.report.wilson`); a metric's mean with a normal 95%
interval. One axis: a line per method with its interval as a band (a suite sweep: over all
its cases); two axes: a heat map per method; a suite sweep also gets a table per case.
``invalid`` scenarios (a start or the goal inside an obstacle) are left out. Every figure's
numbers are also in ``report.md``, and ``summary.json`` holds the rates per method in
the form of a benchmark summary, so that ``apfnav report DIR`` puts the folder (its table and
figures) into the HTML report. matplotlib is imported inside the drawing functions only.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from apfnav._extras import require
from apfnav.io.atomic import atomic_write_text
from apfnav.sweep.spec import Spec, SweepError
from apfnav.sweep.store import load, open_store, writable
from apfnav.viz.report import wilson

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

__all__ = ["Curve", "axis_columns", "curve", "report", "summary_rows"]

#: An axis with more distinct values than this is put in equal-width bins.
MAX_LEVELS = 24
#: Bins of a continuous axis.
BINS = 10
_Z = 1.96  # the normal quantile of a 95% interval, as in apfnav.viz.report.wilson


def axis_columns(spec: Spec) -> list[str]:
    """The store's columns that hold the axis values, in the spec's order.

    Parameters
    ----------
    spec : Spec
        The sweep.

    Returns
    -------
    list of str
        ``forces.k_r``, ``robots[0].start.x``, ``robots[0].start.y``, ``obstacles.count``...
    """
    out: list[str] = []
    for axis in spec.axes:
        if axis.kind == "discs":
            out.append("obstacles.count")
        elif axis.kind == "vector":
            out += [f"{axis.path}.x", f"{axis.path}.y"]
        else:
            out.append(axis.path)
    return out


@dataclass(frozen=True)
class Curve:
    """A rate or mean per group of an axis (or a pair of axes), for one method.

    Attributes
    ----------
    labels : list of ndarray
        The group values of each axis (bin centres for a binned axis).
    n, value, low, high : ndarray
        Scenarios per group, the rate or mean, and its 95% interval, shaped by the groups.
    """

    labels: list[NDArray[Any]]
    n: NDArray[np.int64]
    value: NDArray[np.float64]
    low: NDArray[np.float64]
    high: NDArray[np.float64]


def _groups(values: NDArray[Any]) -> tuple[NDArray[np.int64], NDArray[Any]]:
    levels = np.unique(values)
    if levels.shape[0] <= MAX_LEVELS or values.dtype == object:
        return np.searchsorted(levels, values).astype(np.int64), levels
    edges = np.linspace(float(levels[0]), float(levels[-1]), BINS + 1)
    which = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, BINS - 1)
    return which.astype(np.int64), (edges[:-1] + edges[1:]) / 2


def curve(columns: list[NDArray[Any]], y: NDArray[np.float64], *, rate: bool) -> Curve:
    """Group ``y`` by the values of one or two axis columns.

    Parameters
    ----------
    columns : list of ndarray
        One or two axis columns (same length as ``y``).
    y : ndarray
        1.0/0.0 successes (``rate``) or metric values (NaN ones are left out).
    rate : bool
        A proportion with Wilson intervals, or a mean with normal intervals.

    Returns
    -------
    Curve
        One entry per group (a grid of them for two axes).

    Examples
    --------
    >>> c = curve([np.array([1, 1, 2, 2])], np.array([1.0, 0.0, 1.0, 1.0]), rate=True)
    >>> c.labels[0].tolist(), c.n.tolist(), c.value.tolist()
    ([1, 2], [2, 2], [0.5, 1.0])
    """
    keep = np.isfinite(y)
    found = [_groups(c[keep]) for c in columns]
    shape = tuple(len(levels) for _, levels in found)
    flat = np.ravel_multi_index(tuple(g for g, _ in found), shape)
    size = math.prod(shape)
    yk = y[keep]
    n = np.bincount(flat, minlength=size)
    total = np.bincount(flat, weights=yk, minlength=size)
    mean = np.divide(total, n, out=np.full(size, np.nan), where=n > 0)
    if rate:
        bounds = [wilson(int(k), int(m)) for k, m in zip(total.tolist(), n.tolist(), strict=True)]
        low, high = (np.array([b[i] for b in bounds]) for i in (0, 1))
    else:
        squares = np.bincount(flat, weights=yk * yk, minlength=size)
        var = np.divide(squares, n, out=np.zeros(size), where=n > 0) - np.nan_to_num(mean) ** 2
        half = _Z * np.sqrt(np.maximum(var, 0.0) / np.maximum(n - 1, 1))
        low, high = mean - half, mean + half
    return Curve(
        [levels for _, levels in found],
        n.reshape(shape),
        mean.reshape(shape),
        np.asarray(low).reshape(shape),
        np.asarray(high).reshape(shape),
    )


def plot_curves(curves: dict[str, Curve], axis: str, metric: str, ax: Axes | None = None) -> Any:
    """One line per method with its 95% interval as a band.

    Parameters
    ----------
    curves : dict of str to Curve
        One-axis curves by method.
    axis, metric : str
        Axis labels.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure if ``None``.

    Returns
    -------
    list of matplotlib.lines.Line2D
        The lines, one per method.
    """
    from apfnav.viz.plotting import figure

    ax = ax if ax is not None else figure(figsize=(6.4, 4.2)).add_subplot()
    lines = []
    for method, c in curves.items():
        x = c.labels[0]
        numeric = x.dtype != object
        xs = x.astype(np.float64) if numeric else np.arange(len(x), dtype=np.float64)
        (line,) = ax.plot(xs, c.value, marker="o", label=method)
        ax.fill_between(xs, c.low, c.high, alpha=0.25, color=line.get_color())
        if not numeric:
            ax.set_xticks(xs, [str(v) for v in x])
        lines.append(line)
    ax.set_xlabel(axis)
    ax.set_ylabel(metric)
    ax.legend()
    return lines


def plot_heatmap(
    c: Curve, axes: tuple[str, str], title: str, ax: Axes | None = None, *, rate: bool = True
) -> Any:
    """A heat map of a two-axis curve, the value and its interval written in each cell.

    Parameters
    ----------
    c : Curve
        A two-axis curve.
    axes : tuple of str
        The axis names (rows, columns).
    title : str
        The title.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a new figure if ``None``.
    rate : bool, optional
        A rate: the colour scale spans 0 to 1 (default), so that maps compare.

    Returns
    -------
    matplotlib.image.AxesImage
        The image.
    """
    from apfnav.viz.plotting import figure

    fig = None
    if ax is None:
        fig = figure(figsize=(6.4, 5.2))
        ax = fig.add_subplot()
    low, high = (0.0, 1.0) if rate else (None, None)
    image = ax.imshow(c.value, origin="lower", aspect="auto", cmap="viridis", vmin=low, vmax=high)
    rows, cols = c.labels
    ax.set_yticks(range(len(rows)), [_fmt(v) for v in rows])
    ax.set_xticks(range(len(cols)), [_fmt(v) for v in cols])
    ax.set_ylabel(axes[0])
    ax.set_xlabel(axes[1])
    ax.set_title(title)
    for i in range(len(rows)):
        for j in range(len(cols)):
            if c.n[i, j]:
                text = f"{c.value[i, j]:.2f}\n[{c.low[i, j]:.2f}, {c.high[i, j]:.2f}]"
                ax.text(j, i, text, ha="center", va="center", fontsize=6, color="w")
    ax.figure.colorbar(image, ax=ax)
    return image


def _fmt(v: Any) -> str:
    return f"{v:.3g}" if isinstance(v, float | np.floating) else str(v)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_")


def report(store: str | Path, out: str | Path, *, metric: str = "success") -> list[Path]:
    """Draw the sweep in ``store`` into ``out``: one figure per axis, heat maps of the first two.

    Parameters
    ----------
    store : str or Path
        The store (finished chunks are used; the report says how many).
    out : str or Path
        Output folder (created).
    metric : str, optional
        ``"success"`` (the rate of status ``reached``) or a numeric column of the store,
        for example ``leader.path_length``.

    Returns
    -------
    list of Path
        The files written: PNG figures, ``report.md`` and ``summary.json``.

    Raises
    ------
    SweepError
        If ``store`` is not a store, holds no rows yet, or has no such metric column.
    """
    require("sweep")
    from apfnav.viz.plotting import save_figure

    opened = open_store(store)
    if not str(out):
        raise SweepError("an empty output folder", field="--out", source="''")
    for name in ("report.md", "summary.json"):
        writable(Path(out) / name, str(out))
    table = load(store)
    if table.num_rows == 0:
        raise SweepError("no chunk is finished yet", source=str(store))
    columns = axis_columns(opened.spec)
    if metric != "success" and metric not in table.column_names:
        raise SweepError(
            f"no such column; numeric columns: {', '.join(table.column_names[4:])}",
            field="metric",
            source=str(store),
        )
    if metric != "success":
        import pyarrow as pa

        kind = table.schema.field(metric).type
        if not (pa.types.is_integer(kind) or pa.types.is_floating(kind)):
            raise SweepError(
                f"not a numeric column (it holds {kind})", field="metric", source=str(store)
            )
    status = np.asarray(table.column("status").to_pylist(), dtype=object)
    ok = status != "invalid"
    rate = metric == "success"
    if rate:
        y = (status == "reached").astype(np.float64)
    else:
        y = np.asarray(table.column(metric).to_numpy(zero_copy_only=False), dtype=np.float64)
    y = np.where(ok, y, np.nan)
    methods = np.asarray(table.column("method").to_pylist(), dtype=object)
    data = {c: _column(table, c) for c in columns}
    label = "success rate" if rate else metric
    folder = Path(out)
    written: list[Path] = []
    lines = [
        f"# Sweep {opened.spec.name}: {label}",
        "",
        f"{table.num_rows} of {opened.spec.total} scenarios ({len(opened.done())} of"
        f" {opened.chunks} chunks), {int((~ok).sum())} invalid left out; 95% intervals"
        f" ({'Wilson' if rate else 'normal'}). Spec sha256 {opened.spec.digest[:12]}.",
    ]
    for col in columns:
        curves = {
            m: curve([data[col][methods == m]], y[methods == m], rate=rate)
            for m in opened.spec.methods
        }
        fig = plot_curves(curves, col, label)[0].figure
        written.append(save_figure(fig, folder / f"{_slug(metric)}-vs-{_slug(col)}.png"))
        lines += ["", f"## {label} against {col}", "", f"| {col} | method | n | {label} | 95% |"]
        lines.append("|---|---|---|---|---|")
        for m, c in curves.items():
            for k, v in enumerate(c.labels[0]):
                lines.append(
                    f"| {_fmt(v)} | {m} | {c.n[k]} | {c.value[k]:.4g} |"
                    f" [{c.low[k]:.4g}, {c.high[k]:.4g}] |"
                )
    if "case" in table.column_names:
        lines += _per_case(opened.spec, _column(table, "case"), methods, y, label, rate=rate)
    if len(columns) >= 2:
        pair = (columns[0], columns[1])
        for m in opened.spec.methods:
            c = curve([data[pair[0]][methods == m], data[pair[1]][methods == m]],
                      y[methods == m], rate=rate)  # fmt: skip
            image = plot_heatmap(c, pair, f"{label}, {m}", rate=rate)
            name = f"{_slug(metric)}-{_slug(pair[0])}-{_slug(pair[1])}-{m}.png"
            written.append(save_figure(image.figure, folder / name))
    written.append(atomic_write_text(folder / "report.md", "\n".join(lines) + "\n"))
    summary = json.dumps(summary_rows(opened.spec, status, methods), indent=1) + "\n"
    written.append(atomic_write_text(folder / "summary.json", summary))
    return written


def _per_case(
    spec: Spec,
    case: NDArray[Any],
    methods: NDArray[Any],
    y: NDArray[Any],
    label: str,
    *,
    rate: bool,
) -> list[str]:
    """The lines of report.md's table of a suite sweep's rate (or mean) per case and method."""
    assert spec.suite is not None
    s = spec.suite
    lines = [
        "",
        f"## {label} per case of suite {s.name} (version {s.version}, seed {s.seed})",
        "",
        f"| case | method | n | {label} | 95% |",
        "|---|---|---|---|---|",
    ]
    curves = {m: curve([case[methods == m]], y[methods == m], rate=rate) for m in spec.methods}
    order = {name: i for i, name in enumerate(s.cases)}
    for name in sorted(set(case.tolist()), key=order.__getitem__):
        for m, c in curves.items():
            k = int(np.searchsorted(c.labels[0], name))
            if k < len(c.labels[0]) and c.labels[0][k] == name:
                lines.append(
                    f"| {name} | {m} | {c.n[k]} | {c.value[k]:.4g} |"
                    f" [{c.low[k]:.4g}, {c.high[k]:.4g}] |"
                )
    return lines


def summary_rows(spec: Spec, status: NDArray[Any], methods: NDArray[Any]) -> list[dict[str, Any]]:
    """The outcome rates per method, as rows of a benchmark ``summary.json``.

    Parameters
    ----------
    spec : Spec
        The sweep (its name is the rows' ``suite``).
    status, methods : ndarray of str
        Every scenario's status and method.

    Returns
    -------
    list of dict
        One row per method: ``suite``, ``method``, ``cases`` (the valid scenarios),
        ``success_rate``, ``collision_rate``, ``stall_rate``, ``timeout_rate`` and
        ``invalid`` (scenarios left out).
    """
    rows = []
    for m in spec.methods:
        mine = status[methods == m]
        valid = mine[mine != "invalid"]
        n = max(len(valid), 1)
        rows.append(
            {
                "suite": f"sweep {spec.name}",
                "method": m,
                "cases": len(valid),
                "success_rate": float(np.sum(valid == "reached")) / n,
                "collision_rate": float(np.sum(valid == "collided")) / n,
                "stall_rate": float(np.sum(valid == "stalled")) / n,
                "timeout_rate": float(np.sum(valid == "max_iterations")) / n,
                "invalid": len(mine) - len(valid),
            }
        )
    return rows


def _column(table: Any, name: str) -> NDArray[Any]:
    values = table.column(name).to_pylist()
    if values and isinstance(values[0], str | bool):
        return np.asarray(values, dtype=object)
    return np.asarray(values, dtype=np.float64)
