"""Input files: only regular files are read, and only up to a size that fits in memory.

A FIFO, a device such as ``/dev/zero`` or a socket given as data would make a reader block
forever or fill the memory; they are refused before anything is read, as are directories
and missing paths, each with a one-line :class:`~intervalsysid.errors.InputError`.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import InputError

__all__ = ["check_input_file"]

_KINDS = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def check_input_file(path: str | os.PathLike[str], what: str, max_bytes: int | None = None) -> Path:
    """``path`` as a :class:`~pathlib.Path` if it is a readable regular file, else refuse.

    Parameters
    ----------
    path : path-like
    what : str
        What the file is, for messages ("data file", "family file", ...).
    max_bytes : int, optional
        Largest size accepted.

    Examples
    --------
    >>> check_input_file("/dev/zero", "data file")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: '/dev/zero' is a character device, not a data file: ...
    """
    p = Path(path)
    if "\x00" in os.fspath(p):
        raise InputError(f"the {what} path {os.fspath(p)!r} holds a NUL character: fix the path")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise InputError(f"{what} '{p}' does not exist: check the path") from None
    except OSError as exc:
        raise InputError(f"cannot read {what} '{p}' ({exc.strerror}): check the path") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"'{p}' is a directory, not a {what}: give the file's path")
    for test, kind in _KINDS:
        if test(st.st_mode):
            raise InputError(
                f"'{p}' is {kind}, not a {what}: give a regular file (save the stream to a "
                "file first)"
            )
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"'{p}' is not a regular file: give a {what}")
    if max_bytes is not None and st.st_size > max_bytes:
        raise InputError(
            f"{what} '{p}' is {st.st_size / 1e6:.0f} MB, above the limit of "
            f"{max_bytes / 1e6:.0f} MB: give a smaller file"
        )
    if not os.access(p, os.R_OK):
        raise InputError(f"cannot read {what} '{p}': permission denied")
    return p
