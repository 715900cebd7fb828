"""Input dispatch: the handlers the glfw callbacks in :mod:`viewer.app.window` forward to
(tests call the same methods). Each feeds imgui first, then, unless the panel has the
mouse or keyboard, the 3D view: keys through :mod:`viewer.app.input.keymap`, drags through
:mod:`viewer.app.input.mouse`. Every event keeps frames coming until imgui has settled.

:class:`InputHandlers` is mixed into :class:`~viewer.app.app.App`, whose state it reads.
"""

from __future__ import annotations

from . import keymap
from .mouse import move_drag, start_drag


class InputHandlers:
    def _ui_wants_mouse(self) -> bool:
        return self.ui_visible and self.panel.want_mouse

    def _ui_wants_keyboard(self) -> bool:
        return self.ui_visible and self.panel.want_keyboard

    def on_cursor_pos(self, x: float, y: float) -> None:
        self.wake()
        self.cursor = (x, y)
        if self.panel is not None:
            self.panel.mouse_pos(x, y)
        if self.light_drag is not None:
            self.move_light_drag((x, y))
        elif self.drag is not None:
            move_drag(self.drag, (x, y), self.layout, self.orbit, self.options, self.view_camera.fov_y)

    def on_mouse_button(self, button: int, action: int, mods: int = 0) -> None:
        """Left drag orbits, right / middle / Shift+left drag pans, a drag on the split
        divider moves it, a left drag on a light's marker moves the light; Ctrl+click (or
        any click with the vector overlay on) picks."""
        self.wake()
        if self.panel is not None:
            self.panel.mouse_button(button, action == keymap.PRESS)
        if action == keymap.PRESS:
            ui_wants = self._ui_wants_mouse() and self.panel.wants_press_at(*self.cursor)
            if self.drag is not None or self.light_drag is not None or ui_wants:
                return
            if button == keymap.MOUSE_LEFT and not mods and self.start_light_drag(self.cursor):
                return  # on a light's marker: the drag moves the light
            self.drag = start_drag(button, mods, self.cursor, self.layout, self.options)
        elif action == keymap.RELEASE and self.light_drag is not None and button == keymap.MOUSE_LEFT:
            self.end_light_drag()
        elif action == keymap.RELEASE and self.drag is not None and button == self.drag.button:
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
            if self.light_drag is not None:
                self.end_light_drag()

    def on_char(self, codepoint: int) -> None:
        self.wake()
        if self.panel is not None:
            self.panel.char(codepoint)

    def on_key(self, key: int, scancode: int = 0, action: int = keymap.PRESS, mods: int = 0) -> None:
        self.wake()
        if self.panel is not None:
            self.panel.key(key, scancode, action, mods)
        if action == keymap.PRESS and not self._ui_wants_keyboard():
            keymap.handle_key(self, key, mods)
        elif action == keymap.PRESS and self.panel.text_field_has_keyboard:  # Ctrl+S, Ctrl+Shift+S, Ctrl+Q
            keymap.handle_key(self, key, mods, in_text_field=True)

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
