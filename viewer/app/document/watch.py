"""Watching files for edits (hot reload of shaders and scene files). No GL here.

A change is a change of *content*: each poll compares a cheap stat signature
(nanosecond mtime, ctime, size, inode) and, when that moved, a SHA-1 of the
bytes. So a save that rewrites the same text is not a reload, an editor that
saves by rename is seen, and one save is reported once however many stat fields
it touched.

Timestamps have a granularity (a kernel tick on Linux, seconds on some file
systems): two saves inside one tick with the same size leave the signature
unchanged. As git does for "racily clean" files, a file whose mtime is close to
the moment we looked at it is hashed again on every poll until it is older
than :data:`RACY_WINDOW_NS`, so no save is missed. And a file caught in the middle of
a save (modified within :data:`SETTLE_NS`, or just emptied by a truncate) waits for the
next poll, so a save is not read half-written and then reloaded a second time.
"""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass

# Longer than any file system's timestamp granularity (FAT: 2 s).
RACY_WINDOW_NS = 2_500_000_000
# A file modified less than this ago may still be being written (an editor's truncate,
# then write): it is looked at again on the next poll instead of being read half-written.
SETTLE_NS = 2_000_000
# An empty file is usually a save caught between truncate and write (an editor starved of
# CPU can leave it empty for a good part of a second: docs/viewer.md); wait this long for
# content before reporting it. A file really emptied is reported then.
EMPTY_GRACE_NS = 1_000_000_000


def content_digest(data: bytes | str | None) -> str | None:
    """SHA-1 of the bytes (str is UTF-8 encoded); None stays None (a missing file)."""
    if data is None:
        return None
    if isinstance(data, str):
        data = data.encode("utf-8")
    return hashlib.sha1(data).hexdigest()


def _signature(path: str):
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_ctime_ns, st.st_size, st.st_ino, st.st_dev)


def _read(path: str) -> bytes | None:
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError:  # missing, a directory, no permission: "no content"
        return None


@dataclass
class _Seen:
    signature: tuple | None
    digest: str | None
    racy: bool


class FileWatcher:
    """Reports which of a set of files changed content since they were last seen.

    >>> w = FileWatcher()
    >>> w.watch("shaders/mesh.frag", content=text_the_program_was_compiled_from)
    >>> w.poll()        # -> ["shaders/mesh.frag"] after a save that changed it, else []
    """

    def __init__(self, paths=()):
        self._seen: dict[str, _Seen] = {}
        self.polls = 0
        for path in paths:
            self.watch(path)

    @property
    def paths(self) -> set[str]:
        return set(self._seen)

    def watch(self, path: str, content: bytes | str | None = None) -> None:
        """Start watching ``path`` (no-op if watched already).

        ``content``: the text actually used (e.g. what a shader was compiled from). A save
        between that read and this call is then reported on the next poll, not lost.
        """
        path = os.path.abspath(path)
        if path in self._seen:
            return
        if content is None:
            signature = _signature(path)
            self._seen[path] = _Seen(signature, content_digest(_read(path)), self._is_racy(signature))
        else:  # unknown signature: the next poll hashes the file and compares
            self._seen[path] = _Seen(None, content_digest(content), True)

    def unwatch(self, path: str) -> None:
        self._seen.pop(os.path.abspath(path), None)

    def set_paths(self, paths) -> None:
        """Watch exactly ``paths``: new ones are added (as seen now), others dropped."""
        wanted = {os.path.abspath(p) for p in paths}
        for path in list(self._seen):
            if path not in wanted:
                del self._seen[path]
        for path in wanted:
            self.watch(path)

    @staticmethod
    def _is_racy(signature) -> bool:
        return signature is not None and abs(time.time_ns() - signature[0]) < RACY_WINDOW_NS

    def poll(self) -> list[str]:
        """The watched paths whose content changed since the last poll (each change once).

        A file that disappears counts as changed (its content is now "none"), and again
        when it comes back.
        """
        self.polls += 1
        changed = []
        now = time.time_ns()
        for path, seen in self._seen.items():
            signature = _signature(path)
            if signature == seen.signature and not seen.racy:
                continue
            if signature is not None and signature != seen.signature:
                age = now - signature[0]
                if 0 <= age < SETTLE_NS or (signature[2] == 0 and 0 <= age < EMPTY_GRACE_NS):
                    continue  # being written: look again next poll
            digest = content_digest(_read(path))
            seen.signature = signature
            seen.racy = self._is_racy(signature)
            if digest != seen.digest:
                seen.digest = digest
                changed.append(path)
        return changed
