"""Loading scenes and meshes in the background (trimesh can take seconds).

A :class:`LoadJob` reads in a thread and posts a ``"load"`` event when it is done; the
frame loop then uploads the new scene's meshes to the GPU a step a frame (its stage
"upload", :meth:`~viewer.renderer.Renderer.upload_step`) and switches to it once they are
all up (:func:`scene_with_mesh` for a mesh); a big mesh first shows a frame at the stage
"drawing", since its first draw holds the window for seconds. Until then the current scene
stays drawn and orbitable, as during the reading; a failure, reading or uploading, is a
message, and the current scene stays. The window opening on a file shows a placeholder
meanwhile (:mod:`viewer.app.document.startup`).
"""

from __future__ import annotations

import os
import textwrap
import threading
import time
from dataclasses import replace

from ...errors import ViewerError
from ...io.scene_load import load_scene
from ...mesh.meshes import MESH_SUFFIXES
from ...scene import Material, Scene, SceneObject
from ..camera import scene_bounds
from ..gl.overlays import CHAR_WIDTH, centred_lines
from ..ui.hud import ERROR_RED
from ..ui.status import loading_text


def load_kind(path: str) -> str | None:
    """ "scene" for a .toml, "mesh" for a mesh file, None for anything else."""
    lower = path.lower()
    if lower.endswith(".toml"):
        return "scene"
    if lower.endswith(MESH_SUFFIXES):
        return "mesh"
    return None


def not_loadable_message(path: str) -> str:
    return f"{path}: not a scene (.toml) or a mesh ({' '.join(MESH_SUFFIXES)})"


class LoadJob:
    """A file read in a thread; ``events`` (an EventQueue) hears when it is done. ``kind``:
    "scene" (a .toml), "mesh" (shown in the current scene), "mesh scene" (a mesh in a scene
    of its own, as :func:`viewer.inputs.as_scene` makes it)."""

    def __init__(self, kind: str, path: str, events=None, keep_camera_if_same=None):
        self.kind, self.path, self.keep_camera_if_same = kind, path, keep_camera_if_same
        self.result = None
        self.error: str | None = None
        self.stage, self.fraction = "reading", 0.0  # a load's progress (the status bar's)
        self.staged = None  # (scene, path, keep_camera, fit, message) while its meshes go up
        self.done = threading.Event()
        self._events = events
        self._lock = threading.Lock()  # between notify() and the end of the read
        threading.Thread(target=self._run, name=f"load-{kind}", daemon=True).start()

    def notify(self, events) -> None:
        """Post to ``events`` when done (at once if done already): a job started before the
        window and its queue existed."""
        with self._lock:
            self._events = events
            finished = self.done.is_set()
        if finished:
            events.post("load", self)

    def _progress(self, stage: str, fraction: float) -> None:
        self.stage, self.fraction = stage, fraction

    def _run(self):
        from ...mesh.meshes import reporting_progress

        with reporting_progress(self._progress):
            self._load()

    def _remember_bounds(self) -> None:
        """The new scene's bounds (scene_bounds remembers them), computed here rather than in
        the frame that first shows it: a pass over every vertex, a second or more at 16M faces."""
        if self.kind == "mesh":
            geometry, _ = self.result
            scene_bounds(Scene(objects=[SceneObject(mesh=self.path, geometry=geometry)]))  # as scene_with_mesh's
        else:
            scene_bounds(self.result)

    def _load(self):
        try:
            if self.kind == "mesh":
                from ...io.materials import load_file_parts  # a dropped mesh is shown with its own materials

                self.result = load_file_parts(os.path.abspath(self.path), ".", True, where=self.path)
            elif self.kind == "mesh scene":
                from ...inputs import as_scene

                self.result = as_scene(self.path)
            else:
                self.result = load_scene(self.path)
            self._remember_bounds()
        except ViewerError as exc:
            self.error = str(exc)
        except Exception as exc:  # an unexpected reader failure is still just a message
            self.error = f"{self.path}: {type(exc).__name__}: {exc}"
        finally:
            with self._lock:
                self.done.set()
                events = self._events
            if events is not None:
                events.post("load", self)


def scene_with_mesh(scene: Scene, path: str, mesh, parts=()) -> Scene:
    """``scene`` with its objects replaced by ``mesh``: drawn with ``parts`` (the file's
    materials) where given, else with the first object's material."""
    material = replace(scene.objects[0].material) if scene.objects else Material()
    new = scene.copy()
    new.objects = [
        SceneObject(
            mesh=path,
            material=material,
            geometry=mesh,
            materials="file" if parts else "scene",
            parts=list(parts),
            mesh_file=os.path.abspath(path),
        )
    ]
    new.path = new.source_text = None  # saved, it is a new file (viewer/io/scene_save.py)
    return new


# Frames that only show a reading's progress come at most this often: drawn back to back they
# take a core and the GIL from the reading thread (docs/speed.md, "Where the code's constants
# come from").
LOAD_PROGRESS_INTERVAL_S = 0.05


class Loader:
    """A part of :class:`~viewer.app.app.App` (``app.loader``): the load under way (``job``:
    reading, then its meshes going up) and why the last one failed (``failure``, until another
    starts: the view says it). Given the document, the event queue (a finished read posts
    there), the renderer (uploads), the frame clock, ``message(text, level)``, the screenshots
    (one waiting for the file is dropped if it fails) and two of the App's: ``switch_to(scene,
    path, keep_camera, fit)``, the switch to a loaded scene once its meshes are up, and
    ``retitle()`` (the window names a placeholder's file before the first frame)."""

    def __init__(self, document, events, renderer, clock, message, screenshots, switch_to, retitle):
        self.document, self.events, self.renderer, self.clock = document, events, renderer, clock
        self._message, self._screenshots, self._switch, self._retitle = message, screenshots, switch_to, retitle
        self.job: LoadJob | None = None
        self.failure: str | None = None

    def start(self, kind: str, path: str) -> None:
        """Read ``path`` again in the background, keeping the view if the file's camera is the
        one shown (the scene edited outside; a revert behind a placeholder)."""
        self.job = LoadJob(kind, path, self.events, keep_camera_if_same=self.document.scene.camera)

    def reload_if_edited(self) -> None:
        """Load the scene's file again if it was edited. Not asked during a load: an edit
        saved meanwhile reloads after it."""
        document = self.document
        if document.path and self.job is None and document.watcher.poll():
            self.start("scene", document.path)

    def needs_frame(self) -> bool:
        """A load under way wants frames: each one while its meshes go up (a step a frame),
        one every LOAD_PROGRESS_INTERVAL_S while it reads (its progress)."""
        job = self.job
        return job is not None and (
            job.staged is not None
            or job.done.is_set()
            or time.perf_counter() - self.clock.last_draw_at >= LOAD_PROGRESS_INTERVAL_S
        )

    def load(self, path: str) -> None:
        """Load a scene (.toml) or a mesh file in the background; errors keep the current scene."""
        kind = load_kind(path)
        if kind is None:
            self._message(not_loadable_message(path), "error")
            return
        self._drop_staged()
        self.job = LoadJob(kind, path, self.events)
        self.failure = None
        self._message(f"loading {os.path.basename(path)} ...")

    def show_while_loading(self, job: LoadJob) -> None:
        """Show the current scene, a placeholder (:func:`viewer.app.document.startup.start_loading`),
        until ``job`` has read and uploaded the file it stands for. Meanwhile screenshots wait
        for the file's scene and nothing is saved; a failed load keeps the placeholder."""
        document = self.document
        document.placeholder, self.failure = job.path, None
        if job.kind == "scene":
            job.keep_camera_if_same = document.scene.camera  # a view the user chose meanwhile stays
            # the text checked before the window opened: an edit saved since then reloads
            document.watch_own_write(job.path, document.scene.source_text)
        self.job = job
        job.notify(self.events)
        self._retitle()

    def placeholder_text(self) -> tuple[str, str | None]:
        """What the view says while a placeholder shows: the load's progress (and None), or
        that it failed (and why: the latest error)."""
        job = self.job
        if job is not None:
            return loading_text(job.path, job.stage, job.fraction), None
        # the load's own error, not the latest of any kind: a later message is about something else
        return f"{os.path.basename(self.document.placeholder)} did not load", self.failure

    def placeholder_labels(self, layout) -> list:
        """Over a placeholder's view, what it waits for (the status bar may be hidden), the
        reason of a failure wrapped to the view's width; else []."""
        if self.document.placeholder is None:
            return []
        head, reason = self.placeholder_text()
        if reason is None:
            return centred_lines(layout, [head])
        width = max(20, int(layout.view_window_rect[2] - layout.view_window_rect[0]) // CHAR_WIDTH - 4)
        return centred_lines(layout, [head + ":", *textwrap.wrap(reason, width)], ERROR_RED)

    def wait_for_load(self, timeout: float = 30.0) -> None:
        """Block until a background load finished and apply it, uploaded whole (scripts and tests)."""
        if self.job is not None:
            self.job.done.wait(timeout)
        self.apply(self.job)
        self.continue_upload(all_at_once=True)
        while self.job is not None and self.job.staged is not None:  # past its "drawing" step
            self.continue_upload(all_at_once=True)

    def apply(self, job) -> None:
        """A finished read (``job``, if it is the load under way): an error is a message; a
        scene goes to the upload stage."""
        if job is None or job is not self.job or not job.done.is_set() or job.staged is not None:
            return
        if job.error:
            self.job, self.failure = None, job.error
            self._screenshots.drop_deferred()
            self._message(job.error, "error")  # last: the status bar shows it
        elif job.kind == "mesh scene":
            faces = sum(mesh.face_count for _, mesh, _ in job.result.drawables())
            job.staged = (job.result, None, False, False, f"mesh {os.path.basename(job.path)}: {faces} faces")
        elif job.kind == "mesh":
            geometry, parts = job.result
            job.staged = (
                scene_with_mesh(self.document.scene, job.path, geometry, parts),
                None,
                False,
                True,
                f"mesh {os.path.basename(job.path)}: {geometry.face_count} faces",
            )
        else:
            keep_camera = job.keep_camera_if_same is not None and job.result.camera == job.keep_camera_if_same
            job.staged = (job.result, job.path, keep_camera, False, f"scene {os.path.basename(job.path)} loaded")
        if job.staged is not None:
            job.stage, job.fraction = "upload", 0.0

    def continue_upload(self, all_at_once: bool = False) -> None:
        """One frame's step of the GPU uploads (the render policy's upload_step_bytes; or all
        at once): the loaded scene's meshes, then the analysed uploads of big meshes; the loaded
        scene replaces the current one when its meshes are all up (a big mesh's a frame later,
        the "drawing" one). A GL failure (out of memory) keeps the current scene."""
        job = self.job
        staged = job.staged if job is not None else None
        if staged and job.stage == "drawing":  # all up, and the frame that says so was shown
            self._switch_to(staged)
            return
        meshes = [mesh for _, mesh, _ in staged[0].drawables()] if staged else []
        try:
            job_fraction = self.renderer.upload_step(meshes, 1 << 62 if all_at_once else None)
        except Exception as exc:  # moderngl.Error: the loaded scene's buffers could not be made or filled
            self._drop_staged()
            self._screenshots.drop_deferred()
            self.failure = f"{job.path}: cannot upload to the GPU: {exc}"
            self._message(self.failure, "error")
            return
        if staged:
            job.fraction = job_fraction
            if job_fraction >= 1.0 and any(self.renderer.policy.needs_stand_in(mesh.face_count) for mesh in meshes):
                # its first draw holds the window for seconds: a frame says so before it starts
                job.stage, job.fraction = "drawing", 0.0
            elif job_fraction >= 1.0:
                self._switch_to(staged)

    def _switch_to(self, staged) -> None:
        self.job = None
        scene, path, keep_camera, fit, text = staged
        self._switch(scene, path, keep_camera=keep_camera, fit=fit)
        self._message(text)

    def _drop_staged(self) -> None:
        """Forget a load whose meshes are going up (another load replaces it, or it failed)."""
        job = self.job
        if job is not None and job.staged is not None:
            self.job = None
            self.renderer.forget_meshes(keep=[mesh for _, mesh, _ in self.document.scene.drawables()])
            self.clock.dirty = True
