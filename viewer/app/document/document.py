"""The document: the scene the viewer shows and the file it is, shared by the App's parts
(loading replaces it, editing and recovery change it, everything draws or reads it).
"""

from __future__ import annotations

import os

from ...scene import Scene
from .watch import FileWatcher


class Document:
    """``scene`` (replaced whole by a load, an undo, a recovery; edited in place by the
    controls), its file ``path`` (None: a mesh, or a scene built in code) and the watcher that
    sees it edited outside; ``placeholder``: the file whose scene this stands in for while it
    loads (:meth:`~viewer.app.document.loading.Loader.show_while_loading`)."""

    def __init__(self, scene: Scene, path: str | None = None):
        self.scene = scene
        self.path = os.path.abspath(path) if path else None
        self.placeholder: str | None = None
        self.watcher = FileWatcher([self.path] if self.path else [])

    def set_path(self, path: str | None) -> None:
        """The document is now the file ``path`` (a save as, a load): the watcher follows."""
        self.path = os.path.abspath(path) if path else None
        self.watcher.set_paths([self.path] if self.path else [])

    def watch_own_write(self, path: str, text: str) -> None:
        """``text`` was just written or read at ``path``: the watcher must not take it for an edit."""
        self.watcher.unwatch(path)
        self.watcher.watch(path, content=text)
