"""Loading scenes and meshes in the background (trimesh can take seconds).

A :class:`LoadJob` reads in a thread and posts a ``"load"`` event when it is done; the
frame loop then uploads the new scene's meshes to the GPU a step a frame (its stage
"upload", :meth:`~viewer.renderer.Renderer.upload_step`) and switches to it once they are
all up (:func:`scene_with_mesh` for a mesh). Until then the current scene stays drawn and
orbitable, as during the reading; a failure, reading or uploading, is a message, and the
current scene stays.
"""

from __future__ import annotations

import os
import threading
from dataclasses import replace

from ..errors import ViewerError
from ..meshes import MESH_SUFFIXES
from ..renderer.gpu_mesh import UPLOAD_STEP_BYTES
from ..scene import Material, Scene, SceneObject, load_scene
from .status import TITLE, scene_label


def load_kind(path: str) -> str | None:
    """"scene" for a .toml, "mesh" for a mesh file, None for anything else."""
    lower = path.lower()
    if lower.endswith(".toml"):
        return "scene"
    if lower.endswith(MESH_SUFFIXES):
        return "mesh"
    return None


def not_loadable_message(path: str) -> str:
    return f"{path}: not a scene (.toml) or a mesh ({' '.join(MESH_SUFFIXES)})"


class LoadJob:
    """A scene or mesh read in a thread; ``events`` (an EventQueue) hears when it is done."""

    def __init__(self, kind: str, path: str, events=None, keep_camera_if_same=None):
        self.kind, self.path, self.keep_camera_if_same = kind, path, keep_camera_if_same
        self.result = None
        self.error: str | None = None
        self.stage, self.fraction = "reading", 0.0  # a load's progress (the status bar's)
        self.staged = None  # (scene, path, keep_camera, fit, message) while its meshes go up
        self.done = threading.Event()
        self._events = events
        threading.Thread(target=self._run, name=f"load-{kind}", daemon=True).start()

    def _progress(self, stage: str, fraction: float) -> None:
        self.stage, self.fraction = stage, fraction

    def _run(self):
        from ..meshes import reporting_progress

        with reporting_progress(self._progress):
            self._load()

    def _load(self):
        try:
            if self.kind == "mesh":
                from ..materials import load_file_parts  # a dropped mesh is shown with its own materials

                self.result = load_file_parts(os.path.abspath(self.path), ".", True, where=self.path)
            else:
                self.result = load_scene(self.path)
        except ViewerError as exc:
            self.error = str(exc)
        except Exception as exc:  # an unexpected reader failure is still just a message
            self.error = f"{self.path}: {type(exc).__name__}: {exc}"
        finally:
            self.done.set()
            if self._events is not None:
                self._events.post("load", self)


def scene_with_mesh(scene: Scene, path: str, mesh, parts=()) -> Scene:
    """``scene`` with its objects replaced by ``mesh``: drawn with ``parts`` (the file's
    materials) where given, else with the first object's material."""
    material = replace(scene.objects[0].material) if scene.objects else Material()
    new = scene.copy()
    new.objects = [SceneObject(mesh=path, material=material, geometry=mesh, materials="file" if parts else "scene",
                               parts=list(parts), mesh_file=os.path.abspath(path))]
    new.path = new.source_text = None  # saved, it is a new file (viewer/scene_save.py)
    return new


class SceneLoading:
    """Mixed into :class:`~viewer.app.app.App`: loading files and switching scenes."""

    def load(self, path: str) -> None:
        """Load a scene (.toml) or a mesh file in the background; errors keep the current scene."""
        kind = load_kind(path)
        if kind is None:
            self.message(not_loadable_message(path), "error")
            return
        self._drop_staged()
        self.load_job = LoadJob(kind, path, self.events)
        self.message(f"loading {os.path.basename(path)} ...")

    def wait_for_load(self, timeout: float = 30.0) -> None:
        """Block until a background load finished and apply it, uploaded whole (scripts and tests)."""
        if self.load_job is not None:
            self.load_job.done.wait(timeout)
        self._apply_load()
        self.continue_upload(max_bytes=None)

    def _apply_load(self) -> None:
        """A finished read: an error is a message; a scene goes to the upload stage."""
        job = self.load_job
        if job is None or not job.done.is_set() or job.staged is not None:
            return
        if job.error:
            self.load_job = None
            self.message(job.error, "error")
        elif job.kind == "mesh":
            geometry, parts = job.result
            job.staged = (scene_with_mesh(self.scene, job.path, geometry, parts), None, False, True,
                          f"mesh {os.path.basename(job.path)}: {geometry.face_count} faces")
        else:
            keep_camera = job.keep_camera_if_same is not None and job.result.camera == job.keep_camera_if_same
            job.staged = (job.result, job.path, keep_camera, False, f"scene {os.path.basename(job.path)} loaded")
        if job.staged is not None:
            job.stage, job.fraction = "upload", 0.0

    def continue_upload(self, max_bytes=UPLOAD_STEP_BYTES) -> None:
        """One frame's step of the GPU uploads (None: all at once): the loaded scene's meshes,
        then the analysed uploads of big meshes; the loaded scene replaces the current one
        when its meshes are all up. A GL failure (out of memory) keeps the current scene."""
        job = self.load_job
        staged = job.staged if job is not None else None
        meshes = [mesh for _, mesh, _ in staged[0].drawables()] if staged else []
        try:
            job_fraction = self.renderer.upload_step(meshes, 1 << 62 if max_bytes is None else max_bytes)
        except Exception as exc:  # moderngl.Error: the loaded scene's buffers could not be made or filled
            self._drop_staged()
            self.message(f"{job.path}: cannot upload to the GPU: {exc}", "error")
            return
        if staged:
            job.fraction = job_fraction
            if job_fraction >= 1.0:
                self.load_job = None
                scene, path, keep_camera, fit, text = staged
                self._set_scene(scene, path, keep_camera=keep_camera, fit=fit)
                self.message(text)

    def _drop_staged(self) -> None:
        """Forget a load whose meshes are going up (another load replaces it, or it failed)."""
        job = self.load_job
        if job is not None and job.staged is not None:
            self.load_job = None
            self.renderer.forget_meshes(keep=[mesh for _, mesh, _ in self.scene.drawables()])
            self._dirty = True

    def _set_scene(self, scene: Scene, path: str | None, keep_camera: bool = False, fit: bool = False) -> None:
        same_file = bool(path) and os.path.abspath(path) == self.scene_path
        self.scene = scene
        self.scene_path = os.path.abspath(path) if path else None  # a mesh: no scene file to watch
        self.scene_watcher.set_paths([self.scene_path] if self.scene_path else [])
        if not keep_camera:
            self.orbit.rehome(scene.camera)
        if fit:
            self.fit_view()
            self.orbit.home = replace(self.orbit.current)
        kept = [mesh for _, mesh, _ in scene.drawables()]
        self.renderer.forget_meshes(keep=kept)
        self.stand_ins.forget(keep=kept)
        self.clear_pick()
        self.errors.forget()
        self._refresh_controls()
        self._scene_replaced(same_file)
        self._update_title()
        self._dirty = True

    def _update_title(self) -> None:
        title = f"{TITLE}: {scene_label(self.scene_path, self.scene)}{self.title_mark()}"
        if title != self._title and hasattr(self.window, "set_title"):
            self.window.set_title(title)
        self._title = title

