"""Output paths checked before any work is done, so that a run never fails half-way.

:func:`check_outputs` refuses, with one line naming the path and the reason, every output
that could not be written, that names a folder, that is given twice, or that is (or leads to,
through symbolic links, hard links or ``..``) one of the inputs. A command calls it with all
its outputs and inputs before it runs anything.
"""

from __future__ import annotations

import errno
import os
import stat
from collections.abc import Iterable, Sequence
from pathlib import Path

from apfnav.io.atomic import name_max, target_of

__all__ = ["OutputPathError", "check_outputs", "same_file"]


class OutputPathError(ValueError):
    """An output path that must not be written; the message is ``PATH: reason``."""


def _identity(path: str | Path) -> tuple[int, int] | str:
    # an existing file by device and inode (hard links, symbolic links, ``..`` alike),
    # a missing one by its absolute, link-free path
    # (a missing ``x`` in ``x/../a`` is created on writing: the file written is ``a``)
    for candidate in (path, os.path.realpath(path)):
        try:
            info = os.stat(candidate)
        except OSError:
            continue
        return (info.st_dev, info.st_ino)
    return os.path.realpath(path)


def same_file(a: str | Path, b: str | Path) -> bool:
    """Whether two paths name the same file (or, for missing files, the same place).

    Parameters
    ----------
    a, b : str or Path
        The paths.

    Returns
    -------
    bool
        ``True`` if writing one would change the other.
    """
    return _identity(a) == _identity(b)


def _check_one(path: str) -> None:
    def fail(reason: str) -> None:
        raise OutputPathError(f"{path}: {reason}")

    if path == "" or not path.strip():
        raise OutputPathError(f"{path!r}: an empty output path")
    if path.endswith(("/", os.sep, "/.", "/..")) or Path(path).name in ("", ".", ".."):
        fail("names a folder, not a file")
    try:
        target = target_of(path)
        info: os.stat_result | None = os.stat(target)
    except (FileNotFoundError, NotADirectoryError):
        target, info = Path(path), None
    except OSError as err:
        if err.errno == errno.ENAMETOOLONG:
            fail("cannot write the file: a name in the path is too long for the file system")
        fail(f"cannot write the file: {err.strerror or err}")
        return
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            fail("cannot write the file: it is a folder")
        if stat.S_ISCHR(info.st_mode) or stat.S_ISFIFO(info.st_mode):
            return  # written through (see apfnav.io.atomic)
        if not stat.S_ISREG(info.st_mode):
            fail("cannot write the file: not a regular file, character device or FIFO")
        if not os.access(target, os.W_OK):  # as a shell's ``>`` would refuse it
            fail("cannot write the file: it is not writable (permission denied)")
    folder = target.parent
    while True:
        try:
            folder_info = os.stat(folder)
            break
        except (FileNotFoundError, NotADirectoryError):
            if folder == folder.parent:
                fail("cannot write the file: no existing folder above it")
            folder = folder.parent  # missing folders are created on writing
        except OSError as err:
            fail(f"cannot write the file: {folder}: {err.strerror or err}")
            return
    if not stat.S_ISDIR(folder_info.st_mode):
        fail(f"cannot write the file: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        fail(f"cannot write the file: the folder {folder} is not writable")
    longest = name_max(folder)
    for part in target.parts:
        if len(part.encode()) > longest:
            fail(
                "cannot write the file: a name in the path is too long for the file system"
                f" ({len(part.encode())} bytes, at most {longest})"
            )


def check_outputs(outputs: Iterable[str | Path], inputs: Sequence[str | Path] = ()) -> None:
    """Refuse outputs that cannot or must not be written, before anything is run.

    Parameters
    ----------
    outputs : iterable of str or Path
        Every file the command will write.
    inputs : sequence of str or Path, optional
        Every file it reads (paths that do not exist, such as built-in names, are ignored).

    Raises
    ------
    OutputPathError
        The first output that is empty, names a folder (``dir/``, an existing folder), lies
        below a file, is in a folder that cannot be written, has a name too long for its
        file system, is given twice, or is the same file as an input (by device and inode,
        so symbolic links, hard links and ``..`` are seen through), or an existing file this
        process may not write (a shell's ``>`` would refuse it too).

    Examples
    --------
    >>> check_outputs(["a.json", "./a.json"])
    Traceback (most recent call last):
    ...
    apfnav.io.paths.OutputPathError: ./a.json: the same file as the output a.json
    """
    seen: dict[tuple[int, int] | str, str] = {}
    read = {_identity(p): str(p) for p in inputs if os.path.lexists(p)}
    for out in outputs:
        path = str(out)
        _check_one(path)
        key = _identity(target_of(path))
        if key in read:
            also = "" if read[key] == path else f" ({read[key]})"
            raise OutputPathError(f"{path}: is also an input{also}; refusing to overwrite it")
        if key in seen:
            raise OutputPathError(f"{path}: the same file as the output {seen[key]}")
        seen[key] = path
