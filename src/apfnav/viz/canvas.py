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

__all__ = ["FIGURE_SUFFIXES", "check_figure_path", "figure", "plain_text", "save_figure"]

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

    fig = _figure_class()(figsize=figsize, dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


_FIGURE_CLASS: list[type] = []


def _figure_class() -> type[Figure]:
    """A Figure that draws names as text: titles never as mathtext, and any other text
    that is not valid mathtext as it is (a scenario, suite or method name with ``$``, ``\\``
    or ``^_`` used to stop the figure with a parse error)."""
    if _FIGURE_CLASS:
        return _FIGURE_CLASS[0]
    from matplotlib.figure import Figure

    class PlainTextFigure(Figure):
        """A figure whose titles are plain text, and whose other texts are plain unless they
        are valid mathtext (apfnav's own labels, such as ``$l_s$``, stay mathtext)."""

        def draw(self, renderer: Any) -> None:
            plain_text(self)
            super().draw(renderer)

    _FIGURE_CLASS.append(PlainTextFigure)
    return PlainTextFigure


def plain_text(fig: Figure) -> None:
    """Make a figure's titles plain text, and every other text that is not valid mathtext.

    Every figure of :func:`figure` does this before it is drawn; call it on a figure made
    elsewhere. A title (of an axes, or the figure's) shows what it names, never mathtext.

    Parameters
    ----------
    fig : Figure
        The figure, changed in place.
    """
    from matplotlib.text import Text

    # matplotlib keeps the figure's title and the axes' left and right titles privately
    titles = {id(getattr(fig, "_suptitle", None))}
    texts: list[Text] = list(fig.findobj(Text))
    for ax in fig.axes:
        titles |= {id(getattr(ax, name, None)) for name in ("title", "_left_title", "_right_title")}
        texts += ax.xaxis.get_majorticklabels() + ax.yaxis.get_majorticklabels()
    for text in texts:
        if text.get_parse_math() and (id(text) in titles or not _valid_math(text.get_text())):
            text.set_parse_math(False)


def _valid_math(s: str) -> bool:
    from matplotlib import cbook
    from matplotlib.mathtext import MathTextParser

    if not cbook.is_math_text(s):
        return True  # drawn as text anyway
    try:
        MathTextParser("path").parse(s)
    except ValueError:
        return False
    return True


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
