"""What every command shares: bad input as one line, outputs, options (scenario arguments:
:mod:`apfnav.cli.scenarios`).

Each check is written once here and used by every command that needs it: an output file's
suffix, for what its option asks for, while the options are parsed (:class:`OutputFile`,
:func:`output_option`); every output, its collisions with the inputs included, before
anything runs (:func:`check_outputs`); an output that cannot be written, as one line
(:func:`writing`); bad input raised by the library, as one line (:func:`bad_input`), and
while the engine runs only its refusals of the input, never its other errors, which are bugs
(:func:`simulating`). Nothing
here imports more than the standard library and click: the heavy layers are imported inside
the functions that need them.
"""

from __future__ import annotations

import contextlib
import difflib
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import click

from apfnav.io.paths import OutputPathError
from apfnav.io.paths import check_outputs as _check_paths
from apfnav.viz.canvas import FIGURE_SUFFIXES
from apfnav.world.method_names import ALIASES as METHOD_ALIASES
from apfnav.world.method_names import NAMES as METHOD_NAMES

if TYPE_CHECKING:  # the layers below are imported by the commands that use them
    pass

__all__ = [
    "InputError",
    "OutputFile",
    "bad_input",
    "check_outputs",
    "choose_names",
    "folder_option",
    "format_option",
    "internal_error",
    "output_option",
    "override_options",
    "progress",
    "simulating",
    "stop_option",
    "warn",
    "writing",
]


class InputError(click.ClickException):
    """Bad input: printed as one line, exit code 2."""

    exit_code = 2

    def show(self, file: Any = None) -> None:
        click.echo(f"apfnav: error: {self.format_message()}", err=True)


def warn(message: str) -> None:
    """Print one warning line on standard error."""
    click.echo(f"apfnav: warning: {message}", err=True)


# --------------------------------------------------------------------------------------------
# Outputs: refused before anything runs, and one line when one cannot be written after all
# --------------------------------------------------------------------------------------------
def _check_figure(path: str) -> None:
    from apfnav.viz.canvas import check_figure_path

    check_figure_path(path)


def _check_animation(path: str) -> None:
    from apfnav.viz.animate import MissingWriterError, check_animation_path

    try:
        check_animation_path(path)
    except MissingWriterError as err:  # a missing program, not a bad value
        raise InputError(str(err)) from None


def _check_html(path: str) -> None:
    if Path(path).suffix.lower() not in (".html", ".htm"):
        raise ValueError(f"{path!r} is not an .html file")


_SUFFIX_CHECKS: dict[str, Callable[[str], None]] = {
    "figure": _check_figure,
    "animation": _check_animation,
    "html": _check_html,
}


class OutputFile(click.Path):
    """An output file option, its suffix checked while the options are parsed.

    Parameters
    ----------
    kind : {"file", "figure", "animation", "html"}
        What the file holds: ``"figure"`` needs ``.png``, ``.svg`` or ``.pdf``;
        ``"animation"`` ``.gif`` or ``.mp4`` (and a writer for it); ``"html"`` ``.html``;
        ``"file"`` any suffix.
    """

    def __init__(self, kind: Literal["file", "figure", "animation", "html"] = "file") -> None:
        super().__init__(dir_okay=False)
        self.kind = kind

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        """Return the path given, or fail with the option's name when its suffix is wrong."""
        path = super().convert(value, param, ctx)
        check = _SUFFIX_CHECKS.get(self.kind)
        if check is not None and str(path).strip():  # an empty path: check_outputs says so
            try:
                check(str(path))
            except ValueError as err:
                self.fail(str(err), param, ctx)
        return path


def check_outputs(outputs: Sequence[str | Path | None], inputs: Sequence[str] = ()) -> None:
    """Refuse, before any work is done, outputs that cannot or must not be written.

    So that a run with several outputs never writes one and then fails on the next, and
    never overwrites one of its inputs (see :func:`apfnav.io.paths.check_outputs`). The
    suffix of an output is checked before, as its option is parsed (:class:`OutputFile`).

    Parameters
    ----------
    outputs : sequence of str, Path or None
        Every file the command will write (``None``: an output not asked for).
    inputs : sequence of str
        The files it reads.

    Raises
    ------
    InputError
        Naming the first output refused and why.
    """
    try:
        _check_paths([str(o) for o in outputs if o is not None], inputs=inputs)
    except OutputPathError as err:
        raise InputError(str(err)) from None


@contextlib.contextmanager
def writing(path: str | Path, *, folder: bool = False) -> Iterator[None]:
    """Turn a failure to write ``path`` into bad input: one line, exit 2, no traceback.

    Parameters
    ----------
    path : str or Path
        The file (or, with ``folder``, the output folder) being written.
    folder : bool, default False
        The block writes several files into ``path``: the line names the one that failed.
    """
    try:
        yield
    except OSError as err:
        reason = err.strerror or err
        if folder:
            raise InputError(f"{err.filename or path}: cannot write: {reason}") from None
        raise InputError(f"{path}: cannot write the file: {reason}") from None


@contextlib.contextmanager
def bad_input(*errors: type[Exception]) -> Iterator[None]:
    """Turn the library's refusal of an input into one line, exit 2 (``ValueError`` by default).

    Parameters
    ----------
    *errors : exception types
        What the block raises for bad input (``ScenarioError``, ``SweepError``, ...).
    """
    caught = errors or (ValueError,)
    try:
        yield
    except caught as err:
        raise InputError(str(err)) from None


@contextlib.contextmanager
def simulating() -> Iterator[None]:
    """Run the engine: its refusals of the input are bad input, any other error a bug.

    A ``ScenarioError`` (a scenario or an override refused, naming the file and the field)
    and a ``MemoryLimitError`` (a run beyond the memory limit) are bad input, one line and
    exit 2; anything else raised while the engine runs, a ``ValueError`` included, is an
    internal error, which :func:`apfnav.cli.main` reports on one line with exit code 70.
    """
    from apfnav.engine.memory import MemoryLimitError
    from apfnav.world.base import ScenarioError

    with bad_input(ScenarioError, MemoryLimitError):
        yield


def internal_error(err: BaseException) -> str:
    """The one line that reports an internal error (a bug), without the ``apfnav:`` prefix.

    Parameters
    ----------
    err : BaseException
        The error.

    Returns
    -------
    str
        ``internal error (a bug, please report it): TYPE: MESSAGE`` (the message on one
        line, at most 300 characters).
    """
    message = " ".join(str(err).split())[:300]
    return f"internal error (a bug, please report it): {type(err).__name__}: {message}"


def progress(total: int, desc: str, *, unit: str = "it", initial: int = 0) -> Any:
    """A progress bar on standard error, only when it is a terminal (never in pipes or CI).

    Parameters
    ----------
    total : int
        Steps to go.
    desc : str
        Its label.
    unit : str, default "it"
        What a step is.
    initial : int, default 0
        Steps already done.

    Returns
    -------
    tqdm.tqdm
        The bar: a context manager with ``update``.
    """
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        desc=desc,
        unit=unit,
        file=sys.stderr,
        disable=not sys.stderr.isatty(),
    )


# --------------------------------------------------------------------------------------------
# Options shared by several commands
# --------------------------------------------------------------------------------------------
Decorator = Callable[[Callable[..., Any]], Callable[..., Any]]

stop_option: Decorator = click.option(
    "--stop-at-stall/--no-stop-at-stall",
    default=None,
    help="Stop a run once some robot is stalled and every robot is stalled or at rest"
    " (default: the scenario's detection.stop_at_stall, false unless set).",
)

format_option: Decorator = click.option(
    "--format",
    "fmt",
    type=click.Choice([suffix.removeprefix(".") for suffix in FIGURE_SUFFIXES]),
    default="png",
    show_default=True,
    help="Format of the figures.",
)


def output_option(
    dest: str,
    kind: Literal["file", "figure", "animation", "html"] = "file",
    *,
    name: str = "--out",
    help: str,
    metavar: str | None = None,
    required: bool = True,
) -> Decorator:
    """An option naming an output file (an :class:`OutputFile`: its suffix is checked).

    Parameters
    ----------
    dest : str
        The command's parameter that receives it.
    kind : {"file", "figure", "animation", "html"}, default "file"
        What the file holds (its suffix is checked for it).
    name : str, default "--out"
        The option.
    help : str
        The option's help.
    metavar : str, optional
        How the help shows its value.
    required : bool, default True
        Whether the command needs it (otherwise ``None`` when not given).

    Returns
    -------
    callable
        The decorator adding the option.
    """
    return click.option(
        name,
        dest,
        required=required,
        default=None,
        type=OutputFile(kind),
        metavar=metavar,
        help=help,
    )


def folder_option(dest: str, *, help: str, default: str | None = None) -> Decorator:
    """``--out`` naming an output folder.

    Parameters
    ----------
    dest : str
        The command's parameter that receives it.
    help : str
        The option's help.
    default : str, optional
        The folder when the option is not given (none: the option is required).

    Returns
    -------
    callable
        The decorator adding the option.
    """
    return click.option(
        "--out",
        dest,
        type=click.Path(file_okay=False),
        required=default is None,
        default=default,
        show_default=default is not None,
        callback=_non_empty_folder,
        help=help,
    )


def _non_empty_folder(ctx: click.Context, param: click.Parameter, value: str | None) -> str | None:
    # an empty folder name would mean the current folder: refused before anything runs
    if value == "":
        raise InputError("'': an empty output folder")
    return value


def override_options(*, sides: Sequence[str] = ("right", "left", "auto")) -> Decorator:
    """``--method``, ``--side`` and ``--iterations``: a scenario's values overridden.

    Parameters
    ----------
    sides : sequence of str
        The sides ``--side`` accepts.

    Returns
    -------
    callable
        The decorator adding the three options.
    """
    method = click.option(
        "--method",
        type=click.Choice([*METHOD_NAMES, *METHOD_ALIASES]),
        metavar="METHOD",
        default=None,
        help="Run the scenario as METHOD runs it, one of apfnav bench's methods: "
        + ", ".join(METHOD_NAMES)
        + "; or perpendicular, the perpendicular force on the scenario's own side (or --side).",
    )
    side = click.option(
        "--side",
        type=click.Choice(list(sides)),
        default=None,
        help="Override the perpendicular side (with no --method, classic or perpendicular).",
    )
    iterations = click.option(
        "--iterations",
        type=click.IntRange(min=1),
        default=None,
        help="Override the number of iterations.",
    )

    def add(command: Callable[..., Any]) -> Callable[..., Any]:
        return method(side(iterations(command)))

    return add


def choose_names(value: str | None, known: Sequence[str], what: str, hint: str) -> list[str] | None:
    """Names from a comma-separated list of known names; an unknown one is bad input.

    Parameters
    ----------
    value : str or None
        The option's value (``None``: not given).
    known : sequence of str
        The names allowed.
    what : str
        What a name names (``"suite"``), for the message.
    hint : str
        The option or argument, for the message.

    Returns
    -------
    list of str or None
        The names given, in order, or ``None``.

    Raises
    ------
    click.BadParameter
        For an empty list or an unknown name (with the nearest known name, if any).
    """
    if value is None:
        return None
    names = [v.strip() for v in value.split(",") if v.strip()]
    if not names:
        raise click.BadParameter(f"no {what} given", param_hint=hint)
    for name in names:
        if name not in known:
            close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
            close_hint = f"did you mean {close[0]!r}? " if close else ""
            raise click.BadParameter(
                f"no {what} {name!r}; {close_hint}{what}s: {', '.join(known)}",
                param_hint=hint,
            )
    return names
