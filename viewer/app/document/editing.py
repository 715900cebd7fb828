"""Editing a scene as a document: save, save as, undo and redo, revert to the file, the
unsaved-changes mark and the question before quitting.

:class:`Editor` is a part of :class:`~viewer.app.app.App`. Edits are recorded into
:class:`~viewer.app.document.history.History` once each interaction has finished
(:meth:`Editor.commit_edits`, called after every frame), so a drag of a slider or of a light
is one step. Saving writes the current view as the scene's
[camera] through :func:`viewer.io.scene_save.write_scene` (atomic; a failure is one line in
the status bar and the old file stays as it was).
"""

from __future__ import annotations

import os
from dataclasses import replace

from ...errors import SceneError, ViewerError
from ...io.scene_load import load_scene
from ...scene import Scene
from .loading import load_kind


def suggested_save_path(scene, scene_path: str | None) -> str:
    """Where Save puts a scene: its own file; a scene from a mesh beside the mesh, as
    MESH.toml (MESH-2.toml ... if that exists)."""
    from ...io.mesh_export import in_memory, memory_name

    if scene_path:
        return scene_path
    meshes = [
        o.mesh_file or os.path.abspath(o.mesh)
        for o in scene.objects
        if not o.mesh.startswith("builtin:") and not in_memory(o)
    ]
    memory = [memory_name(o) for o in scene.objects if in_memory(o)]  # show(trimesh): ./trimesh.toml
    stem = os.path.splitext(meshes[0])[0] if meshes else os.path.abspath(memory[0] if memory else "scene")
    candidate, n = stem + ".toml", 2
    while os.path.exists(candidate):
        candidate, n = f"{stem}-{n}.toml", n + 1
    return candidate


KNOWN_TEXTS = 16  # texts of this session's loads and saves kept to write back verbatim


class KnownTexts:
    """(file, scene with its camera, text) of each text read or written this session: a scene
    undone back to one of them is saved as that very text (an edit and its undo leave no trace
    in the file, not even a key written out at its default value). Shared by the editor (save)
    and the recovery (the text a recovery file holds)."""

    def __init__(self):
        self._texts: list[tuple[str, Scene, str]] = []

    def remember(self, path: str | None, scene) -> None:
        if path and scene.source_text:
            self._texts = [*self._texts[-(KNOWN_TEXTS - 1) :], (path, scene.copy(), scene.source_text)]

    def base_text(self, scene, path: str) -> str | None:
        for known_path, known, text in reversed(self._texts):
            if known_path == path and known == scene:
                return text
        return scene.source_text


class Editor:
    """A part of :class:`~viewer.app.app.App` (``app.editor``): the undo history, the panel's
    "save as" field, whether the unsaved-changes question is showing, and the texts known.
    Given the document, its history and known texts (shared with the recovery), the recovery
    (a save or a new document tells it), the orbit camera (saved as the [camera]), the view
    options (the panel opens for a question), ``message(text, level)``, the loader (a revert
    behind a placeholder), the panel's opening (save as without a path focuses its field) and
    three of the App's: ``set_scene`` (a revert), ``show_edits(scene)`` (an undo shows a
    snapshot) and ``interacting()`` (a widget held, a light dragged: not yet a step)."""

    def __init__(self, document, history, texts, recovery, orbit, options, message, loader, panels, app_hooks):
        self.document, self.history, self.texts, self._recovery = document, history, texts, recovery
        self.orbit, self.options, self._message, self._loader, self._panels = orbit, options, message, loader, panels
        self._set_scene, self._show_edits, self._interacting = app_hooks
        self.save_as_path = document.path or ""  # the panel's "save as" field
        self.quit_pending = False  # the unsaved-changes question is showing
        texts.remember(document.path, document.scene)

    # -- state ---------------------------------------------------------------------------

    @property
    def unsaved(self) -> bool:
        return self.history.dirty

    def commit_edits(self) -> bool:
        """Record the scene as one undo step if an interaction finished and changed it."""
        if self._interacting():
            return False
        return self.history.record(self.document.scene)

    # -- undo / redo ---------------------------------------------------------------------

    def _step(self, take, what: str) -> bool:
        self.commit_edits()  # an edit not yet recorded is the step to undo
        snapshot = take()
        if snapshot is None:
            self._message(f"nothing to {what}")
            return False
        self._show_edits(snapshot)
        return True

    def undo(self) -> bool:
        return self._step(self.history.undo, "undo")

    def redo(self) -> bool:
        return self._step(self.history.redo, "redo")

    # -- saving --------------------------------------------------------------------------

    def save(self, path: str | None = None) -> bool:
        """Save the scene, with the current view as its [camera], to ``path`` (default: its
        own file; a scene from a mesh goes beside the mesh). One status line either way."""
        document = self.document
        if document.placeholder is not None:  # an empty stand-in: it must never overwrite the file
            self._message(f"not saved: {os.path.basename(document.placeholder)} has not loaded", "error")
            return False
        target = os.path.abspath(os.path.expanduser(path or suggested_save_path(document.scene, document.path)))
        from ...io.mesh_export import with_meshes_as_files, write_files
        from ...io.scene_save import write_scene

        self.commit_edits()
        # the user's camera (the orbit's), not the one framed for the window (App.view_camera)
        scene = replace(document.scene, camera=replace(self.orbit.camera))
        scene.source_text = self.texts.base_text(scene, target)
        created = []
        try:
            scene, meshes = with_meshes_as_files(scene, target)  # a mesh only in memory: a PLY beside
            created = write_files(meshes)
            text = write_scene(scene, target)
        except (ViewerError, OSError) as exc:
            for file in created:  # a failed save leaves nothing new behind
                os.unlink(file)
            self._message(f"not saved: {exc}", "error")
            return False
        if meshes:  # the objects now name their PLYs (same meshes, same materials drawn)
            document.scene = replace(document.scene, objects=list(scene.objects))  # (the controls follow a new scene)
            self.history.reset(document.scene)  # the steps before named meshes that no file holds
        document.scene.camera = scene.camera
        document.scene.path, document.scene.source_text = target, text
        self.orbit.home = replace(scene.camera)
        if target != document.path:
            document.set_path(target)
        document.watch_own_write(target, text)  # the watcher must not take our own write for an edit to reload
        self.history.mark_saved(document.scene)
        self.texts.remember(target, document.scene)
        self.save_as_path = target
        self._recovery.saved_document()  # the recovery file goes
        self._message(f"saved {target}")
        return True

    def save_as(self) -> bool:
        """Save to the path in the panel's "save as" field (Ctrl+Shift+S)."""
        path = self.save_as_path.strip()
        if not path:
            self._message("save as: type a path in the panel's Files section first", "error")
            panel = self._panels.panel
            if panel is not None:
                self.options.panel = True
                panel.focus_save_as()
            return False
        return self.save(path)

    def revert(self) -> bool:
        """Load the scene's file again (an undoable step); the file's camera too. Behind a
        placeholder (its file failed, say a mesh since fixed) in the background, as at first."""
        document = self.document
        if document.placeholder is not None:
            if self._loader.job is None:
                kind = "scene" if load_kind(document.placeholder) == "scene" else "mesh scene"
                self._loader.start(kind, document.placeholder)
            return True
        if not document.path:
            self._message("revert: this scene has no file yet", "error")
            return False
        try:
            scene = load_scene(document.path)
        except SceneError as exc:
            self._message(f"not reverted: {exc}", "error")
            return False
        self._set_scene(scene, document.path)
        self._message(f"reverted to {os.path.basename(document.path)}")
        return True

    def scene_replaced(self, same_file: bool) -> None:
        """A scene was loaded (:meth:`~viewer.app.app.App.set_scene`): from the same file it is
        one undo step and what the file holds; another file or a mesh starts a new history."""
        document = self.document
        if same_file:
            self.history.mark_saved(document.scene)
        else:
            self.history.reset(document.scene)
        self.texts.remember(document.path, document.scene)
        self.save_as_path = document.path or ""
        self._recovery.document_opened(same_file)

    # -- quitting ------------------------------------------------------------------------

    def request_quit(self) -> bool:
        """Ctrl+Q or the window's close button (App.request_quit): True to quit now (the recovery
        file goes: a clean quit, saved or not, leaves nothing to recover); with unsaved changes
        the question shows first (asked again, Ctrl+Q quits without saving)."""
        self.commit_edits()
        if not self.unsaved or self.quit_pending:
            self._recovery.end()
            return True
        self.quit_pending = True
        self.options.panel = True
        self._message("unsaved changes: Ctrl+S saves; Ctrl+Q again quits without saving")
        return False

    def cancel_quit(self) -> None:
        self.quit_pending = False
