"""Editing a scene as a document: save, save as, undo and redo, revert to the file, the
unsaved-changes mark and the question before quitting, and lights dragged in the view.

:class:`SceneEditing` is mixed into :class:`~viewer.app.app.App`, whose state it reads.
Edits are recorded into :class:`~viewer.app.document.history.History` once each interaction has
finished (:meth:`SceneEditing.commit_edits`, called after every frame), so a drag of a
slider or of a light is one step. Saving writes the current view as the scene's
[camera] through :func:`viewer.io.scene_save.write_scene` (atomic; a failure is one line in
the status bar and the old file stays as it was).
"""

from __future__ import annotations

import os
from dataclasses import replace

from ...errors import SceneError, ViewerError
from ...io.scene_load import load_scene
from ...scene import Scene
from ..camera import scene_bounds
from ..input.light_drag import LightDrag, light_at
from .history import History
from .loading import LoadJob, load_kind
from .recovering import SceneRecovering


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


class SceneEditing(SceneRecovering):
    def _init_editing(self) -> None:
        self.history = History(self.scene)
        self.save_as_path = self.scene_path or ""  # the panel's "save as" field
        self.quit_pending = False  # the unsaved-changes question is showing
        self.light_drag: LightDrag | None = None
        # (file, scene with its camera, text) of each text read or written this session: a
        # scene undone back to one of them is saved as that very text (an edit and its undo
        # leave no trace in the file, not even a key written out at its default value)
        self._known_texts: list[tuple[str, Scene, str]] = []
        self._remember_text(self.scene_path, self.scene)
        self._init_recovery()
        self._document_opened(same_file=False)  # its recovery file, if a crash left one, at the first poll

    def _remember_text(self, path: str | None, scene) -> None:
        if path and scene.source_text:
            self._known_texts = [*self._known_texts[-(KNOWN_TEXTS - 1) :], (path, scene.copy(), scene.source_text)]

    def _base_text(self, scene, path: str) -> str | None:
        for known_path, known, text in reversed(self._known_texts):
            if known_path == path and known == scene:
                return text
        return scene.source_text

    # -- state ---------------------------------------------------------------------------

    @property
    def unsaved(self) -> bool:
        return self.history.dirty

    def _editing(self) -> bool:
        """An interaction is under way (a panel widget held, a light being dragged)."""
        return self.light_drag is not None or (self.panel is not None and self.panel.item_active)

    def commit_edits(self) -> bool:
        """Record the scene as one undo step if an interaction finished and changed it."""
        if self._editing():
            return False
        return self.history.record(self.scene)

    def title_mark(self) -> str:
        """What the title bar adds to the scene's name: `` *`` while there are unsaved changes."""
        return " *" if self.unsaved else ""

    # -- undo / redo ---------------------------------------------------------------------

    def _adopt_edit_state(self, snapshot) -> None:
        """Show ``snapshot``'s edits; the view, the file and its text stay the live scene's."""
        live = self.scene
        self.scene = replace(snapshot, camera=live.camera, path=live.path, source_text=live.source_text)
        self.light_drag = None
        self.clear_pick()
        self._refresh_controls()
        self._dirty = True

    def _step(self, take, what: str) -> bool:
        self.commit_edits()  # an edit not yet recorded is the step to undo
        snapshot = take()
        if snapshot is None:
            self.message(f"nothing to {what}")
            return False
        self._adopt_edit_state(snapshot)
        return True

    def undo(self) -> bool:
        return self._step(self.history.undo, "undo")

    def redo(self) -> bool:
        return self._step(self.history.redo, "redo")

    # -- saving --------------------------------------------------------------------------

    def save(self, path: str | None = None) -> bool:
        """Save the scene, with the current view as its [camera], to ``path`` (default: its
        own file; a scene from a mesh goes beside the mesh). One status line either way."""
        if self.placeholder is not None:  # an empty stand-in: it must never overwrite the file
            self.message(f"not saved: {os.path.basename(self.placeholder)} has not loaded", "error")
            return False
        target = os.path.abspath(os.path.expanduser(path or suggested_save_path(self.scene, self.scene_path)))
        from ...io.mesh_export import with_meshes_as_files, write_files
        from ...io.scene_save import write_scene

        self.commit_edits()
        # the user's camera (the orbit's), not the one framed for the window (App.view_camera)
        scene = replace(self.scene, camera=replace(self.orbit.camera))
        scene.source_text = self._base_text(scene, target)
        created = []
        try:
            scene, meshes = with_meshes_as_files(scene, target)  # a mesh only in memory: a PLY beside
            created = write_files(meshes)
            text = write_scene(scene, target)
        except (ViewerError, OSError) as exc:
            for file in created:  # a failed save leaves nothing new behind
                os.unlink(file)
            self.message(f"not saved: {exc}", "error")
            return False
        if meshes:  # the objects now name their PLYs (same meshes, same materials drawn)
            self.scene = replace(self.scene, objects=list(scene.objects))  # (the controls follow a new scene)
            self.history.reset(self.scene)  # the steps before named meshes that no file holds
        self.scene.camera = scene.camera
        self.scene.path, self.scene.source_text = target, text
        self.orbit.home = replace(scene.camera)
        if target != self.scene_path:
            self.scene_path = target
            self.scene_watcher.set_paths([target])
        # the watcher must not take our own write for an edit to reload
        self.scene_watcher.unwatch(target)
        self.scene_watcher.watch(target, content=text)
        self.history.mark_saved(self.scene)
        self._remember_text(target, self.scene)
        self.save_as_path = target
        self._saved_document()  # the recovery file goes
        self._update_title()
        self.message(f"saved {target}")
        return True

    def save_as(self) -> bool:
        """Save to the path in the panel's "save as" field (Ctrl+Shift+S)."""
        path = self.save_as_path.strip()
        if not path:
            self.message("save as: type a path in the panel's Files section first", "error")
            if self.panel is not None:
                self.options.panel = True
                self.panel.focus_save_as()
            return False
        return self.save(path)

    def revert(self) -> bool:
        """Load the scene's file again (an undoable step); the file's camera too. Behind a
        placeholder (its file failed, say a mesh since fixed) in the background, as at first."""
        if self.placeholder is not None:
            if self.load_job is None:
                kind = "scene" if load_kind(self.placeholder) == "scene" else "mesh scene"
                self.load_job = LoadJob(kind, self.placeholder, self.events, keep_camera_if_same=self.scene.camera)
            return True
        if not self.scene_path:
            self.message("revert: this scene has no file yet", "error")
            return False
        try:
            scene = load_scene(self.scene_path)
        except SceneError as exc:
            self.message(f"not reverted: {exc}", "error")
            return False
        self._set_scene(scene, self.scene_path)
        self.message(f"reverted to {os.path.basename(self.scene_path)}")
        return True

    def _scene_replaced(self, same_file: bool) -> None:
        """A scene was loaded (:meth:`_set_scene`): from the same file it is one undo step
        and what the file holds; another file or a mesh starts a new history."""
        if same_file:
            self.history.mark_saved(self.scene)
        else:
            self.history.reset(self.scene)
        self._remember_text(self.scene_path, self.scene)
        self.save_as_path = self.scene_path or ""
        self._document_opened(same_file)

    # -- quitting ------------------------------------------------------------------------

    def request_quit(self) -> None:
        """Ctrl+Q or the window's close button: quit, or ask first if there are unsaved
        changes (asked again, Ctrl+Q quits without saving)."""
        self.commit_edits()
        if not self.unsaved or self.quit_pending:
            self.quit_requested = True
            self.end_recovery()  # a clean quit, saved or not: nothing to recover
            return
        self.quit_pending = True
        self.options.panel = True
        self.message("unsaved changes: Ctrl+S saves; Ctrl+Q again quits without saving")

    def cancel_quit(self) -> None:
        self.quit_pending = False

    def answer_close_button(self) -> bool:
        """The window's close button was pressed: quit, or ask (:meth:`request_quit`). True
        if it was."""
        if not self.window.should_close():
            return False
        self.window.set_should_close(False)
        self.request_quit()
        return True

    # -- lights in the view --------------------------------------------------------------

    def start_light_drag(self, at) -> bool:
        """A press at window point ``at`` on a light's marker grabs the light."""
        if not self.options.markers:
            return False
        center, radius = scene_bounds(self.scene)
        pixel = self.to_pixels(*at)
        camera = self.view_camera
        index = light_at(self.scene.lights, camera, camera.size, pixel, center, radius)
        if index is None:
            return False
        self.light_drag = LightDrag.start(index, self.scene.lights[index], camera, camera.size, pixel, center, radius)
        return True

    def move_light_drag(self, at) -> None:
        drag = self.light_drag
        camera = self.view_camera
        change = drag.move(camera, camera.size, self.to_pixels(*at))
        if change is not None and drag.index < len(self.scene.lights):
            for field, value in change.items():
                self.set_control(f"lights[{drag.index}].{field}", value)

    def end_light_drag(self) -> None:
        self.light_drag = None
        self.commit_edits()
