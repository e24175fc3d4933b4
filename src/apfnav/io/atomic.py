"""Atomic output: write to a temporary file in the same folder, then rename into place.

What happens at the output path, by what is there:

- nothing, or a regular file: the data go to a hidden temporary file beside it
  (``.NAME.XXXXXXXX.tmp``, the name shortened if it would be too long), which is renamed
  onto the path once complete. A reader sees the old file or the new one, never a part. An
  existing file keeps its permission bits (a 0600 file stays 0600) and, where the process
  may set them, its owner and group. A file with other hard links is replaced under this
  name only; its other names keep the old contents.
- a symbolic link: it is followed (as a shell's ``>`` does) and the file it points to is
  written atomically as above; the link itself stays a link.
- a character device or a FIFO (``/dev/null``, a named pipe): written through, in place
  (such a file cannot be renamed over without destroying it), so atomicity does not apply.
- a folder, a socket or a block device: refused (``IsADirectoryError`` or ``OSError``).

On any exception (``KeyboardInterrupt`` and ``SystemExit`` too, which the command line raises
for SIGINT, SIGTERM and SIGHUP) the temporary file is removed and the old file is untouched.
"""

from __future__ import annotations

import contextlib
import errno
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = [
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "flush_to_disk",
    "name_max",
    "target_of",
]

#: Characters the temporary name adds to the output's name (``.`` + ``.XXXXXXXX.tmp``).
_TMP_EXTRA = 14


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def name_max(folder: str | Path) -> int:
    """Longest file name, in bytes, the file system of ``folder`` accepts (255 if unknown).

    Parameters
    ----------
    folder : str or Path
        An existing folder.

    Returns
    -------
    int
        ``NAME_MAX`` of that file system.
    """
    try:
        return int(os.pathconf(folder, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def target_of(path: str | Path) -> Path:
    """The file that writing ``path`` changes: ``path``, or where its symbolic links lead.

    Parameters
    ----------
    path : str or Path
        An output path.

    Returns
    -------
    Path
        ``path`` itself unless it is a symbolic link; else the link's final target (which
        may not exist yet).
    """
    p = Path(path)
    try:
        link = p.is_symlink()
    except OSError:  # a name too long, a folder that cannot be searched: not a link we see
        return p
    return Path(os.path.realpath(p)) if link else p


def _write_through(info: os.stat_result | None) -> bool:
    return info is not None and (stat.S_ISCHR(info.st_mode) or stat.S_ISFIFO(info.st_mode))


@contextlib.contextmanager
def atomic_path(path: str | Path, *, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a path to write; on success its contents end up at ``path`` (module docstring).

    On any exception the temporary file is removed and ``path`` (if it existed) is untouched.

    Parameters
    ----------
    path : str or Path
        Final location.
    suffix : str, optional
        Suffix of the temporary file, for writers that choose the format by it (a GIF or MP4
        writer wants ``.gif`` or ``.mp4``). Default ``.tmp``.

    Yields
    ------
    Path
        Where to write: a temporary file beside the target, or the target itself for a
        character device or FIFO.

    Raises
    ------
    IsADirectoryError
        If ``path`` is a folder.
    OSError
        If ``path`` is a socket or block device, or its folder cannot be written.
    """
    final = target_of(path)
    try:
        info: os.stat_result | None = os.stat(final)
    except FileNotFoundError:
        info = None
    if _write_through(info):
        yield final
        return
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise IsADirectoryError(errno.EISDIR, "is a folder", str(path))
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise OSError(errno.EINVAL, "not a regular file, character device or FIFO", str(path))
    final.parent.mkdir(parents=True, exist_ok=True)
    keep = max(1, name_max(final.parent) - _TMP_EXTRA - len(suffix.encode()) + len(".tmp"))
    prefix = "." + final.name.encode()[:keep].decode("utf-8", "ignore") + "."
    fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=final.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        if info is None:
            # mkstemp creates the file owner-only (0600); give it the mode open() would.
            os.chmod(tmp, 0o666 & ~_umask())
        else:
            os.chmod(tmp, stat.S_IMODE(info.st_mode))
            with contextlib.suppress(OSError):  # only root (or the owner, for the group) may
                os.chown(tmp, info.st_uid, info.st_gid)
        yield tmp_path
        os.replace(tmp_path, final)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def flush_to_disk(fh: IO[Any]) -> None:
    """Flush an open file and, if it is a regular file, sync it to the disk.

    Parameters
    ----------
    fh : file object
        Open for writing (a device or FIFO is flushed only: it cannot be synced).
    """
    fh.flush()
    if stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
        os.fsync(fh.fileno())


def _write(path: str | Path, data: bytes) -> Path:
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        flush_to_disk(fh)
    return Path(path)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
        Output file.
    text : str
        Contents.

    Returns
    -------
    Path
        The file written.
    """
    return _write(path, text.encode("utf-8"))


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
        Output file.
    data : bytes
        Contents.

    Returns
    -------
    Path
        The file written.
    """
    return _write(path, data)
