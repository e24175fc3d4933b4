"""Figures as files: a figure outside pyplot, and atomic writes by the file's suffix.

Split from :mod:`apfnav.viz.plotting` (which re-exports all of it): every figure of apfnav is
made by :func:`figure` and written by :func:`save_figure`, in ``.png``, ``.svg`` or ``.pdf``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from apfnav.io.atomic import atomic_path

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["FIGURE_SUFFIXES", "check_figure_path", "figure", "save_figure"]

#: The figure formats written, chosen by the file's suffix.
FIGURE_SUFFIXES = (".png", ".svg", ".pdf")


def check_figure_path(path: str | Path) -> str:
    """Return the format of a figure file from its suffix, or refuse it.

    Parameters
    ----------
    path : str or Path
        The output file.

    Returns
    -------
    str
        ``"png"``, ``"svg"`` or ``"pdf"``.

    Raises
    ------
    ValueError
        If the suffix is none of :data:`FIGURE_SUFFIXES` (case-insensitive).

    Examples
    --------
    >>> check_figure_path("out/field.SVG")
    'svg'
    >>> check_figure_path("run.gif")
    Traceback (most recent call last):
    ...
    ValueError: 'run.gif' is not a .png, .svg or .pdf file
    """
    suffix = Path(path).suffix.lower()
    if suffix not in FIGURE_SUFFIXES:
        raise ValueError(f"{str(path)!r} is not a .png, .svg or .pdf file")
    return suffix[1:]


def figure(*, figsize: tuple[float, float] = (6.4, 5.6), dpi: float = 120.0) -> Figure:
    """Return a new figure on an Agg canvas, outside pyplot (nothing to close, no display).

    Parameters
    ----------
    figsize : tuple of float, optional
        Size in inches.
    dpi : float, optional
        Resolution used when saving.

    Returns
    -------
    Figure
        The figure, with no axes yet.

    Examples
    --------
    >>> fig = figure()
    >>> type(fig.canvas).__name__, len(fig.axes)
    ('FigureCanvasAgg', 0)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Figure, path: str | Path, *, dpi: float | None = None) -> Path:
    """Write a figure to ``path`` atomically; the format follows the suffix.

    Parameters
    ----------
    fig : Figure
        The figure.
    path : str or Path
        Output file, for example ``out/fig2.png``, ``out/fig2.svg`` or ``out/fig2.pdf``.
    dpi : float, optional
        Resolution of a PNG (and of the images inside an SVG or PDF); default the figure's.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    ValueError
        If the suffix is not one of :data:`FIGURE_SUFFIXES` (nothing is written).
    """
    final = Path(path)
    fmt = check_figure_path(final)
    with atomic_path(final) as tmp:
        fig.savefig(tmp, format=fmt, metadata=_METADATA[fmt], dpi=dpi or "figure")
    return final


#: Reproducible files: no creation date in a PDF, no software stamp anywhere.
_METADATA: dict[str, dict[str, Any]] = {
    "png": {"Software": None},
    "svg": {"Date": None, "Creator": None},
    "pdf": {"CreationDate": None, "Creator": None, "Producer": None},
}
