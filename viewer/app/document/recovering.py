"""The viewer's side of recovery files (:mod:`viewer.app.document.recovery`): keep the
document's unsaved edits on disk, restore them when its file opens again after a crash,
and keep (or refuse, saying so) edits made to a placeholder while its file loaded.

:class:`SceneRecovering` is mixed into :class:`~viewer.app.app.App`. The restore is one
undo step over the file's scene (its undo is the file), and "discard recovered edits" in the
panel is another. Nothing is applied half: a recovery file is read and its scene built
whole before the document changes; one that fails is set aside as ``*.bad``.
"""

from __future__ import annotations

import os
import tomllib
from dataclasses import replace

from ...errors import ViewerError
from . import recovery as R

# what of a placeholder's scene can be edited while its file loads (it has no objects)
PLACEHOLDER_FIELDS = ("lights", "ambient", "render", "eye_attenuation")


def document_key(scene_path: str | None, scene) -> str | None:
    """The file a document's recovery is keyed by: its scene file, else the one mesh file a
    scene from a mesh (``view MESH``, a dropped mesh) shows. None: nothing to key by (a
    scene built in code, an in-memory mesh)."""
    if scene_path:
        return os.path.abspath(scene_path)
    files = [_mesh_file(o) for o in scene.objects if not o.mesh.startswith("builtin:")]
    if len(files) == 1 and os.path.isfile(files[0]):
        return files[0]
    return None


def _mesh_file(obj) -> str:
    return obj.mesh_file or os.path.abspath(obj.mesh)  # as_scene(MESH) names it absolute, without mesh_file


class SceneRecovering:
    def _init_recovery(self) -> None:
        self.recovery = R.RecoveryKeeper()
        self.recovered: R.Recovered | None = None  # restored this session ("discard" offers to undo it)
        self._recovery_base: dict | None = None  # file_facts of the document's file (the edits' base)
        self._recovery_check = False  # a document opened: look for its recovery file
        self._placeholder_edits = None  # (fields, placeholder's first scene, its edited scene)

    def _document_opened(self, same_file: bool) -> None:
        """Called by _scene_replaced: a new document (or its file read again)."""
        key = document_key(self.scene_path, self.scene)
        self._recovery_base = None  # its file's facts, read at the first write (most sessions never edit)
        if not same_file:
            self.recovery.forget()
            self.recovered = None
            self._recovery_check = key is not None
        if same_file:  # the file is what the document holds now
            self.recovery.remove()

    def _saved_document(self) -> None:
        self._document_opened(same_file=True)
        self.recovered = None

    # -- keeping -------------------------------------------------------------------------

    def sync_document_files(self) -> None:
        """At each poll: the scene file loaded again if edited outside, the recovery file kept."""
        self.reload_if_edited()
        self.keep_recovery()

    def keep_recovery(self) -> None:
        """Called at each poll: restore a just-opened document's edits, then keep its recovery
        file in step (written when the recorded state changed, at most once a WRITE_INTERVAL_S;
        removed once nothing is unsaved)."""
        if self.placeholder is not None or self.quit_requested:
            return  # the file's scene is not here yet, or the user quit (request_quit removed the file)
        if self._recovery_check or self._placeholder_edits is not None:
            self._recovery_check = False
            self._restore_recovery()
            self._carry_placeholder_edits()
        if not self.unsaved:
            if self.recovery.written_file:
                self.recovery.remove()
            return
        state = self.history.current
        key = document_key(self.scene_path, self.scene)
        if key is None or not self.recovery.due(state):
            return
        from ...io.scene_save import scene_toml

        scene = replace(self.scene, camera=replace(self.orbit.camera))
        scene.source_text = self._base_text(scene, key) if self.scene_path else None
        meshes = sorted({_mesh_file(o) for o in scene.objects if not o.mesh.startswith("builtin:")})
        try:
            if self._recovery_base is None:
                self._recovery_base = R.file_facts(key)
            self.recovery.write(key, self._recovery_base, scene_toml(scene, key), meshes, state)
            self.recovery.failure_reported = False
        except (ViewerError, OSError) as exc:
            self.recovery._state = state  # said once; tried again at the next edit
            if not self.recovery.failure_reported:
                self.message(f"unsaved edits are not kept for recovery: {exc}", "error")
                self.recovery.failure_reported = True

    def end_recovery(self) -> None:
        """A clean quit (saved or not, the user chose; request_quit): the recovery file goes. An
        exception that ends the viewer leaves it for the next view, as a kill does."""
        self.recovery.remove()

    # -- restoring -----------------------------------------------------------------------

    def _recovered_scene(self, found: R.Recovered, key: str):
        """The scene a recovery file holds, whole (meshes the file's scene has are shared, others
        read); raises ValueError/ViewerError/OSError for anything that keeps it from applying."""
        from ...io.scene_load import scene_from_dict
        from ...io.scene_meshes import resolve_geometry

        if os.path.abspath(found.scene) != key:
            raise ValueError(f"it is for {found.scene}")
        if not R.same_base(found.base, R.file_facts(key)):
            raise ValueError(f"{os.path.basename(key)} changed on disk since {found.written}")
        base_dir = os.path.dirname(key)
        try:
            data = tomllib.loads(found.scene_text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"TOML syntax error: {exc}") from None
        scene = scene_from_dict(data, base_dir, key, load_meshes=False)

        def same_mesh(o):
            return (o.mesh if o.mesh.startswith("builtin:") else _mesh_file(o), o.smooth, o.materials)

        have = {same_mesh(o): o for o in self.scene.objects}
        for obj in scene.objects:
            same = have.get(same_mesh(obj))
            if same is not None and same.geometry is not None:
                obj.geometry, obj.parts = same.geometry, same.parts
            else:
                resolve_geometry(obj, base_dir, where=found.path)
        return scene

    def _restore_recovery(self) -> bool:
        key = document_key(self.scene_path, self.scene)
        path = R.recovery_path(key) if key else None
        if path is None or not os.path.exists(path):
            return False
        try:
            found = R.read_recovery(path)
            scene = self._recovered_scene(found, key)
        except (ValueError, ViewerError, OSError, KeyError, TypeError) as exc:
            try:
                bad = R.set_aside(path)
            except OSError:
                bad = path
            self.message(f"recovery file not applied: {exc}; set aside as {bad}", "error")
            return False
        file_scene = self.scene
        self._adopt_edit_state(replace(scene, path=file_scene.path, source_text=file_scene.source_text))
        self.orbit.current = replace(scene.camera)  # the view the edits were made in (home stays the file's)
        self.history.record(self.scene)
        self.recovery.adopt(path, self.history.current)
        self.recovered = found
        what = R.changed_fields(file_scene, self.scene) or "the view"
        when = found.written.replace("T", " ").replace("Z", " UTC")
        text = f"recovered unsaved edits from {when}: {what} (the panel's Discard or Ctrl+Z gives the file's)"
        self.message(text)
        print(f"{os.path.basename(key)}: {text}", file=self.log)  # the terminal hears it too
        if self.panel is not None:
            self.options.panel = True
        return True

    def discard_recovered(self) -> None:
        """Back to the file's scene, as an undo step (Ctrl+Z brings the recovered edits back)."""
        self.commit_edits()
        self._adopt_edit_state(self.history.saved.copy())
        self.history.record(self.scene)
        self.recovered = None
        self.message("recovered edits discarded (Ctrl+Z brings them back)")

    # -- a placeholder's edits -----------------------------------------------------------

    def _note_placeholder_edits(self, arriving) -> None:
        """Called as a file's scene replaces its placeholder: remember what the user changed
        in the placeholder, to keep on the file's scene (or refuse, saying why)."""
        first, edited = self.history.saved, self.scene
        changed = [f for f in PLACEHOLDER_FIELDS if getattr(first, f) != getattr(edited, f)]
        self._placeholder_edits = (changed, first, edited) if changed else None

    def _carry_placeholder_edits(self) -> None:
        if self._placeholder_edits is None:
            return
        changed, first, edited = self._placeholder_edits
        self._placeholder_edits = None
        name = os.path.basename(self.scene_path or "the mesh")
        # kept only where the file's scene still has what the placeholder started from
        base = self.history.saved
        refused = [f for f in changed if getattr(base, f) != getattr(first, f)]
        kept = [f for f in changed if f not in refused]
        if kept:
            changes = {f: getattr(edited, f) for f in kept}
            import copy

            self._adopt_edit_state(replace(self.scene, **copy.deepcopy(changes)))
            self.history.record(self.scene)
            self.message(f"kept the edits made while {name} loaded ({', '.join(kept)}); Ctrl+Z takes them back")
        if refused:
            self.message(
                f"edits made while {name} loaded not kept ({', '.join(refused)}): the file's "
                f"differ from what the placeholder showed",
                "error",
            )
