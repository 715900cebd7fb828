"""The viewer's logic: input handlers, the frame, hot reload, screenshots, background work.

:class:`App` knows nothing about where its events come from: the glfw callbacks in
:mod:`viewer.app.window` forward to ``on_mouse_button``, ``on_cursor_pos``, ``on_scroll``,
``on_key``, ``on_char``, ``on_drop``, ``on_framebuffer_size``, ``on_window_size`` and
``on_focus``, and tests call the same methods. ``frame()`` draws one frame.

Drawing: the 3D view goes into a float32 target with :class:`~viewer.renderer.Renderer`
(re-rendered only when something that changes it changed), then a present pass shows
it as sRGB, then the light markers and vectors, then the imgui panel.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from ..errors import OutputError, ShaderError, ViewerError
from ..features import derive_features
from ..imageio import write_npy, write_png
from ..lod import StandIns, moving_scene
from ..renderer import Renderer
from ..scene import Material, Scene, SceneObject, load_scene
from ..watch import FileWatcher
from . import state as S
from .camera import OrbitCamera, scene_bounds
from .errorview import ErrorJob, heat_colors
from .gpu import GpuTimer, LineOverlay, Presenter, ViewTarget
from .picking import pick, surface_report
from .reload import ShaderReloader

# glfw's codes (the window layer is glfw; the numbers are stable across versions).
PRESS, RELEASE = 1, 0
MOUSE_LEFT, MOUSE_RIGHT, MOUSE_MIDDLE = 0, 1, 2
MOD_SHIFT, MOD_CONTROL = 0x1, 0x2
KEY_ESCAPE, KEY_TAB, KEY_F1, KEY_F5, KEY_F12 = 256, 258, 290, 294, 301
KEY_EQUAL, KEY_MINUS, KEY_KP_ADD, KEY_KP_SUBTRACT = 61, 45, 334, 333

CLICK_SLOP_PIXELS = 4          # a press and release closer than this is a click, not a drag
DIVIDER_GRAB_PIXELS = 6        # how near the split divider a press grabs it
REDRAW_AFTER_INPUT_S = 0.25    # imgui animates hover and active states for a moment after input
ERROR_VIEW_SETTLE_S = 0.25     # the reference waits until the view is still this long
# Warming a variant blocks the loop for the driver's first-draw compile (~0.1-0.3 s on
# llvmpipe), so it waits for a still user and for a pause in shader edits.
PREWARM_AFTER_INPUT_S = 1.0
PREWARM_AFTER_RELOAD_S = 5.0
MAX_VIEW_BYTES = 1 << 30       # the window target (plus MSAA) stays under 1 GiB: fewer samples if needed

# Shortcuts (key, modifiers, what it does): the help overlay lists exactly these.
SHORTCUTS = (
    ("H / F1", "help: this list"),
    ("Tab", "show / hide the panel"),
    ("P / B", "Phong / Blinn-Phong specular"),
    ("G", "Gouraud / per-fragment shading"),
    ("V", "split view: Phong | Blinn (drag the divider)"),
    ("N", "vector overlay: click a surface point for n, l, v, r, h"),
    ("E", "error vs reference heat map"),
    ("U", "uber shader (all features)"),
    ("M", "light markers"),
    ("1 .. 9", "light 1..9 on / off"),
    ("R / F", "reset view / fit to objects"),
    ("+ / -", "zoom"),
    ("S / F12", "screenshot: PNG + float .npy"),
    ("F5", "reload shaders now"),
    ("C", "continuous redraw (for FPS)"),
    ("Esc", "close help; Ctrl+Q quits"),
    ("left drag", "orbit the camera about the target"),
    ("right drag", "pan (also middle drag, Shift+left drag)"),
    ("wheel", "zoom"),
    ("Ctrl+click", "pick a surface point for the vector overlay"),
    ("drop a file", "a .toml loads as the scene, a mesh replaces the objects"),
)


@dataclass
class Message:
    at: float
    level: str   # "info" | "error"
    text: str


@dataclass
class _Drag:
    kind: str              # "orbit" | "pan" | "divider"
    button: int
    start: tuple[float, float]
    last: tuple[float, float]
    pick: bool = False     # a click (no motion past CLICK_SLOP_PIXELS) picks a surface point


class _LoadJob:
    """A scene or mesh read in a thread (trimesh can take seconds); applied by the frame loop."""

    def __init__(self, kind: str, path: str, keep_camera_if_same=None):
        self.kind, self.path, self.keep_camera_if_same = kind, path, keep_camera_if_same
        self.result = None
        self.error: str | None = None
        self.stage, self.fraction = "reading", 0.0  # the mesh load's progress (the panel's bar)
        self.done = threading.Event()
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
                from ..meshes import load_mesh

                self.result = load_mesh(os.path.abspath(self.path), ".", True, where=self.path)
            else:
                self.result = load_scene(self.path)
        except ViewerError as exc:
            self.error = str(exc)
        except Exception as exc:  # an unexpected reader failure is still just a message
            self.error = f"{self.path}: {type(exc).__name__}: {exc}"
        finally:
            self.done.set()


def srgb_display(linear) -> tuple[float, float, float]:
    """The 8-bit display value (0..1) of a linear colour, as the present pass shows it."""
    from ..imageio import srgb_encode

    return tuple(float(c) / 255.0 for c in srgb_encode(np.asarray(linear, dtype=np.float64)))


class App:
    """The interactive viewer on an open window (see :mod:`viewer.app.window`)."""

    def __init__(self, window, scene: Scene, scene_path: str | None = None, shader_dir: str | None = None,
                 log=None, with_panel: bool = True):
        self.window = window
        self.ctx = window.ctx
        self.log = log if log is not None else sys.stderr
        self.scene = scene
        self.scene_path = os.path.abspath(scene_path) if scene_path else None
        self.options = S.ViewOptions()
        self.orbit = OrbitCamera(scene.camera)
        self.renderer = Renderer(self.ctx, shader_dir)
        self.renderer.background_analyses = True  # a big mesh draws at once, analysed later
        # Simplified stand-ins of big meshes for frames drawn while the camera moves; the
        # status names them while they are drawn (drawn_simplified).
        self.stand_ins = StandIns()
        self.drawn_simplified: str | None = None
        self._drawn_camera = None
        self.reloader = ShaderReloader(self.renderer, log=self.log)
        self.presenter = Presenter(self.ctx)
        self.lines = LineOverlay(self.ctx)
        self.timer = GpuTimer(self.ctx)
        self.max_texture = int(self.ctx.info.get("GL_MAX_TEXTURE_SIZE", 8192))
        self.max_samples = int(self.ctx.info.get("GL_MAX_SAMPLES", 1))
        self.framebuffer_size = tuple(window.framebuffer_size())
        self.window_size = tuple(window.window_size())
        self.target: ViewTarget | None = None
        self.messages: deque[Message] = deque(maxlen=12)
        self.controls = S.scene_controls(self.scene, self.options)
        self._controls_shape = self._shape()
        self.cursor = (0.0, 0.0)
        self.drag: _Drag | None = None
        self.frames = 0
        self.frame_times: deque[float] = deque(maxlen=120)   # perf_counter at each drawn frame
        self.cpu_ms: float | None = None
        self.view_renders = 0                                # how often the 3D view was drawn
        self.drawn_features = []                             # features of the last 3D draw
        self.drawn_generation = -1                           # reloader generation of the last 3D draw
        self.last_draw_at = 0.0                              # perf_counter after the last 3D draw
        self.last_screenshot: tuple[str, str] | None = None
        self.pick_hit = None
        self.pick_report = None
        self.error_job: ErrorJob | None = None
        self.error_result = None                             # (signature, ErrorStats) shown
        self._error_wanted_since = None
        self.error_settle_s = ERROR_VIEW_SETTLE_S
        self.load_job: _LoadJob | None = None
        self.scene_watcher = FileWatcher([self.scene_path] if self.scene_path else [])
        self._signature = None
        self._dirty = True
        self._redraw_until = 0.0
        self._last_gl_error = None
        self.quit_requested = False
        self._last_input = time.perf_counter()
        self._warm_target: ViewTarget | None = None
        self._warmed: dict = {}                # defines -> (features, program) drawn once off screen
        self.reloader.warm_fallback(derive_features(self.scene, uber=True))
        self.panel = None
        if with_panel:
            from .panel import Panel

            self.panel = Panel(self, window.handle)

    # -- small helpers --------------------------------------------------------------

    def message(self, text: str, level: str = "info") -> None:
        self.messages.append(Message(time.time(), level, text))
        if level == "error":
            print(f"error: {text}", file=self.log)
        self._dirty = True

    def _shape(self) -> tuple:
        return (len(self.scene.objects), len(self.scene.lights), id(self.scene))

    @property
    def camera(self):
        return self.orbit.camera

    @property
    def view_rect(self) -> tuple[int, int, int, int]:
        """(x0, y0, width, height) of the 3D view in framebuffer pixels: right of the panel
        when the window is wide enough for both, else the whole framebuffer (the panel
        floats over it). Within the GL's texture size limit."""
        from .panel import PANEL_WIDTH

        fw, fh = self.framebuffer_size
        ww, _ = self.window_size
        x0 = 0
        if self.panel is not None and self.options.panel and ww >= 2 * PANEL_WIDTH:
            x0 = int(round(PANEL_WIDTH * fw / ww))
        return (x0, 0, max(0, min(fw - x0, self.max_texture)), max(0, min(fh, self.max_texture)))

    @property
    def view_size(self) -> tuple[int, int]:
        return self.view_rect[2:]

    def _scale(self) -> tuple[float, float]:
        """Framebuffer pixels per window unit (2 on a high-DPI screen at 200%)."""
        (fw, fh), (ww, wh) = self.framebuffer_size, self.window_size
        return (fw / ww if ww else 1.0, fh / wh if wh else 1.0)

    def to_pixels(self, x: float, y: float) -> tuple[float, float]:
        """Window coordinates (the cursor's) -> 3D view pixels, from the view's top-left corner."""
        sx, sy = self._scale()
        return (x * sx - self.view_rect[0], y * sy)

    def features(self, specular: str | None = None):
        return derive_features(self.scene, specular=specular, uber=self.options.uber)

    def control(self, key: str) -> S.Control:
        self._refresh_controls()
        for c in self.controls:
            if c.key == key:
                return c
        raise KeyError(key)

    def set_control(self, key: str, value) -> bool:
        """Apply ``value`` to the control ``key``; False (and a message) if it was refused."""
        try:
            self.control(key).set(value)
        except ValueError as exc:
            self.message(str(exc), "error")
            return False
        self._dirty = True
        return True

    def _refresh_controls(self) -> None:
        if self._shape() != self._controls_shape:
            self.controls = S.scene_controls(self.scene, self.options)
            self._controls_shape = self._shape()

    def wake(self, seconds: float = REDRAW_AFTER_INPUT_S) -> None:
        self._dirty = True
        self._last_input = time.perf_counter()
        self._redraw_until = max(self._redraw_until, self._last_input + seconds)

    # -- input handlers (glfw callbacks forward here) ----------------------------------

    def _ui_wants_mouse(self) -> bool:
        return self.panel is not None and self.options.panel and self.panel.want_mouse

    def _ui_wants_keyboard(self) -> bool:
        return self.panel is not None and self.options.panel and self.panel.want_keyboard

    def on_cursor_pos(self, x: float, y: float) -> None:
        self.wake()
        self.cursor = (x, y)
        if self.panel is not None:
            self.panel.mouse_pos(x, y)
        drag = self.drag
        if drag is None:
            return
        if drag.pick:
            if math.hypot(x - drag.start[0], y - drag.start[1]) <= CLICK_SLOP_PIXELS:
                return  # still a click
            drag.pick = False
        px, py = self.to_pixels(x, y)
        lx, ly = self.to_pixels(*drag.last)
        dx, dy = px - lx, py - ly
        drag.last = (x, y)
        if drag.kind == "orbit":
            self.orbit.orbit(dx, dy)
        elif drag.kind == "pan":
            self.orbit.pan(dx, dy, self.view_size[1])
        elif drag.kind == "divider":
            self.options.divider = float(np.clip(px / max(self.view_size[0], 1), 0.0, 1.0))

    def on_mouse_button(self, button: int, action: int, mods: int = 0) -> None:
        """Left drag orbits, right / middle / Shift+left drag pans, a drag on the split
        divider moves it; Ctrl+click (or any click with the vector overlay on) picks."""
        self.wake()
        if self.panel is not None:
            self.panel.mouse_button(button, action == PRESS)
        if action == PRESS:
            if self.drag is not None or self._ui_wants_mouse():
                return
            x, y = self.cursor
            left = button == MOUSE_LEFT and not (mods & MOD_SHIFT)
            kind = "orbit" if left else "pan"
            if left and self.options.split:
                px, _ = self.to_pixels(x, y)
                if abs(px - self.options.divider * self.view_size[0]) <= DIVIDER_GRAB_PIXELS:
                    kind = "divider"
            pick_on_click = kind == "orbit" and bool(mods & MOD_CONTROL or self.options.vectors)
            self.drag = _Drag(kind, button, (x, y), (x, y), pick=pick_on_click)
        elif action == RELEASE and self.drag is not None and button == self.drag.button:
            drag, self.drag = self.drag, None
            if drag.pick:
                self.pick_at(*self.to_pixels(*drag.start))

    def on_scroll(self, dx: float, dy: float) -> None:
        self.wake()
        if self.panel is not None:
            self.panel.scroll(dx, dy)
        if not self._ui_wants_mouse():
            self.orbit.zoom(dy)

    def on_focus(self, focused: bool) -> None:
        """Losing focus mid-drag ends the drag: the release may never come."""
        self.wake()
        if self.panel is not None:
            self.panel.focus(focused)
        if not focused:
            self.drag = None

    def on_char(self, codepoint: int) -> None:
        self.wake()
        if self.panel is not None:
            self.panel.char(codepoint)

    def on_key(self, key: int, scancode: int = 0, action: int = PRESS, mods: int = 0) -> None:
        self.wake()
        if self.panel is not None:
            self.panel.key(key, scancode, action, mods)
        if action != PRESS or self._ui_wants_keyboard():
            return
        o = self.options
        ch = chr(key) if 32 <= key < 127 else ""
        if ch == "Q" and mods & MOD_CONTROL:
            self.quit_requested = True
        elif key == KEY_ESCAPE:
            o.help = False
        elif ch == "H" or key == KEY_F1:
            o.help = not o.help
        elif key == KEY_TAB:
            o.panel = not o.panel
        elif ch == "P":
            self.set_control("render.specular", "phong")
        elif ch == "B":
            self.set_control("render.specular", "blinn")
        elif ch == "G":
            self.set_control("render.shading", "vertex" if self.scene.render.shading == "fragment" else "fragment")
        elif ch == "V":
            o.split = not o.split
        elif ch == "N":
            o.vectors = not o.vectors
            if not o.vectors:
                self.pick_hit = self.pick_report = None
        elif ch == "E":
            o.error_view = not o.error_view
        elif ch == "U":
            o.uber = not o.uber
        elif ch == "M":
            o.markers = not o.markers
        elif ch == "C":
            o.continuous = not o.continuous
        elif ch == "R":
            self.orbit.reset()
        elif ch == "F":
            self.fit_view()
        elif ch == "S" or key == KEY_F12:
            self.screenshot()
        elif key == KEY_F5:
            self.reloader.reload(["(F5)"])
        elif key in (KEY_EQUAL, KEY_KP_ADD):
            self.orbit.zoom(1.0)
        elif key in (KEY_MINUS, KEY_KP_SUBTRACT):
            self.orbit.zoom(-1.0)
        elif "1" <= ch <= "9":
            index = int(ch) - 1
            if index < len(self.scene.lights):
                self.set_control(f"lights[{index}].enabled", not self.scene.lights[index].enabled)

    def on_drop(self, paths) -> None:
        """A file dropped on the window: a .toml loads as a scene, a mesh replaces the objects."""
        self.wake()
        for path in paths:
            self.load(path)
            break

    def on_framebuffer_size(self, width: int, height: int) -> None:
        self.framebuffer_size = (max(0, int(width)), max(0, int(height)))
        self.wake()

    def on_window_size(self, width: int, height: int) -> None:
        self.window_size = (max(0, int(width)), max(0, int(height)))
        self.wake()

    # -- actions --------------------------------------------------------------------

    def fit_view(self) -> None:
        center, radius = scene_bounds(self.scene)
        w, h = self.view_size
        self.orbit.fit(center, radius, w / h if w and h else 1.0)

    def add_light(self, kind: str = "point") -> None:
        center, radius = scene_bounds(self.scene)
        try:
            S.add_light(self.scene, kind, center, radius)
        except ValueError as exc:
            self.message(str(exc), "error")
        self._dirty = True

    def remove_light(self, index: int) -> None:
        try:
            S.remove_light(self.scene, index)
        except ValueError as exc:
            self.message(str(exc), "error")
        self.pick_report = None
        self._dirty = True

    def pick_at(self, px: float, py: float) -> bool:
        """Pick the surface point under view pixel (px, py): the vector overlay shows it."""
        w, h = self.view_size
        if not w or not h:
            return False
        self.pick_hit = pick(self.scene, self.camera, (w, h), (px, py))
        self.pick_report = None
        self._dirty = True
        if self.pick_hit is None:
            self.message("no surface under the cursor")
            return False
        self.options.vectors = True
        return True

    def load(self, path: str) -> None:
        """Load a scene (.toml) or a mesh file in the background; errors keep the current scene."""
        from ..meshes import MESH_SUFFIXES

        lower = path.lower()
        if lower.endswith(".toml"):
            self.load_job = _LoadJob("scene", path)
        elif lower.endswith(MESH_SUFFIXES):
            self.load_job = _LoadJob("mesh", path)
        else:
            self.message(f"{path}: not a scene (.toml) or a mesh ({' '.join(MESH_SUFFIXES)})", "error")
            return
        self.message(f"loading {os.path.basename(path)} ...")

    def wait_for_load(self, timeout: float = 30.0) -> None:
        """Block until a background load finished and apply it (scripts and tests)."""
        if self.load_job is not None:
            self.load_job.done.wait(timeout)
        self._apply_load()

    def _apply_load(self) -> None:
        job = self.load_job
        if job is None or not job.done.is_set():
            return
        self.load_job = None
        if job.error:
            self.message(job.error, "error")
            return
        if job.kind == "mesh":
            material = replace(self.scene.objects[0].material) if self.scene.objects else Material()
            new = self.scene.copy()
            new.objects = [SceneObject(mesh=job.path, material=material, geometry=job.result)]
            self._set_scene(new, None, fit=True)  # no longer the scene file's: stop watching it
            self.message(f"mesh {os.path.basename(job.path)}: {job.result.face_count} faces")
        else:
            keep_camera = job.keep_camera_if_same is not None and job.result.camera == job.keep_camera_if_same
            self._set_scene(job.result, job.path, keep_camera=keep_camera)
            self.message(f"scene {os.path.basename(job.path)} loaded")

    def _set_scene(self, scene: Scene, path: str | None, keep_camera: bool = False, fit: bool = False) -> None:
        self.scene = scene
        if path != self.scene_path:
            self.scene_path = os.path.abspath(path) if path else None
        self.scene_watcher.set_paths([self.scene_path] if self.scene_path else [])
        if not keep_camera:
            self.orbit.rehome(scene.camera)
        if fit:
            self.fit_view()
            self.orbit.home = replace(self.orbit.current)
        self.renderer.forget_meshes(keep=[o.geometry for o in scene.objects])
        self.pick_hit = self.pick_report = None
        self.error_result = None
        self._refresh_controls()
        self._dirty = True

    def _reload_scene_file(self) -> None:
        """The scene file changed on disk: load it again; a failure keeps the current scene."""
        if self.load_job is None:
            self.load_job = _LoadJob("scene", self.scene_path, keep_camera_if_same=self.scene.camera)

    # -- screenshots ----------------------------------------------------------------

    def view_image(self) -> np.ndarray:
        """The current 3D view as rendered: (H, W, 4) float32 linear L_e, row 0 = top."""
        if self.target is None or self.target.size != self.view_size or self.drawn_simplified:
            self._render_view(exact=True)  # screenshots always see the exact meshes
        return self.target.read()

    def render_image(self, size: tuple[int, int]) -> np.ndarray:
        """The current view rendered off screen at ``size`` with the same renderer and state."""
        samples = self._samples_for(size)
        target = ViewTarget(self.ctx, size, samples)
        try:
            self._draw_view(target, tuple(size), record=False)
            return target.read()
        finally:
            target.release()

    def _next_screenshot_stem(self) -> str:
        directory = self.options.screenshot_dir or "."
        stamp = time.strftime("%Y%m%d-%H%M%S")
        for n in range(1000):
            stem = os.path.join(directory, f"screenshot-{stamp}-{n:03d}")
            if not os.path.exists(stem + ".png") and not os.path.exists(stem + ".npy"):
                return stem
        return os.path.join(directory, f"screenshot-{stamp}-{time.time_ns()}")

    def screenshot(self, stem: str | None = None, size: tuple[int, int] | None = None) -> tuple[str, str] | None:
        """Write the view as ``stem.png`` (sRGB of clamp(L_e, 0, 1)) and ``stem.npy`` (float32
        as rendered), each atomically. ``size`` None: the panel's choice (window or chosen size)."""
        if size is None and not self.options.screenshot_at_window_size:
            size = tuple(self.options.screenshot_size)
        try:
            if size is None or tuple(size) == self.view_size:
                if not all(self.view_size):
                    raise OutputError("the window is minimised: nothing to take a screenshot of")
                image = self.view_image()
            else:
                w, h = (int(s) for s in size)
                if not (1 <= w <= self.max_texture and 1 <= h <= self.max_texture):
                    raise OutputError(f"screenshot size {w}x{h}: each side must be 1 to {self.max_texture}")
                image = self.render_image((w, h))
            stem = stem or self._next_screenshot_stem()
            png, npy = stem + ".png", stem + ".npy"
            write_png(png, image)
            write_npy(npy, image)
        except ViewerError as exc:
            self.message(str(exc), "error")
            return None
        self.last_screenshot = (png, npy)
        self.message(f"screenshot {png} ({image.shape[1]}x{image.shape[0]}) + .npy")
        return png, npy

    # -- the frame ------------------------------------------------------------------

    def poll(self) -> bool:
        """Background work that needs no drawing: file watchers, finished jobs. True if the
        picture must be redrawn."""
        changed = False
        try:
            if self.reloader.poll():
                changed = True
        except Exception as exc:  # a watcher must never take the viewer down
            self.message(f"shader reload failed: {type(exc).__name__}: {exc}", "error")
        if self.scene_path and self.scene_watcher.poll():
            self._reload_scene_file()
        if self.load_job is not None and self.load_job.done.is_set():
            self._apply_load()
            changed = True
        if self.error_job is not None and (self.error_job.done or self.options.error_view):
            changed = True  # progress bar or a finished result
        if changed:
            self._dirty = True
        return changed

    def needs_frame(self) -> bool:
        return (self._dirty or self.options.continuous or time.perf_counter() < self._redraw_until
                or self.drag is not None or (self.error_job is not None and not self.error_job.done)
                or self.load_job is not None or self.drawn_simplified is not None
                or self.renderer.analyses_ready())

    def _render_signature(self) -> tuple:
        o = self.options
        return (S.scene_signature(self.scene), self.camera, self.view_size, o.split, o.divider if o.split else None,
                o.uber, self.reloader.generation, self.reloader.file_version)

    def _samples_for(self, size) -> int:
        samples = max(1, min(self.scene.render.samples, self.max_samples))
        while samples > 1 and size[0] * size[1] * 16 * (samples + 1) > MAX_VIEW_BYTES:
            samples //= 2
        return samples

    def _halves(self, width: int) -> list[tuple[str, int, int]]:
        """(specular model, first column, columns) of each part of the view."""
        if self.options.split:
            left = int(round(self.options.divider * width))
            return [("phong", 0, left), ("blinn", left, width - left)]
        return [(self.scene.render.specular, 0, width)]

    def _draw_view(self, target: ViewTarget, size: tuple[int, int], record: bool = True, scene=None) -> None:
        """Draw the scene (both halves in split view) into ``target``; ``scene``: what to draw
        instead of the app's scene (the stand-ins while moving)."""
        scene = scene or self.scene
        target.begin(self.scene.render.background)
        width, height = size
        halves = self._halves(width)
        requested, drawn = [], []
        for specular, x, w in halves:
            if w <= 0:
                continue
            want = self.features(specular)
            requested.append(want)
            use = self.reloader.resolve(want, derive_features(self.scene, specular=specular, uber=True))
            if use is None:
                continue  # nothing compiles: the panel shows why
            drawn.append(use)
            if len(halves) > 1:
                self.ctx.scissor = (x, 0, w, height)
            try:
                self.renderer.draw(scene, size, use, self.camera, flip_y=True)
            except (ShaderError, ValueError, KeyError) as exc:
                self.message(f"cannot draw with this program: {exc}", "error")
            except Exception as exc:  # moderngl.Error (e.g. a shader with no inputs left)
                self.message(f"cannot draw with this program: {type(exc).__name__}: {exc}", "error")
            finally:
                self.ctx.scissor = None
        target.finish()
        if record:
            self.reloader.set_in_use(requested)
            self.drawn_features = drawn

    def _render_view(self, exact: bool = False) -> None:
        """Draw the window's view; while the camera moves (a drag, or a camera other than the
        last frame's) big meshes are drawn as their stand-ins, unless ``exact``."""
        camera = self.camera
        moving = not exact and (self.drag is not None or camera != self._drawn_camera)
        scene, self.drawn_simplified = moving_scene(self.scene, self.stand_ins) if moving else (self.scene, None)
        self._drawn_camera = camera
        size = self.view_size
        samples = self._samples_for(size)
        if self.target is None or self.target.size != size or self.target.samples != samples:
            if self.target is not None:
                self.target.release()
            self.target = ViewTarget(self.ctx, size, samples)
        with self.timer:
            self._draw_view(self.target, size, scene=scene)
        self.view_renders += 1
        self.drawn_generation = self.reloader.generation
        self.pick_report = None

    def frame(self) -> bool:
        """Draw one frame (poll, panel, 3D view if it changed, present, swap). False if the
        window is minimised (a 0x0 framebuffer): nothing is drawn then."""
        start = time.perf_counter()
        self.poll()
        self._dirty = False
        width, height = self.view_size
        if width <= 0 or height <= 0:
            return False
        if self.panel is not None:
            self.panel.build(visible=self.options.panel)
        self._refresh_controls()
        signature = self._render_signature()
        if (signature != self._signature or self.options.continuous or self.target is None
                or self.target.size != (width, height) or self.drawn_simplified is not None
                or self.renderer.analyses_ready()):
            self._render_view()
            self._signature = signature
        self._update_error_view(signature)
        if self.pick_hit is not None and self.pick_report is None:
            try:
                self.pick_report = surface_report(self.scene, self.camera, self.pick_hit, self.features())
            except (IndexError, ValueError):
                self.pick_hit = None  # the picked object went away
        self._present()
        self.window.swap_buffers()
        self.last_draw_at = time.perf_counter()
        self.frames += 1
        self.frame_times.append(self.last_draw_at)
        self.cpu_ms = (self.last_draw_at - start) * 1e3
        self._check_gl_errors()
        return True

    def _present(self) -> None:
        ctx = self.ctx
        screen = ctx.screen
        screen.use()
        ctx.scissor = None
        x0, y0, width, height = self.view_rect
        if x0 > 0:
            bg = self.scene.render.background
            ctx.viewport = (0, 0, *self.framebuffer_size)
            screen.clear(*srgb_display(bg), 1.0)
        ctx.viewport = (x0, y0, width, height)
        heat = self._heat_texture()
        self.presenter.draw(heat if heat is not None else self.target.color, mode=1 if heat is not None else 0)
        segments = self.overlay_segments()
        if len(segments):
            aspect = self.view_size[0] / self.view_size[1]
            mvp = self.camera.projection_matrix(aspect) @ self.camera.view_matrix()
            self.lines.draw(segments, mvp)
        if self.options.split:
            x = 2.0 * self.options.divider - 1.0
            self.lines.draw(np.array([[x, -1, 0, 1, 1, 1, 0.8], [x, 1, 0, 1, 1, 1, 0.8]], dtype="f4"), np.eye(4))
        if self.panel is not None:
            self.panel.render()

    def _check_gl_errors(self) -> None:
        for _ in range(8):
            error = self.ctx.error
            if error == "GL_NO_ERROR":
                return
            if error != self._last_gl_error:
                self.message(f"OpenGL reported {error}", "error")
                self._last_gl_error = error

    # -- overlays ----------------------------------------------------------------------

    def overlay_segments(self) -> np.ndarray:
        """(N, 7) line vertices in world space: light markers and the picked point's vectors."""
        center, radius = scene_bounds(self.scene)
        out = []
        if self.options.markers:
            for light in self.scene.lights:
                rgb = np.clip(np.asarray(light.color) / max(max(light.color), 1e-9), 0, 1) if light.enabled else (0.4,) * 3
                alpha = 1.0 if light.enabled else 0.5
                if light.type == "point":
                    p = np.asarray(light.position)
                    size = 0.08 * radius
                    for axis in np.eye(3):
                        out += [(*(p - size * axis), *rgb, alpha), (*(p + size * axis), *rgb, alpha)]
                else:
                    d = np.asarray(light.direction) / np.linalg.norm(light.direction)
                    start = center - d * radius * 1.8
                    end = center - d * radius * 1.1
                    side = np.cross(d, [0, 1, 0] if abs(d[1]) < 0.9 else [1, 0, 0])
                    side = side / np.linalg.norm(side) * radius * 0.08
                    back = end - d * radius * 0.15
                    out += [(*start, *rgb, alpha), (*end, *rgb, alpha), (*end, *rgb, alpha), (*(back + side), *rgb, alpha),
                            (*end, *rgb, alpha), (*(back - side), *rgb, alpha)]
        report = self.pick_report
        if report is not None:
            p = report.hit.point
            length = 0.35 * radius
            for vector, rgb in self.report_vectors(report):
                end = p + length * report.world(vector)
                out += [(*p, *rgb, 1.0), (*end, *rgb, 1.0)]
        return np.array(out, dtype=np.float64).reshape(-1, 7)  # LineOverlay rounds relative to their mean

    VECTOR_COLOURS = {"n": (1.0, 1.0, 1.0), "l": (1.0, 0.85, 0.2), "v": (0.3, 0.9, 1.0), "r": (1.0, 0.35, 0.8),
                      "h": (0.4, 1.0, 0.4)}

    def report_vectors(self, report):
        """(view-space vector, colour) of n, v and each light's l, r (Phong) or h (Blinn)."""
        c = self.VECTOR_COLOURS
        vectors = [(report.n, c["n"]), (report.v, c["v"])]
        for terms in report.lights:
            vectors += [(terms.l, c["l"]), (terms.r, c["r"]), (terms.h, c["h"])]
        return vectors

    def project(self, world_point) -> tuple[float, float] | None:
        """Window coordinates of a world point (for labels), or None behind the eye."""
        w, h = self.view_size
        if not w or not h:
            return None
        clip = self.camera.projection_matrix(w / h) @ self.camera.view_matrix() @ np.append(world_point, 1.0)
        if clip[3] <= 1e-9:
            return None
        ndc = clip[:3] / clip[3]
        sx, sy = self._scale()
        return ((self.view_rect[0] + (ndc[0] * 0.5 + 0.5) * w) / sx, (0.5 - ndc[1] * 0.5) * h / sy)

    def labels(self) -> list[tuple[float, float, tuple, str]]:
        """(x, y, rgba, text) in window coordinates for the panel to draw over the scene."""
        out = []
        center, radius = scene_bounds(self.scene)
        if self.options.markers:
            for j, light in enumerate(self.scene.lights):
                if light.type == "point":
                    at = np.asarray(light.position)
                else:
                    at = center - np.asarray(light.direction) / np.linalg.norm(light.direction) * radius * 1.8
                xy = self.project(at)
                if xy:
                    out.append((xy[0] + 4, xy[1] - 14, (1, 1, 1, 0.9 if light.enabled else 0.5), f"L{j + 1}"))
        report = self.pick_report
        if report is not None:
            names = ["n", "v"] + [f"{s}{t.index + 1}" for t in report.lights for s in "lrh"]
            for (vector, rgb), name in zip(self.report_vectors(report), names):
                xy = self.project(report.hit.point + 0.37 * radius * report.world(vector))
                if xy:
                    out.append((xy[0], xy[1], (*rgb, 1.0), name))
        if self.options.split:
            sx, _ = self._scale()
            x = (self.view_rect[0] + self.options.divider * self.view_size[0]) / sx
            out += [(x - 52, 8, (1, 1, 1, 1), "Phong"), (x + 10, 8, (1, 1, 1, 1), "Blinn")]
        return out

    # -- error vs reference ---------------------------------------------------------------

    def _error_size(self) -> tuple[int, int]:
        scale = max(1, int(self.options.error_scale))
        w, h = self.view_size
        return (max(1, w // scale), max(1, h // scale))

    def _update_error_view(self, signature) -> None:
        if not self.options.error_view:
            if self.error_job is not None:
                self.error_job.cancel()
                self.error_job = None
            self._error_wanted_since = None
            return
        key = (signature, self.options.error_scale)
        if self.error_result is not None and self.error_result[0] == key:
            return
        job = self.error_job
        if job is not None:
            if job.signature != key:
                job.cancel()
                self.error_job = None
            elif job.done:
                self.error_job = None
                if job.error:
                    self.message(f"reference: {job.error}", "error")
                    self.error_result = (key, None)
                elif job.result is not None:
                    self.error_result = (key, job.result)
                    self.presenter.set_heat(heat_colors(job.result.error))
                return
            else:
                return
        now = time.perf_counter()
        if self._error_wanted_since is None or self._error_wanted_since[0] != key:
            self._error_wanted_since = (key, now)
        if now - self._error_wanted_since[1] < self.error_settle_s:
            return  # still moving: start when the view has settled
        size = self._error_size()
        gpu = self.view_image() if size == self.view_size else self.render_image(size)
        columns = [(self.features(specular), x, w) for specular, x, w in self._halves(size[0]) if w > 0]
        self.error_job = ErrorJob(self.scene, self.camera, columns, gpu, signature=key).start()

    def _heat_texture(self):
        if not self.options.error_view or self.error_result is None or self.error_result[1] is None:
            return None
        if self.error_result[0][0] != self._signature:
            return None  # stale: the view changed since; show the live picture meanwhile
        return self.presenter.heat

    def wait_for_error_view(self, timeout: float = 60.0) -> bool:
        """Draw frames until the error view shows the current view's result (scripts, tests)."""
        deadline = time.perf_counter() + timeout
        while time.perf_counter() < deadline:
            self.frame()
            if self.error_result is not None and self.error_result[0][0] == self._signature:
                return True
            if self.error_job is not None:
                self.error_job.wait(min(0.05, max(0.0, deadline - time.perf_counter())))
        return False

    # -- warming shader variants ------------------------------------------------------------

    def likely_variants(self):
        """The variants one click away: the other specular model, the other shading mode, the
        uber shader. Switching to one of them from the panel should not wait for a compile."""
        r = self.scene.render
        other_specular = "phong" if r.specular == "blinn" else "blinn"
        other_shading = "vertex" if r.shading == "fragment" else "fragment"
        return [derive_features(self.scene, specular=other_specular, uber=self.options.uber),
                derive_features(self.scene, shading=other_shading, uber=self.options.uber),
                derive_features(self.scene, uber=True)]

    def prewarm(self) -> bool:
        """Compile one likely next variant and draw it once into a 1x1 target of the view's
        formats, so the driver's own first-draw work (llvmpipe JIT-compiles a program at its
        first draw: ~100 ms here) is done before the user asks for it. Returns True if it did
        some work. The run loop calls it only when idle."""
        if self.reloader.errors:
            return False
        cache = self.renderer.programs
        # forget warm-ups of programs since replaced (hot reload) or released
        self._warmed = {k: (f, p) for k, (f, p) in self._warmed.items() if cache.cached(f) is p}
        for features in self.likely_variants():
            key = tuple(features.defines().items())
            if key in self._warmed:
                continue
            try:
                program = cache.get(features)
            except ShaderError:
                continue
            samples = self._samples_for(self.view_size)
            if self._warm_target is None or self._warm_target.samples != samples:
                if self._warm_target is not None:
                    self._warm_target.release()
                self._warm_target = ViewTarget(self.ctx, (1, 1), samples)
            self._warm_target.begin(self.scene.render.background)
            try:
                self.renderer.draw(self.scene, (1, 1), features, self.camera, flip_y=True)
            except Exception:  # a variant that cannot draw is simply not warmed
                pass
            self._warm_target.finish()
            self._warmed[key] = (features, program)
            return True
        return False

    # -- the loop --------------------------------------------------------------------------

    POLL_INTERVAL_S = 0.005  # file checks while idle: bounds the hot-reload latency

    def run(self) -> None:
        """The event loop: draw when something changed, else sleep in the window's event wait."""
        window = self.window
        while not (window.should_close() or self.quit_requested):
            if self.needs_frame():
                window.poll_events()
            else:
                window.wait_events(self.POLL_INTERVAL_S)
            if self.needs_frame() or self.poll():
                self.frame()
            elif self._may_prewarm():
                self.prewarm()

    def _may_prewarm(self) -> bool:
        now = time.perf_counter()
        return now - self._last_input > PREWARM_AFTER_INPUT_S and now - self._last_reload() > PREWARM_AFTER_RELOAD_S

    def _last_reload(self) -> float:
        history = self.reloader.history
        return history[-1].at if history else 0.0

    def release(self) -> None:
        if self.error_job is not None:
            self.error_job.cancel()
        if self.panel is not None:
            self.panel.shutdown()
            self.panel = None
        for target in (self.target, self._warm_target):
            if target is not None:
                target.release()
        self.target = self._warm_target = None
        for part in (self.timer, self.lines, self.presenter, self.renderer):
            part.release()
