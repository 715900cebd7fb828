"""The viewer: an :class:`App` made of parts, each an object with its own state, given what
it needs of the others when the App makes it (docs/architecture.md, "The App's parts"):

==============  ====================================================================
``document``    the scene shown and its file (the state the parts share, with ``clock``
                and ``messages``: :mod:`viewer.app.shared`)
``input``       the cursor, drags, light drags: what the glfw callbacks forward to
``controls``    the controls of the live scene (:mod:`viewer.app.control_table`)
``loader``      loads in the background and their uploads; a placeholder meanwhile
``editor``      save, undo, revert, the quit question; ``recovery``: the recovery file
``screenshots`` the view as PNG + .npy; ``picking``: the point picked
``area``        the window's sizes and layout; ``panels``: the panel, made now or later
``view``        the 3D view drawn (stand-ins while moving); ``screen``: it on the window
``playground``  the shader writer's uniforms and built-ins
==============  ====================================================================

The App owns them and wires them: a new scene (:meth:`App.set_scene`), a snapshot shown
(:meth:`App.show_edits`), quitting, the frame (:meth:`App.frame`) and the loop
(:meth:`App.run`). No part reads another's state through the App. The App knows nothing
about where its events come from: :mod:`viewer.app.window` forwards glfw's callbacks to
``app.input`` and ``app.area``, and tests call the same methods. Background work posts to
one :class:`~viewer.app.events.EventQueue` that wakes the loop.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import replace

import numpy as np

from ..features import derive_features
from ..renderer import Renderer, choose_policy
from ..scene import Scene
from . import controls as S
from .camera import OrbitCamera, scene_bounds
from .control_table import ControlTable
from .document.capture import Screenshots
from .document.document import Document
from .document.editing import Editor, KnownTexts
from .document.history import History
from .document.loading import Loader
from .document.recovering import Recovery
from .document.reload import ShaderReloader
from .errorview.controller import ErrorViewController, error_job_for
from .events import EventQueue
from .gl import overlays
from .gl.pieces import GpuTimer
from .gl.present import Screen
from .gl.prewarm import Prewarmer
from .gl.view import ViewDrawer
from .input.dispatch import Input
from .input.picking import Picking
from .playground import Playground
from .shared import FrameClock, MessageLog
from .ui.layout import WindowArea
from .ui.panel_opening import PanelOpening
from .ui.status import build_status, window_title
from .view_camera import ViewCamera


class App:
    """The interactive viewer on an open window (see :mod:`viewer.app.window`)."""

    POLL_INTERVAL_S = 0.005  # file checks while idle: bounds the hot-reload latency

    def __init__(
        self,
        window,
        scene: Scene,
        scene_path: str | None = None,
        shader_dir: str | None = None,
        log=None,
        with_panel: bool = True,
        policy=None,
        panel_after_first_frame: bool = False,
    ):
        self.window = window
        self.ctx = window.ctx
        self.log = log if log is not None else sys.stderr
        self.document = document = Document(scene, scene_path)
        self.clock = clock = FrameClock()
        self.messages = MessageLog(self.log, clock)
        say = self.messages.say
        self.options = options = S.ViewOptions()
        self.orbit = orbit = OrbitCamera(scene.camera)
        self.events = EventQueue(getattr(window, "post_empty_event", None))
        self.renderer = Renderer(self.ctx, shader_dir, (policy or choose_policy(self.ctx)).interactive())
        self.reloader = ShaderReloader(self.renderer, log=self.log)
        self.renderer.variants.warn = lambda text: print(text, file=self.log)  # once; the status bar keeps it
        self.reloader.on_reload = lambda event: self.events.post("reload", event)
        self.timer = GpuTimer(self.ctx)
        self.view = ViewDrawer(self.ctx, self.renderer, self.reloader)
        self.prewarmer = Prewarmer(self.ctx, self.renderer, self.reloader)
        self.signature = None  # of the view drawn last
        self.quit_requested = False
        # the parts (docs/architecture.md, "The App's parts"), each given what it needs
        self.playground = Playground(self.renderer, self.reloader, document, clock, say, self.log, self.features)
        self.panels = panels = PanelOpening(self, window, with_panel, panel_after_first_frame)  # now, or after frame 1
        self.area = area = WindowArea(
            window, options, panels, clock, int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 8192))
        )
        self.screenshots = Screenshots(document, options, orbit, say, area, self.view_image, self.render_image)
        self.loader = loader = Loader(
            document, self.events, self.renderer, clock, say, self.screenshots, self.set_scene, self._update_title
        )
        self.controls = controls = ControlTable(document, options, orbit, say, clock)
        self.picking = picking = Picking(document, options, say, clock, lambda: self.view_camera, self.features)
        self.screen = Screen(self.ctx, area, options, self.view, picking, loader, panels, say)
        self.errors = ErrorViewController(self.screen.presenter, self.events, say)
        history, texts = History(scene), KnownTexts()  # the editor's and the recovery's
        interacting = self._interacting
        self.recovery = recovery = Recovery(
            document, history, texts, orbit, options, say, self.log, panels, self.show_edits, interacting
        )
        hooks = (self.set_scene, self.show_edits, interacting)
        self.editor = Editor(document, history, texts, recovery, orbit, options, say, loader, panels, hooks)
        self.input = Input(
            self, document, options, orbit, clock, panels, area, loader, controls, picking, self.editor.commit_edits
        )
        self._title = None
        self._update_title()

    # -- small helpers --------------------------------------------------------------

    @property
    def scene(self) -> Scene:
        """The document's scene (:attr:`document`: the one the parts share)."""
        return self.document.scene

    @property
    def view_camera(self) -> ViewCamera:
        """The camera this view shows (viewer/app/view_camera.py): the orbit's, at the view's
        size, framed for the scene's image. The view, the error view, screenshots at window
        size, picking, light drags and the overlays all take this one object."""
        return ViewCamera.framed(self.orbit.camera, self.area.view_size, self.scene.render.size)

    @property
    def camera(self):
        """The view camera's fields as a plain Camera (scripts, tests); the app passes view_camera."""
        return self.view_camera.scene_camera()

    @property
    def panel(self):
        """The panel (:class:`~viewer.app.ui.panel.Panel`), None until made or without one."""
        return self.panels.panel

    def features(self, specular: str | None = None):
        return derive_features(self.scene, specular=specular, uber=self.options.uber, term=self.options.term)

    # -- actions --------------------------------------------------------------------

    def fit_view(self) -> None:
        """Frame the objects. In a view narrower than the scene's image, the view camera keeps
        the scene's horizontal field (ViewCamera.framed), so the fit is for the scene's aspect."""
        center, radius = scene_bounds(self.scene)
        (w, h), (sw, sh) = self.area.view_size, self.scene.render.size
        self.orbit.fit(center, radius, max(w / h if w and h else 1.0, sw / sh))

    def add_light(self, kind: str = "point") -> None:
        """A new light where it visibly lights the scene (ControlTable.add_light); its section opens."""
        if self.controls.add_light(kind, self.view_camera) and self.panel is not None:
            self.panel.open_light(len(self.scene.lights) - 1)

    def remove_light(self, index: int) -> None:
        self.controls.remove_light(index)
        self.picking.report = None  # its vectors named the lights

    def set_scene(self, scene: Scene, path: str | None, keep_camera: bool = False, fit: bool = False) -> None:
        """Show ``scene`` (from file ``path``), loaded or read again: every part hears of it."""
        document = self.document
        # the file's first scene after its placeholder starts the history (nothing to undo)
        same_file = bool(path) and os.path.abspath(path) == document.path and document.placeholder is None
        if document.placeholder is not None:
            self.recovery.note_placeholder_edits()  # kept on the file's scene, or refused with a message
            document.placeholder = None
            self.reloader.warm_fallback(derive_features(scene, uber=True))
        document.scene = scene
        document.set_path(path)  # a mesh: no scene file to watch
        if not keep_camera:
            self.orbit.rehome(scene.camera)
        if fit:
            self.fit_view()
            self.orbit.home = replace(self.orbit.current)
        kept = [mesh for _, mesh, _ in scene.drawables()]
        self.renderer.forget_meshes(keep=kept)
        self.view.forget(keep=kept)
        self.picking.clear()
        self.errors.forget()
        self.controls.refresh()
        self.editor.scene_replaced(same_file)
        self._update_title()
        self.clock.dirty = True

    def show_edits(self, snapshot: Scene) -> None:
        """Show ``snapshot``'s edits (an undo, a recovery); the view, the file and its text
        stay the live scene's."""
        live = self.document.scene
        self.document.scene = replace(snapshot, camera=live.camera, path=live.path, source_text=live.source_text)
        self.input.light_drag = None  # its light may be gone
        self.picking.clear()
        self.controls.refresh()
        self.clock.dirty = True

    def _interacting(self) -> bool:
        """An interaction is under way (a panel widget held, a light being dragged): no undo step yet."""
        return self.input.light_drag is not None or (self.panel is not None and self.panel.item_active)

    def request_quit(self) -> None:
        """Ctrl+Q or the window's close button: quit, or ask first if there are unsaved changes."""
        self.quit_requested = self.editor.request_quit() or self.quit_requested

    def answer_close_button(self) -> bool:
        """The window's close button was pressed: quit, or ask (:meth:`request_quit`). True if it was."""
        if not self.window.should_close():
            return False
        self.window.set_should_close(False)
        self.request_quit()
        return True

    def _update_title(self) -> None:
        title = window_title(self.document, self.editor.unsaved)
        if title != self._title and hasattr(self.window, "set_title"):
            self.window.set_title(title)
        self._title = title

    # -- the frame ------------------------------------------------------------------

    def view_image(self) -> np.ndarray:
        """The current 3D view as rendered, exact (screenshots and the error view never see
        stand-ins): (H, W, 4) float32 linear L_e, row 0 = top."""
        return self.view.window_image(self.scene, self.view_camera, self.options, self.timer, self.messages.say)

    def render_image(self, camera: ViewCamera) -> np.ndarray:
        """The current scene and options rendered off screen as ``camera`` shows them (at its
        size), with the window's renderer: (H, W, 4) float32, row 0 = top."""
        if camera == self.view_camera:
            return self.view_image()
        return self.view.render_image(self.scene, camera, self.options, self.messages.say)

    def poll(self) -> bool:
        """Background work that needs no drawing: file watchers, then the event queue
        (reload results, finished loads and references). True if a frame must be drawn."""
        try:
            self.reloader.poll()
        except Exception as exc:  # a watcher must never take the viewer down
            self.messages.say(f"shader reload failed: {type(exc).__name__}: {exc}", "error")
        self.loader.reload_if_edited()  # the scene's file edited outside
        if not self.quit_requested:  # (a quit removed the recovery file)
            self.recovery.keep()  # unsaved edits in a recovery file
        events = self.events.drain()
        for event in events:
            if event.kind == "load":
                self.loader.apply(event.payload)
        if events:
            self.clock.dirty = True
        return bool(events)

    def needs_frame(self) -> bool:
        now = time.perf_counter()
        return (
            self.clock.dirty
            or self.options.continuous
            or self.clock.settling(now)
            or self.input.dragging
            or self.timer.unread
            or self.errors.wants_frame(self.options.error_view, now)
            or (self.panel is not None and self.panel.input_pending)
            or self.playground.wants_frame()
            or self.loader.needs_frame()
            or self.view.drawn_simplified is not None
            or self.renderer.analyses_ready()
            or self.renderer.uploads_pending()
        )

    def _render_signature(self) -> tuple:
        o = self.options
        return (
            S.scene_signature(self.scene),
            self.view_camera,
            o.split,
            o.divider if o.split else None,
            o.uber,
            o.term,
            self.renderer.specialise,  # each object's variant or the scene's (viewer/renderer/variants.py)
            self.reloader.generation,
            self.reloader.file_version,
            self.playground.key(self.input.drag_at()),
        )

    def frame(self) -> bool:
        """Draw one frame (poll, panel, 3D view if it changed, present, swap). False if the
        window is minimised (a 0x0 framebuffer): nothing is drawn then."""
        start = time.perf_counter()
        self.poll()
        self.loader.continue_upload()  # the loaded scene's meshes, then analysed uploads: one step
        self.clock.dirty = False
        width, height = self.area.view_size
        if width <= 0 or height <= 0:
            return False
        if self.panel is not None:
            self.panel.build(build_status(self), visible=self.area.ui_visible)
        self.controls.refresh()
        signature = self._render_signature()
        scene, camera, options = self.scene, self.view_camera, self.options
        stale = self.view.stale((width, height)) or self.renderer.analyses_ready()
        if signature != self.signature or options.continuous or stale:
            dragging = self.input.drag is not None  # while the camera moves, big meshes as their stand-ins
            self.view.render_window_view(scene, camera, options, self.timer, self.messages.say, dragging=dragging)
            self.picking.report = None  # recomputed for the scene drawn
            self.signature = signature
        elif self.timer.collect():  # the view is still: its last draw's GPU time, shown next frame
            self.clock.dirty = True
        self.screenshots.take_deferred()  # the view just drawn is the loaded file's
        self.errors.update(options.error_view, signature, options.error_scale, lambda key: error_job_for(self, key))
        self.picking.update_report()
        self.screen.present(scene, camera, self.errors.heat_texture(options.error_view, self.signature))
        if self.panel is not None:
            self.panel.render()
        self.window.swap_buffers()
        self.clock.drawn(start, self.timer.last_ms)
        self.editor.commit_edits()
        self._update_title()
        self.screen.check_gl_errors()
        self.after_frame()
        return True

    def after_frame(self) -> None:
        """The end of every frame; the first one's is followed by the work deferred past it: the
        uber shader (the fallback of a broken edit) and a panel made after the first frame."""
        if self.clock.frames != 1:
            return
        self.reloader.warm_fallback(derive_features(self.scene, uber=True))
        if self.panels.open_if_due():
            self.clock.dirty = True

    def labels(self) -> list[tuple[float, float, tuple, str]]:
        """(x, y, rgba, text) in window coordinates for the panel to draw over the 3D view."""
        shown = self.screen.labels(self.scene, self.view_camera)
        if self.options.error_view and not self.area.ui_visible and not self.errors.shows(self.signature):
            job = self.errors.job
            shown += overlays.error_view_wait(
                self.area.layout, job.progress if job is not None and not job.done else None
            )
        return shown

    # -- error vs reference ---------------------------------------------------------------

    def wait_for_error_view(self, timeout: float = 60.0) -> bool:
        """Draw frames until the error view shows the current view's result (scripts, tests)."""
        return self.errors.wait_until_shown(self.frame, lambda: self.signature, timeout)

    # -- the loop --------------------------------------------------------------------------

    def prewarm(self) -> bool:
        return self.document.placeholder is None and self.prewarmer.step(  # a placeholder's variants are not the file's
            self.scene,
            self.view_camera.at((1, 1)),
            self.options,
            self.view.samples_for(self.scene, self.area.view_size),
            picked=self.picking.hit.object_index if self.picking.hit is not None else None,
            state=self.signature,
        )

    def run(self) -> None:
        """The event loop: draw when something changed (input, or an event posted from the
        background), else sleep in the window's event wait until one comes or a poll is due."""
        window = self.window
        while not self.quit_requested:
            if self.answer_close_button():
                continue
            if self.needs_frame():
                window.poll_events()
            else:
                window.wait_events(self.POLL_INTERVAL_S)
            if self.poll() or self.needs_frame():
                self.frame()
            elif self.prewarmer.may_run(self.clock.last_input):
                self.prewarm()

    def release(self) -> None:
        self.events.wake = lambda: None  # a job finishing after this must not touch the window
        self.errors.cancel()
        self.panels.shutdown()
        self.view.release()
        self.prewarmer.release()
        for part in (self.timer, self.screen, self.renderer):
            part.release()
