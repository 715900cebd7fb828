"""The glfw window: creates it (OpenGL 3.3 core), wraps its context for moderngl through
:func:`viewer.context.wrap_current_context`, and forwards every callback to the
:class:`~viewer.app.app.App` handlers. Nothing else lives here.
"""

from __future__ import annotations

import os

from ..errors import ContextError
from .ui.status import TITLE

DEFAULT_SIZE = (1280, 800)
MIN_SIZE = (640, 480)  # the smallest window the layout is made for


def import_glfw():
    """``import glfw``, naming the library its wheel bundles for this session (X11 or Wayland, as
    pyGLFW itself would pick) unless $PYGLFW_LIBRARY names one: otherwise pyGLFW runs a Python
    subprocess per libglfw it finds to read its version (40-90 ms of start-up here)."""
    import importlib.util
    import sys

    if "glfw" in sys.modules or os.environ.get("PYGLFW_LIBRARY") or not sys.platform.startswith("linux"):
        import glfw

        return glfw
    spec = importlib.util.find_spec("glfw")
    variant = os.environ.get("PYGLFW_LIBRARY_VARIANT", "").lower()
    if variant not in ("x11", "wayland"):
        variant = "wayland" if os.environ.get("XDG_SESSION_TYPE") == "wayland" else "x11"
    folders = spec.submodule_search_locations if spec is not None else None
    bundled = os.path.join(list(folders)[0], variant, "libglfw.so") if folders else ""
    if not os.path.isfile(bundled):
        import glfw

        return glfw
    os.environ["PYGLFW_LIBRARY"] = bundled
    try:
        import glfw
    finally:
        del os.environ["PYGLFW_LIBRARY"]  # child processes choose for themselves
    return glfw


class GlfwWindow:
    """A glfw window and its moderngl context. ``visible=False`` for tests and benchmarks."""

    def __init__(self, size=DEFAULT_SIZE, title: str = TITLE, visible: bool = True, position=None):
        glfw = import_glfw()
        from ..context import detach_current_egl, wrap_current_context

        self.glfw = glfw
        self._errors: list[str] = []
        glfw.set_error_callback(
            lambda code, text: self._errors.append(
                text.decode(errors="replace") if isinstance(text, bytes) else str(text)
            )
        )
        display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or "?"
        if not glfw.init():
            raise ContextError(
                f"cannot open a window on display {display} ({self._last_error()}); "
                "for headless images use: python -m viewer render SCENE -o OUT.png"
            )
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.SCALE_TO_MONITOR, True)  # high-DPI: a larger framebuffer
        glfw.window_hint(glfw.VISIBLE, bool(visible))
        glfw.window_hint(glfw.DEPTH_BITS, 0)  # the 3D view has its own depth buffer
        width, height = (int(s) for s in size)
        # before create_window: glfw makes the new context current to read its attributes
        self._reattach_egl = detach_current_egl()
        self.handle = glfw.create_window(width, height, title, None, None)
        if not self.handle:
            message = self._last_error()
            glfw.terminate()
            self._reattach_egl()
            raise ContextError(f"cannot create an OpenGL 3.3 core window ({message})")
        if position is not None:
            glfw.set_window_pos(self.handle, *position)
        if width >= MIN_SIZE[0] and height >= MIN_SIZE[1]:  # tests open smaller windows on purpose
            glfw.set_window_size_limits(self.handle, *MIN_SIZE, glfw.DONT_CARE, glfw.DONT_CARE)
        glfw.make_context_current(self.handle)
        glfw.swap_interval(1)
        try:
            self.ctx = wrap_current_context()
        except Exception:
            self.close()
            raise

    def _last_error(self) -> str:
        return self._errors[-1] if self._errors else "no reason given"

    # -- what the App uses -------------------------------------------------------------

    def framebuffer_size(self) -> tuple[int, int]:
        return tuple(self.glfw.get_framebuffer_size(self.handle))

    def window_size(self) -> tuple[int, int]:
        return tuple(self.glfw.get_window_size(self.handle))

    def swap_buffers(self) -> None:
        self.glfw.swap_buffers(self.handle)

    def poll_events(self) -> None:
        self.glfw.poll_events()

    def wait_events(self, timeout: float) -> None:
        self.glfw.wait_events_timeout(timeout)

    def post_empty_event(self) -> None:
        """Wake wait_events from any thread (background work finished)."""
        self.glfw.post_empty_event()

    def should_close(self) -> bool:
        return bool(self.glfw.window_should_close(self.handle))

    def set_should_close(self, value: bool) -> None:
        self.glfw.set_window_should_close(self.handle, bool(value))

    def set_title(self, title: str) -> None:
        """The app names the scene or mesh it shows (it changes with every load)."""
        self.glfw.set_window_title(self.handle, title)

    def title(self) -> str | None:
        getter = getattr(self.glfw, "get_window_title", None)  # glfw 3.4+
        return getter(self.handle) if getter is not None else None

    # -- wiring ----------------------------------------------------------------------------

    def attach(self, app) -> None:
        """Forward every glfw callback to ``app``'s handlers (and nothing else)."""
        glfw, h = self.glfw, self.handle
        glfw.set_cursor_pos_callback(h, lambda _w, x, y: app.input.on_cursor_pos(x, y))
        glfw.set_mouse_button_callback(
            h, lambda _w, button, action, mods: app.input.on_mouse_button(button, action, mods)
        )
        glfw.set_scroll_callback(h, lambda _w, dx, dy: app.input.on_scroll(dx, dy))
        glfw.set_key_callback(h, lambda _w, key, scancode, action, mods: app.input.on_key(key, scancode, action, mods))
        glfw.set_char_callback(h, lambda _w, codepoint: app.input.on_char(codepoint))
        glfw.set_drop_callback(h, lambda _w, paths: app.input.on_drop(list(paths)))
        glfw.set_framebuffer_size_callback(h, lambda _w, w, hh: app.area.on_framebuffer_size(w, hh))
        glfw.set_window_size_callback(h, lambda _w, w, hh: app.area.on_window_size(w, hh))
        glfw.set_window_focus_callback(h, lambda _w, focused: app.input.on_focus(bool(focused)))
        glfw.set_window_iconify_callback(h, lambda _w, iconified: app.clock.wake())
        glfw.set_window_refresh_callback(h, lambda _w: app.clock.wake())

    def close(self) -> None:
        glfw = self.glfw
        if getattr(self, "ctx", None) is not None:
            self.ctx.release()
            self.ctx = None
        if self.handle:
            glfw.make_context_current(None)
            glfw.destroy_window(self.handle)
            self.handle = None
        glfw.terminate()
        self._reattach_egl()


def run(scene_path=None, shader_dir=None, size=None, attach=None) -> int:
    """``python -m viewer view`` and ``viewer.show``: open the scene (default: the shipped
    default; or anything viewer.inputs.as_scene accepts) and loop until the window closes.
    A scene or mesh file opens the window at once and loads in the background
    (viewer/app/document/startup.py); what is cheap to check fails here, before any window opens."""
    from ..inputs import as_scene
    from ..io.scene_load import default_scene_path
    from .app import App
    from .document.startup import start_loading

    source = default_scene_path() if scene_path is None else scene_path
    started = start_loading(source)
    scene, job = started if started is not None else (as_scene(source), None)
    path = scene.path  # only a scene file is watched and saved to
    name = os.path.basename(os.fspath(source)) if isinstance(source, (str, os.PathLike)) else type(source).__name__
    window = GlfwWindow(size or DEFAULT_SIZE, title=f"{TITLE}: {name}")
    app = None
    try:
        app = App(window, scene, scene_path=path, shader_dir=shader_dir, panel_after_first_frame=True)
        if job is not None:
            app.loader.show_while_loading(job)
        window.attach(app)
        if attach is not None:
            attach(app)  # viewer.show(block=False): commands from the script (viewer/app/remote.py)
        app.run()
    finally:
        if app is not None:
            app.release()
        window.close()
    return 0
