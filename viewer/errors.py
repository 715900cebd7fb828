"""The project's error types.

Every error a user can cause carries a one-line message that names the file
and the field (or option) at fault; the command line prints it and exits 2.
"""

from __future__ import annotations


class ViewerError(Exception):
    """Base class of the errors a user can cause (bad input, missing set-up)."""

    exit_code = 2


def one_line(text) -> str:
    """``text`` with control characters escaped, so a message stays one line."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


class SceneError(ViewerError):
    """An unreadable or invalid scene file, or a mesh it names.

    ``str(err)`` is ``"FILE: FIELD: message"``, one line.
    """

    def __init__(self, file: str | None, field: str | None, message: str):
        self.file = file
        self.field = field
        self.message = " ".join(str(message).split())  # always one line
        parts = [one_line(p) for p in (file, field) if p]
        super().__init__(": ".join(parts + [self.message]))


class MeshError(SceneError):
    """A mesh file that cannot be read, or holds no usable triangles."""


class ContextError(ViewerError):
    """No usable OpenGL context (no EGL, no display, GL below 3.3)."""


class ShaderError(ViewerError):
    """A shader that failed to compile or link.

    ``errors`` holds ``(file, line, message)`` triples already mapped back to
    the file the user edited (through includes and injected defines).
    """

    def __init__(self, stage: str, errors: list[tuple[str, int, str]], raw_log: str):
        self.stage = stage
        self.errors = errors
        self.raw_log = raw_log
        lines = [f"{f}:{ln}: {msg}" for f, ln, msg in errors] or [raw_log.strip()]
        super().__init__("\n".join(lines))


class OutputError(ViewerError):
    """An output file that cannot be written."""
