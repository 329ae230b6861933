"""Files at the edge of every command: inputs opened only when they are regular files, outputs written whole
or not at all, and the exit status of an output that cannot be written.

Exit status of an output failure (the README's exit-code table):

- 2, the user's choice of place: the path cannot be created or written because of what it is (a folder
  that is read-only or missing, a name that is a directory, no permission); nothing was wrong with the
  run, and another ``--out`` fixes it;
- 1, a fault of the environment while writing: a full disk or quota (ENOSPC, EDQUOT), a file-size limit
  (EFBIG), an I/O error, a closed or failing standard output; the same command succeeds once the system
  is repaired. A broken pipe (``| head``) is exit 1 too, and quiet, as the Python documentation
  recommends ("Note on SIGPIPE"): the reader chose to stop reading.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import stat
from pathlib import Path
from typing import Any, BinaryIO

#: Exit status of an output the environment failed to take (1) and of a bad output path (2, bad input).
EXIT_ENVIRONMENT, EXIT_BAD_PATH = 1, 2

#: errno values that name a wrong place (the user's choice), not a failing system.
_PATH_ERRORS = {
    errno.EACCES,
    errno.EPERM,
    errno.EROFS,
    errno.ENOENT,
    errno.ENOTDIR,
    errno.EISDIR,
    errno.EEXIST,
    errno.ENAMETOOLONG,
    errno.ELOOP,
}

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


class NotRegularFileError(OSError):
    """An input path that is not a regular file (FIFO, socket, device, directory); ``strerror`` names what
    it is, so a handler's ``({exc.strerror})`` reads ``(not a regular file: a FIFO)``."""


def _kind(mode: int) -> str | None:
    """What a non-regular file is (``a FIFO``), None for a regular file."""
    if stat.S_ISREG(mode):
        return None
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def special_kind(path: str | Path) -> str | None:
    """What ``path`` is when it exists and is not a regular file (``a FIFO``, ``a directory``), else None."""
    try:
        return _kind(os.stat(path).st_mode)
    except OSError:
        return None


def open_input(path: str | Path) -> BinaryIO:
    """``path`` opened for binary reading, only if it is a regular file.

    The kind is checked by ``stat`` before the file is opened, and again on the open descriptor (opened
    non-blocking, so a FIFO put in its place meanwhile cannot make the open wait for a writer): reading a
    FIFO, socket or device would wait forever or never end. Raises OSError (NotRegularFileError naming the
    kind) with ``filename`` set.
    """
    kind = _kind(os.stat(path).st_mode)
    if kind is None:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        kind = _kind(os.fstat(fd).st_mode)
        if kind is None:
            os.set_blocking(fd, True)
            return os.fdopen(fd, "rb")
        os.close(fd)
    raise NotRegularFileError(errno.EINVAL, f"not a regular file: {kind}", str(path))


def read_input(path: str | Path, limit: int) -> bytes:
    """At most ``limit + 1`` bytes of the regular file ``path`` (a caller refuses more than ``limit``)."""
    with open_input(path) as stream:
        return stream.read(limit + 1)


def output_status(exc: OSError) -> int:
    """The exit status of an output that failed with ``exc`` (see the module docstring)."""
    return EXIT_BAD_PATH if exc.errno in _PATH_ERRORS else EXIT_ENVIRONMENT


def named(exc: OSError, path: str | Path) -> OSError:
    """``exc`` with ``filename`` set to ``path`` when the failing call did not name it (a write or flush)."""
    if exc.filename is None:
        return OSError(exc.errno, exc.strerror or str(exc), str(path))
    return exc


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` whole or not at all: into ``PATH.tmp``, flushed to disk, then renamed over
    ``path``. On a failure (a full disk, a read-only folder) the temporary file is removed and ``path`` is
    left as it was; the OSError names ``path``."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "wb") as stream:
            stream.write(data.encode() if isinstance(data, str) else data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):  # a folder that refused the file refuses its removal: nothing made
            tmp.unlink(missing_ok=True)
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None


def save_figure(figure: Any, path: str | Path, **options: Any) -> None:
    """``figure.savefig`` (a matplotlib Figure; ``options`` as its) into memory, then :func:`write_atomic`: a
    full disk leaves no cut image behind."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format=Path(path).suffix.lstrip(".") or "png", **options)
    write_atomic(path, buffer.getvalue())
