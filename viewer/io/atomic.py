"""Writing a file atomically, with an ordinary file mode: the one way the project writes outputs.

A write goes to a temporary file beside the target and is renamed over it, so a reader (or a
crash) never sees half a file and a failed write leaves the old file intact. The file gets the
mode open() would give a new one (0o666 less the umask), not mkstemp's 0o600.
"""

from __future__ import annotations

import os
import tempfile
import threading

from ..errors import OutputError

_UMASK_LOCK = threading.Lock()


def ordinary_file_mode() -> int:
    """0o666 less the process umask: the mode open() gives a new file."""
    with _UMASK_LOCK:  # reading the umask means setting it; no other thread may see the 0
        umask = os.umask(0)
        os.umask(umask)
    return 0o666 & ~umask


def atomic_write(path, write, what: str = "a file", keep_mode: bool = False) -> None:
    """Call ``write(fh)`` on a binary file that replaces ``path`` only once it is complete,
    with the ordinary mode, or with ``keep_mode`` the mode of the file it replaces (a user's
    own file edited in place).

    Raises :class:`OutputError`, one line naming ``path`` (``what`` says what was to be
    written there), when the path is a directory, its folder is missing or the write fails."""
    path = os.fspath(path)
    directory = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise OutputError(f"{path}: is a directory, cannot write {what} there")
    if not os.path.isdir(directory):
        raise OutputError(f"{path}: cannot write: directory {directory} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.splitext(path)[1], dir=directory)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            os.fchmod(fh.fileno(), _replaced_mode(path) if keep_mode else ordinary_file_mode())
            write(fh)
        os.replace(tmp, path)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _replaced_mode(path: str) -> int:
    """The permission bits of the file at ``path``, or the ordinary mode where there is none."""
    try:
        return os.stat(path).st_mode & 0o7777
    except OSError:
        return ordinary_file_mode()


def atomic_write_text(path, text: str, what: str = "a file", keep_mode: bool = False) -> None:
    """``text`` as UTF-8 at ``path``, written atomically (:func:`atomic_write`)."""
    data = text.encode("utf-8")
    atomic_write(path, lambda fh: fh.write(data), what, keep_mode)
