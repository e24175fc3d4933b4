"""The output folder of a benchmark: one invocation's files, never mixed with another's.

A folder written by :func:`apfnav.bench.run` holds the files of that one call and nothing
else: ``SUITE.jsonl`` per suite, ``summary.json``/``.csv``/``.md``, the figures
``SUITE-success.*`` and ``SUITE-worst.*`` (and the command's ``report.html``). So the output
folder must be new or empty; an earlier benchmark's folder is replaced *whole* only when
asked (``replace=True``, ``apfnav bench --force``), and any other folder is never touched.
The files are written into a temporary folder beside it, which is moved into place once
complete, with the caught signals held back for that moment: a failed or interrupted run
leaves the folder as it was (and no parent folder made for it).
"""

from __future__ import annotations

import contextlib
import fnmatch
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from apfnav.io.signals import deferred

__all__ = ["OUTPUT_PATTERNS", "OutputFolderError", "check_folder", "is_bench_folder", "staged"]

#: The names of the files a benchmark folder holds.
OUTPUT_PATTERNS = (
    "*.jsonl",
    "summary.json",
    "summary.csv",
    "summary.md",
    "*-success.png",
    "*-success.svg",
    "*-success.pdf",
    "*-worst.png",
    "*-worst.svg",
    "*-worst.pdf",
    "report.html",
)


class OutputFolderError(ValueError):
    """An output folder that a benchmark may not write (its message names the folder)."""


def is_bench_folder(folder: str | Path) -> bool:
    """Whether ``folder`` is an earlier benchmark's output (and holds nothing else).

    Parameters
    ----------
    folder : str or Path
        The folder.

    Returns
    -------
    bool
        True when it holds ``summary.json`` and only files named as a benchmark's outputs.
    """
    path = Path(folder)
    try:
        entries = list(path.iterdir())
    except OSError:
        return False
    names = [p.name for p in entries]
    ours = [any(fnmatch.fnmatch(p.name, g) for g in OUTPUT_PATTERNS) for p in entries]
    files = [p.is_file() and not p.is_symlink() for p in entries]
    return "summary.json" in names and all(ours) and all(files)


def check_folder(folder: str | Path, *, replace: bool = False) -> None:
    """Refuse an output folder that would mix two runs, before anything runs.

    Parameters
    ----------
    folder : str or Path
        The output folder.
    replace : bool, default False
        Allow an earlier benchmark's folder (it is then replaced whole).

    Raises
    ------
    OutputFolderError
        If the folder holds files and is not an earlier benchmark's folder, or is one and
        ``replace`` is false.
    """
    path = Path(folder)
    try:
        empty = not any(path.iterdir())
    except FileNotFoundError:
        return
    except NotADirectoryError:
        raise OutputFolderError(f"{path}: is a file, not a folder") from None
    except OSError:
        return  # the writes name the reason
    if empty:
        return
    if not is_bench_folder(path):
        raise OutputFolderError(
            f"{path}: the folder holds other files; give a new or empty folder"
            " (a benchmark's folder holds one run's files only)"
        )
    if not replace:
        raise OutputFolderError(
            f"{path}: holds an earlier benchmark's output; give --force to replace it whole,"
            " or another folder"
        )


@contextlib.contextmanager
def staged(folder: str | Path) -> Iterator[Path]:
    """Yield a new temporary folder beside ``folder``; on success it becomes ``folder``.

    What was at ``folder`` (nothing, an empty folder or an earlier benchmark's folder,
    :func:`check_folder`) is removed only after the new folder is complete; on any
    exception the temporary folder is removed and ``folder`` is left as it was.

    Parameters
    ----------
    folder : str or Path
        The final output folder.

    Yields
    ------
    Path
        The folder to write into.
    """
    final = Path(folder)
    made = [p for p in (final.parent, *final.parent.parents) if not p.exists()]
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent))
    try:
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o777 & ~mask)  # mkdtemp makes it owner-only
        yield tmp
        with deferred():  # the swap is not cut short by a signal (handled just after it)
            _swap(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        for parent in made:  # innermost first, only the ones made here, only when empty
            with contextlib.suppress(OSError):
                parent.rmdir()
        raise


def _swap(tmp: Path, final: Path) -> None:
    # the complete folder in place of what was at final (nothing, or an earlier run's)
    old = None
    if final.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".old", dir=final.parent))
        os.rename(final, old / final.name)
    try:
        os.rename(tmp, final)
    except BaseException:
        if old is not None:
            os.rename(old / final.name, final)
        raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
