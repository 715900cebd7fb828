"""The viewer's side of recovery files (:mod:`viewer.app.document.recovery`): keep the
document's unsaved edits on disk, restore them when its file opens again after a crash,
and keep (or refuse, saying so) edits made to a placeholder while its file loaded.

:class:`Recovery` is a part of :class:`~viewer.app.app.App`. The restore is one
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


class Recovery:
    """A part of :class:`~viewer.app.app.App` (``app.recovery``): the recovery file kept for the
    document (``keeper``), what was restored this session (``recovered``: "discard" offers to
    undo it) and what waits to be applied. Given the document, its history and known texts
    (shared with the editor), the orbit camera, the view options, ``message(text, level)``, the
    log, the panel's opening (the panel shows a restore) and two of the App's: ``show_edits(scene)``
    and ``interacting()`` (an edit under way is not yet a step)."""

    def __init__(self, document, history, texts, orbit, options, message, log, panels, show_edits, interacting):
        self.document, self.history, self.texts, self.orbit, self.options = document, history, texts, orbit, options
        self._message, self._log, self._panels = message, log, panels
        self._show_edits, self._interacting = show_edits, interacting
        self.keeper = R.RecoveryKeeper()
        self.recovered: R.Recovered | None = None  # restored this session ("discard" offers to undo it)
        self._base: dict | None = None  # file_facts of the document's file (the edits' base)
        self._check = False  # a document opened: look for its recovery file
        self._placeholder_edits = None  # (fields, placeholder's first scene, its edited scene)
        self.document_opened(same_file=False)  # its recovery file, if a crash left one, at the first poll

    def document_opened(self, same_file: bool) -> None:
        """A new document (or its file read again: the Editor's scene_replaced)."""
        key = document_key(self.document.path, self.document.scene)
        self._base = None  # its file's facts, read at the first write (most sessions never edit)
        if not same_file:
            self.keeper.forget()
            self.recovered = None
            self._check = key is not None
        if same_file:  # the file is what the document holds now
            self.keeper.remove()

    def saved_document(self) -> None:
        self.document_opened(same_file=True)
        self.recovered = None

    # -- keeping -------------------------------------------------------------------------

    def keep(self) -> None:
        """Called at each poll (not once the user quit: App.request_quit removed the file):
        restore a just-opened document's edits, then keep its recovery file in step (written
        when the recorded state changed, at most once a WRITE_INTERVAL_S; removed once nothing
        is unsaved)."""
        document, keeper = self.document, self.keeper
        if document.placeholder is not None:
            return  # the file's scene is not here yet
        if self._check or self._placeholder_edits is not None:
            self._check = False
            self._restore()
            self._carry_placeholder_edits()
        if not self.history.dirty:
            if keeper.written_file:
                keeper.remove()
            return
        state = self.history.current
        key = document_key(document.path, document.scene)
        if key is None or not keeper.due(state):
            return
        from ...io.scene_save import scene_toml

        scene = replace(document.scene, camera=replace(self.orbit.camera))
        scene.source_text = self.texts.base_text(scene, key) if document.path else None
        meshes = sorted({_mesh_file(o) for o in scene.objects if not o.mesh.startswith("builtin:")})
        try:
            if self._base is None:
                self._base = R.file_facts(key)
            keeper.write(key, self._base, scene_toml(scene, key), meshes, state)
            keeper.failure_reported = False
        except (ViewerError, OSError) as exc:
            keeper._state = state  # said once; tried again at the next edit
            if not keeper.failure_reported:
                self._message(f"unsaved edits are not kept for recovery: {exc}", "error")
                keeper.failure_reported = True

    def end(self) -> None:
        """A clean quit (saved or not, the user chose; App.request_quit): the recovery file goes.
        An exception that ends the viewer leaves it for the next view, as a kill does."""
        self.keeper.remove()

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

        have = {same_mesh(o): o for o in self.document.scene.objects}
        for obj in scene.objects:
            same = have.get(same_mesh(obj))
            if same is not None and same.geometry is not None:
                obj.geometry, obj.parts = same.geometry, same.parts
            else:
                resolve_geometry(obj, base_dir, where=found.path)
        return scene

    def _restore(self) -> bool:
        document = self.document
        key = document_key(document.path, document.scene)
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
            self._message(f"recovery file not applied: {exc}; set aside as {bad}", "error")
            return False
        file_scene = document.scene
        self._show_edits(replace(scene, path=file_scene.path, source_text=file_scene.source_text))
        self.orbit.current = replace(scene.camera)  # the view the edits were made in (home stays the file's)
        self.history.record(document.scene)
        self.keeper.adopt(path, self.history.current)
        self.recovered = found
        what = R.changed_fields(file_scene, document.scene) or "the view"
        when = found.written.replace("T", " ").replace("Z", " UTC")
        text = f"recovered unsaved edits from {when}: {what} (the panel's Discard or Ctrl+Z gives the file's)"
        self._message(text)
        print(f"{os.path.basename(key)}: {text}", file=self._log)  # the terminal hears it too
        if self._panels.panel is not None:
            self.options.panel = True
        return True

    def discard(self) -> None:
        """Back to the file's scene, as an undo step (Ctrl+Z brings the recovered edits back)."""
        if not self._interacting():  # an edit just finished is a step of its own (Editor.commit_edits)
            self.history.record(self.document.scene)
        self._show_edits(self.history.saved.copy())
        self.history.record(self.document.scene)
        self.recovered = None
        self._message("recovered edits discarded (Ctrl+Z brings them back)")

    # -- a placeholder's edits -----------------------------------------------------------

    def note_placeholder_edits(self) -> None:
        """Called as a file's scene replaces its placeholder: remember what the user changed
        in the placeholder, to keep on the file's scene (or refuse, saying why)."""
        first, edited = self.history.saved, self.document.scene
        changed = [f for f in PLACEHOLDER_FIELDS if getattr(first, f) != getattr(edited, f)]
        self._placeholder_edits = (changed, first, edited) if changed else None

    def _carry_placeholder_edits(self) -> None:
        if self._placeholder_edits is None:
            return
        changed, first, edited = self._placeholder_edits
        self._placeholder_edits = None
        name = os.path.basename(self.document.path or "the mesh")
        # kept only where the file's scene still has what the placeholder started from
        base = self.history.saved
        refused = [f for f in changed if getattr(base, f) != getattr(first, f)]
        kept = [f for f in changed if f not in refused]
        if kept:
            changes = {f: getattr(edited, f) for f in kept}
            import copy

            self._show_edits(replace(self.document.scene, **copy.deepcopy(changes)))
            self.history.record(self.document.scene)
            self._message(f"kept the edits made while {name} loaded ({', '.join(kept)}); Ctrl+Z takes them back")
        if refused:
            self._message(
                f"edits made while {name} loaded not kept ({', '.join(refused)}): the file's "
                f"differ from what the placeholder showed",
                "error",
            )
