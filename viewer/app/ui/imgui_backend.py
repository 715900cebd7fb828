"""imgui on the glfw window: its input from the glfw events the App forwards, its drawing by
imgui's own C++ OpenGL 3 renderer (``imgui.backends.opengl3_*``, built into imgui-bundle).

imgui-bundle's Python backend (``python_backends.glfw_backend``) draws through PyOpenGL,
whose import alone took 0.70 s of the viewer's start-up here (docs/viewer.md, "Start-up");
the C++ renderer is the same algorithm (the Python one is a port of it) with no import.
The key map and the per-frame display size and time are the Python backend's.
"""

from __future__ import annotations

GLSL_VERSION = "#version 330"  # GL 3.3 core and up, macOS's 4.1 core included


def _key_map(glfw, imgui) -> dict[int, object]:
    key = imgui.Key
    named = {
        "TAB": key.tab,
        "BACKSPACE": key.backspace,
        "ENTER": key.enter,
        "ESCAPE": key.escape,
        "INSERT": key.insert,
        "DELETE": key.delete,
        "SPACE": key.space,
        "LEFT": key.left_arrow,
        "RIGHT": key.right_arrow,
        "UP": key.up_arrow,
        "DOWN": key.down_arrow,
        "PAGE_UP": key.page_up,
        "PAGE_DOWN": key.page_down,
        "HOME": key.home,
        "END": key.end,
        "KP_ENTER": key.keypad_enter,
        "KP_DECIMAL": key.keypad_decimal,
        "KP_DIVIDE": key.keypad_divide,
        "KP_MULTIPLY": key.keypad_multiply,
        "KP_SUBTRACT": key.keypad_subtract,
        "KP_ADD": key.keypad_add,
        "KP_EQUAL": key.keypad_equal,
        "LEFT_CONTROL": key.left_ctrl,
        "RIGHT_CONTROL": key.right_ctrl,
        "LEFT_SHIFT": key.left_shift,
        "RIGHT_SHIFT": key.right_shift,
        "LEFT_ALT": key.left_alt,
        "RIGHT_ALT": key.right_alt,
        "LEFT_SUPER": key.left_super,
        "RIGHT_SUPER": key.right_super,
        "APOSTROPHE": key.apostrophe,
        "COMMA": key.comma,
        "MINUS": key.minus,
        "PERIOD": key.period,
        "SLASH": key.slash,
        "SEMICOLON": key.semicolon,
        "EQUAL": key.equal,
        "LEFT_BRACKET": key.left_bracket,
        "BACKSLASH": key.backslash,
        "RIGHT_BRACKET": key.right_bracket,
        "GRAVE_ACCENT": key.grave_accent,
        "CAPS_LOCK": key.caps_lock,
        "SCROLL_LOCK": key.scroll_lock,
        "NUM_LOCK": key.num_lock,
        "PRINT_SCREEN": key.print_screen,
        "PAUSE": key.pause,
        "MENU": key.menu,
    }
    named.update({f"F{n}": getattr(key, f"f{n}") for n in range(1, 13)})
    named.update({str(n): getattr(key, f"_{n}") for n in range(10)})
    named.update({f"KP_{n}": getattr(key, f"keypad{n}") for n in range(10)})
    named.update({chr(c): getattr(key, chr(c).lower()) for c in range(ord("A"), ord("Z") + 1)})
    return {getattr(glfw, f"KEY_{name}"): imgui_key for name, imgui_key in named.items()}


class ImguiGlfwBackend:
    """Feeds imgui the window's size, time and keys, and draws its frames in the window's
    context. The current imgui context must be the panel's when any method is called."""

    def __init__(self, imgui, window):
        import glfw

        self.imgui, self.glfw, self.window = imgui, glfw, window
        self.io = imgui.get_io()
        self.key_map = _key_map(glfw, imgui)
        key = imgui.Key
        self._modifiers = {
            key.left_ctrl: key.mod_ctrl,
            key.right_ctrl: key.mod_ctrl,
            key.left_shift: key.mod_shift,
            key.right_shift: key.mod_shift,
            key.left_alt: key.mod_alt,
            key.right_alt: key.mod_alt,
            key.left_super: key.mod_super,
            key.right_super: key.mod_super,
        }
        platform_io = imgui.get_platform_io()
        platform_io.platform_get_clipboard_text_fn = lambda _ctx: (glfw.get_clipboard_string(window) or b"").decode()
        platform_io.platform_set_clipboard_text_fn = lambda _ctx, text: glfw.set_clipboard_string(window, text)
        self.io.display_size = imgui.ImVec2(*glfw.get_window_size(window))
        self.io.delta_time = 1.0 / 60.0
        imgui.backends.opengl3_init(GLSL_VERSION)
        self._gui_time = None
        self._pressed_since_frame = False  # a key (not a modifier) pressed since the last frame began
        self._held_releases: list = []  # modifier releases held back this frame
        self._releasing: list = []  # ... and those to send before the next one

    def keyboard_callback(self, _window, glfw_key: int, _scancode, action, _mods) -> None:
        imgui_key = self.key_map.get(glfw_key)
        if imgui_key is None:
            return
        down = action != self.glfw.RELEASE
        modifier = self._modifiers.get(imgui_key)
        if modifier is not None and not down and self._pressed_since_frame:
            # A chord's modifier let go in the same burst as its key (GLFW on X11 reports
            # Ctrl's release before A's): imgui applies a press and another key's release in
            # one frame, so it would see A without Ctrl. The release waits a frame.
            self._held_releases.append((imgui_key, modifier))
            return
        if modifier is not None and down:  # pressed again before its held release went out
            self._held_releases = [r for r in self._held_releases if r[0] != imgui_key]
            self._releasing = [r for r in self._releasing if r[0] != imgui_key]
        self.io.add_key_event(imgui_key, down)
        if modifier is not None:  # imgui keeps the modifier state as keys of their own
            self.io.add_key_event(modifier, down)
        elif down:
            self._pressed_since_frame = True

    @property
    def input_held(self) -> bool:
        """Modifier releases held back for the next frame (the loop must draw it)."""
        return bool(self._held_releases or self._releasing)

    def _release_held(self) -> None:
        """Before a frame: send the releases held during the one before it."""
        for imgui_key, modifier in self._releasing:
            self.io.add_key_event(imgui_key, False)
            self.io.add_key_event(modifier, False)
        self._releasing, self._held_releases = self._held_releases, []
        self._pressed_since_frame = False

    def process_inputs(self) -> None:
        """Before ``imgui.new_frame``: display size and scale, the time since the last frame."""
        imgui, glfw, io = self.imgui, self.glfw, self.io
        self._release_held()
        window_size = glfw.get_window_size(self.window)
        fb_size = glfw.get_framebuffer_size(self.window)
        io.display_size = imgui.ImVec2(*window_size)
        (w, h), (fb_w, fb_h) = window_size, fb_size
        io.display_framebuffer_scale = imgui.ImVec2(fb_w / w, fb_h / h) if w and h else imgui.ImVec2(1.0, 1.0)
        now = glfw.get_time()
        io.delta_time = now - self._gui_time if self._gui_time else 1.0 / 60.0
        if io.delta_time <= 0.0:
            io.delta_time = 1.0 / 1000.0
        self._gui_time = now
        imgui.backends.opengl3_new_frame()

    def render(self, draw_data) -> None:
        self.imgui.backends.opengl3_render_draw_data(draw_data)

    def shutdown(self) -> None:
        self.imgui.backends.opengl3_shutdown()
