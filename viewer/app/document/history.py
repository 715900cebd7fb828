"""Undo and redo of scene edits, and whether the scene has unsaved changes. GL-free.

The history holds snapshots of the :class:`~viewer.scene.Scene` (plain dataclasses; the
mesh arrays are shared, not copied). The App records once each interaction has finished
(a key, a panel widget once released, a light dragged in the view once the button is up),
so one drag is one step however many frames it took. The camera is the view, not an edit:
comparisons leave it out, and an undo keeps the view where it is.
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

from ...scene import Scene

HISTORY_LIMIT = 200  # steps kept for undo (the oldest are forgotten first)


def same_edits(a: Scene | None, b: Scene | None) -> bool:
    """Whether ``a`` and ``b`` differ in nothing but the camera."""
    if a is None or b is None:
        return a is b
    return a == replace(b, camera=a.camera)


class History:
    """Snapshots before (undo) and after (redo) the current state, at most ``limit`` each."""

    def __init__(self, scene: Scene, limit: int = HISTORY_LIMIT):
        self.limit = int(limit)
        self.reset(scene)

    def reset(self, scene: Scene) -> None:
        """A new document (another file, a dropped mesh): no steps, and saved as it is."""
        self._undo: deque[Scene] = deque(maxlen=self.limit)
        self._redo: deque[Scene] = deque(maxlen=self.limit)
        self.current = scene.copy()
        self.saved: Scene | None = self.current

    def record(self, scene: Scene) -> bool:
        """Make ``scene`` the current state; True (one undo step) if it differs from the last."""
        if same_edits(scene, self.current):
            return False
        self._undo.append(self.current)
        self._redo.clear()
        self.current = scene.copy()
        return True

    def _move(self, source: deque, target: deque) -> Scene | None:
        if not source:
            return None
        target.append(self.current)
        self.current = source.pop()
        return self.current.copy()

    def undo(self) -> Scene | None:
        """The state before the last step (a copy to edit), or None if there is none."""
        return self._move(self._undo, self._redo)

    def redo(self) -> Scene | None:
        """The state an undo went back from (a copy), or None if there is none."""
        return self._move(self._redo, self._undo)

    def mark_saved(self, scene: Scene | None = None) -> None:
        """The file now holds ``scene`` (recorded first), or the current state."""
        if scene is not None:
            self.record(scene)
        self.saved = self.current

    @property
    def dirty(self) -> bool:
        """Unsaved changes: the current state is not what the file holds (undoing back to
        the saved state makes the scene clean again)."""
        return not same_edits(self.current, self.saved)

    @property
    def undo_steps(self) -> int:
        return len(self._undo)

    @property
    def redo_steps(self) -> int:
        return len(self._redo)
