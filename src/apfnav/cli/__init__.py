"""The ``apfnav`` command line: a thin layer over the library.

Every command is reachable as ``main(argv)``, which returns the exit code instead of exiting: 0
on success (``run`` succeeds whenever the simulation ran, whatever the robots' status: the
status is in its output), 1 when ``reproduce`` finds a claim of the paper not met, 2 on bad
input: a scenario that does not load, an unknown option or value, an output file that cannot or
must not be written (checked, every one, before anything runs), a run too large for the memory
limit, a replay that differs with ``--strict``, a command whose optional extra is not installed
(``apfnav sweep`` needs ``apfnav[sweep]``, ``apfnav report`` ``apfnav[report]``). Bad input is
reported on one line of standard error (naming the file, the field and the reason) with no
traceback, and no output file is written. A signal ends a command with ``128 + signal`` (130
Ctrl-C, 143 SIGTERM, 129 SIGHUP) and one line, its temporary files removed; 141 when the reader
of the standard output left (``| head``); 70 is an internal error (a bug), also one line: an
error raised inside the engine is one, a ``ValueError`` included, unless it is the schema's own
refusal or the memory limit (:func:`apfnav.cli.common.simulating`). ``batch`` exits 1 when some
scenarios failed in the engine and the others' records were written (each failed one named on
stderr).

The commands live in one module each (:mod:`apfnav.cli.run`: run, batch and list;
:mod:`~apfnav.cli.reproduce`; :mod:`~apfnav.cli.bench`; :mod:`~apfnav.cli.sweep`;
:mod:`~apfnav.cli.pictures`: animate, field and report; :mod:`~apfnav.cli.warmup`), and what
they share (bad input, outputs checked before anything runs, the common options) in
:mod:`apfnav.cli.common`. Each command imports the layers it uses inside its function, so that
``--help``, ``--version``, ``list`` and argument errors load no compiler.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
from collections.abc import Sequence

import click

from apfnav._extras import MissingExtraError
from apfnav.cli.bench import bench_cmd
from apfnav.cli.common import InputError, internal_error
from apfnav.cli.pictures import animate_cmd, field_cmd, report_cmd
from apfnav.cli.reproduce import reproduce_cmd
from apfnav.cli.run import batch_cmd, list_cmd, run_cmd
from apfnav.cli.scenarios import resolve_document, resolve_scenario
from apfnav.cli.sweep import sweep_cmd
from apfnav.cli.warmup import warmup_cmd
from apfnav.io.signals import Interrupted, exit_code, exit_on_signals, signal_name

__all__ = ["InputError", "cli", "main", "resolve_document", "resolve_scenario"]


def _print_version(ctx: click.Context, param: click.Parameter, value: bool) -> None:
    # the version is read only when asked for (reading the package metadata takes time)
    if not value or ctx.resilient_parsing:
        return
    from apfnav._version import __version__

    click.echo(f"apfnav, version {__version__}")
    ctx.exit()


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.option(
    "--version",
    is_flag=True,
    expose_value=False,
    is_eager=True,
    callback=_print_version,
    help="Show the version and exit.",
)
def cli() -> None:
    """Artificial-potential-field navigation with the perpendicular-force escape.

    Exit codes: 0 success, 1 a paper claim not reproduced, 2 bad input.
    """


for _command in (
    run_cmd,
    list_cmd,
    reproduce_cmd,
    animate_cmd,
    field_cmd,
    report_cmd,
    warmup_cmd,
    batch_cmd,
    bench_cmd,
    sweep_cmd,
):
    cli.add_command(_command)


def _usage_line(err: click.UsageError) -> str:
    """One line for a usage error: where, what, and where to find help."""
    command = err.ctx.command_path if err.ctx is not None else "apfnav"
    message = " ".join(err.format_message().split())
    return f"{command}: error: {message} (see '{command} --help')"


def _exit_now(code: int) -> None:
    """End the process at once with ``code``.

    An interrupted compiled loop may still run in its worker thread, and the interpreter's
    clean-up would then take seconds for nothing: every output is settled by now.
    """
    with contextlib.suppress(Exception):
        sys.stdout.flush()
        sys.stderr.flush()
    os._exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line and return its exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; ``sys.argv[1:]`` if ``None``.

    Returns
    -------
    int
        0 on success, 1 when a paper claim is not reproduced, 2 on bad input.

    Examples
    --------
    >>> main(["--version"])  # doctest: +ELLIPSIS
    apfnav, version ...
    0
    """
    if argv is None:
        exit_on_signals()
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        # Not standalone, click returns (not raises) the code of an Exit raised in a command.
        code = cli.main(args=args, prog_name="apfnav", standalone_mode=False)
    except (KeyboardInterrupt, Interrupted) as e:
        name = signal_name(e.signum) if isinstance(e, Interrupted) else "SIGINT"
        click.echo(
            f"apfnav: interrupted ({name}); no output written by the interrupted step", err=True
        )
        if argv is None:  # the apfnav command: end now (its temporary files are already gone)
            _exit_now(exit_code(e))
        return exit_code(e)
    except BrokenPipeError:  # ``apfnav run ... | head``: the reader left
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except SystemExit:
        # click's own handling of a closed pipe: it quiets the streams, then exits 1
        if type(sys.stdout).__name__ == "_PacifyFlushWrapper":
            return 128 + signal.SIGPIPE
        raise
    except MemoryError:
        click.echo("apfnav: error: out of memory", err=True)
        return 2
    except MissingExtraError as e:  # an optional dependency not installed: which extra brings it
        click.echo(f"apfnav: error: {e}", err=True)
        return 2
    except OSError as e:
        where = f"{e.filename}: " if e.filename else ""
        click.echo(f"apfnav: error: {where}{e.strerror or e}", err=True)
        return 2
    except click.exceptions.Exit as e:
        return int(e.exit_code)
    except click.UsageError as e:
        if type(e).__name__ == "NoArgsIsHelpError":  # bare ``apfnav``: click's help, as is
            click.echo(e.format_message())
        else:
            click.echo(_usage_line(e), err=True)
        return 2
    except click.ClickException as e:
        e.show()
        return e.exit_code
    except click.exceptions.Abort:  # click's own handling of Ctrl-C at a prompt
        click.echo("apfnav: interrupted (SIGINT)", err=True)
        return 128 + signal.SIGINT
    except Exception as e:  # a bug: still one line, never a traceback
        click.echo(f"apfnav: {internal_error(e)}", err=True)
        return 70
    return code if isinstance(code, int) else 0
