"""Opening input files safely: scene and sweep files, mesh files, saved results.

Only regular files are opened. A FIFO would block the reader until some other
process writes into it (forever, usually), a character device such as
``/dev/zero`` or ``/dev/urandom`` never ends, a terminal waits for typing: each
is refused by :func:`not_regular` (``os.stat`` + ``stat.S_ISREG``) before it is
opened, and :func:`read_bytes` opens without blocking and checks the opened
file again, so a path swapped for a FIFO in between does not hang either.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

__all__ = ["NotRegularFileError", "not_regular", "check_regular", "read_bytes", "read_text"]


class NotRegularFileError(OSError):
    """``path`` is not a regular file, or is larger than the reader accepts;
    ``str(e)`` is ``<path>: <reason>``, the parts are ``filename`` and ``reason``."""

    def __init__(self, path: str | Path, reason: str) -> None:
        super().__init__(errno.EINVAL, reason, str(path))
        self.reason = reason

    def __str__(self) -> str:
        return f"{self.filename}: {self.reason}"

    def __reduce__(self):
        return (type(self), (self.filename, self.reason))


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def not_regular(path: str | Path) -> str | None:
    """Why ``path`` cannot be read as a file (``'not a regular file: it is a FIFO
    (named pipe)'``), or None for a regular file. Follows symbolic links; a
    missing file raises :class:`FileNotFoundError`."""
    mode = os.stat(path).st_mode
    if stat.S_ISREG(mode):
        return None
    return f"not a regular file: it is {_kind(mode)}"


def check_regular(path: str | Path) -> None:
    """Raises :class:`NotRegularFileError` unless ``path`` is a regular file
    (:class:`FileNotFoundError` if it does not exist)."""
    why = not_regular(path)
    if why is not None:
        raise NotRegularFileError(path, why)


def read_bytes(path: str | Path, max_bytes: int | None = None) -> bytes:
    """The content of the regular file ``path`` (see the module docstring);
    ``max_bytes``: a larger file raises :class:`NotRegularFileError` before it is read."""
    check_regular(path)
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(f.fileno())
        if not stat.S_ISREG(st.st_mode):  # replaced between the stat and the open
            raise NotRegularFileError(path, f"not a regular file: it is {_kind(st.st_mode)}")
        if max_bytes is not None and st.st_size > max_bytes:
            raise NotRegularFileError(path, f"too large: {st.st_size} bytes, above the limit "
                                            f"of {max_bytes} bytes")
        return f.read()


def read_text(path: str | Path, max_bytes: int | None = None) -> str:
    """:func:`read_bytes` decoded as UTF-8 (:class:`UnicodeDecodeError` otherwise)."""
    return read_bytes(path, max_bytes).decode("utf-8")
