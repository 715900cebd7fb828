"""Input dispatch: the handlers the glfw callbacks in :mod:`viewer.app.window` forward to
(tests call the same methods). Each feeds imgui first, then, unless the panel has the
mouse or keyboard, the 3D view: keys through :mod:`viewer.app.input.keymap`, drags through
:mod:`viewer.app.input.mouse`, lights through :mod:`viewer.app.input.light_drag`. Every event
keeps frames coming until imgui has settled.
"""

from __future__ import annotations

from ..camera import scene_bounds
from . import keymap
from .light_drag import LightDrag, light_at
from .mouse import Drag, move_drag, start_drag


class Input:
    """A part of :class:`~viewer.app.app.App` (``app.input``): the cursor, the drag under way
    (orbit, pan, divider) and the light being dragged. Given the App (the keymap's actions
    take it), the document, the view options, the orbit camera, the frame clock (input wakes
    it), the panel's opening (imgui hears input first), the window's area (where the view
    is), the loader (a dropped file), the control table (a dragged light's new position), the
    picking (a click picks) and ``commit()`` (a light drag ends: one undo step). The App's
    ``view_camera`` is the camera drags and light drags move in."""

    def __init__(self, app, document, options, orbit, clock, panels, area, loader, controls, picking, commit):
        self.app, self.document, self.options, self.orbit, self.clock = app, document, options, orbit, clock
        self._panels, self.area, self._loader, self._controls = panels, area, loader, controls
        self._picking, self._commit = picking, commit
        self.cursor = (0.0, 0.0)
        self.drag: Drag | None = None
        self.light_drag: LightDrag | None = None

    @property
    def _panel(self):
        return self._panels.panel

    def _ui_wants_mouse(self) -> bool:
        return self.area.ui_visible and self._panel.want_mouse

    def _ui_wants_keyboard(self) -> bool:
        return self.area.ui_visible and self._panel.want_keyboard

    @property
    def dragging(self) -> bool:
        """A drag of the view or of a light is under way: frames keep coming."""
        return self.drag is not None or self.light_drag is not None

    def drag_at(self) -> tuple[float, float] | None:
        """The cursor in view pixels while a drag is under way (u_mouse follows it), else None."""
        return self.area.to_pixels(*self.cursor) if self.drag is not None else None

    def on_cursor_pos(self, x: float, y: float) -> None:
        self.clock.wake()
        self.cursor = (x, y)
        if self._panel is not None:
            self._panel.mouse_pos(x, y)
        if self.light_drag is not None:
            self.move_light_drag((x, y))
        elif self.drag is not None:
            move_drag(self.drag, (x, y), self.area.layout, self.orbit, self.options, self.app.view_camera.fov_y)

    def on_mouse_button(self, button: int, action: int, mods: int = 0) -> None:
        """Left drag orbits, right / middle / Shift+left drag pans, a drag on the split
        divider moves it, a left drag on a light's marker moves the light; Ctrl+click (or
        any click with the vector overlay on) picks."""
        self.clock.wake()
        panel = self._panel
        if panel is not None:
            panel.mouse_button(button, action == keymap.PRESS)
        if action == keymap.PRESS:
            ui_wants = self._ui_wants_mouse() and panel.wants_press_at(*self.cursor)
            if self.drag is not None or self.light_drag is not None or ui_wants:
                return
            if button == keymap.MOUSE_LEFT and not mods and self.start_light_drag(self.cursor):
                return  # on a light's marker: the drag moves the light
            self.drag = start_drag(button, mods, self.cursor, self.area.layout, self.options)
        elif action == keymap.RELEASE and self.light_drag is not None and button == keymap.MOUSE_LEFT:
            self.end_light_drag()
        elif action == keymap.RELEASE and self.drag is not None and button == self.drag.button:
            drag, self.drag = self.drag, None
            if drag.pick:
                self._picking.pick_at(*self.area.to_pixels(*drag.start))

    def on_scroll(self, dx: float, dy: float) -> None:
        self.clock.wake()
        if self._panel is not None:
            self._panel.scroll(dx, dy)
        if not self._ui_wants_mouse():
            self.orbit.zoom(dy)

    def on_focus(self, focused: bool) -> None:
        """Losing focus mid-drag ends the drag: the release may never come."""
        self.clock.wake()
        if self._panel is not None:
            self._panel.focus(focused)
        if not focused:
            self.drag = None
            if self.light_drag is not None:
                self.end_light_drag()

    def on_char(self, codepoint: int) -> None:
        self.clock.wake()
        if self._panel is not None:
            self._panel.char(codepoint)

    def on_key(self, key: int, scancode: int = 0, action: int = keymap.PRESS, mods: int = 0) -> None:
        self.clock.wake()
        if self._panel is not None:
            self._panel.key(key, scancode, action, mods)
        if action == keymap.PRESS and not self._ui_wants_keyboard():
            keymap.handle_key(self.app, key, mods)
        elif action == keymap.PRESS and self._panel is not None and self._panel.text_field_has_keyboard:
            keymap.handle_key(self.app, key, mods, in_text_field=True)  # Ctrl+S, Ctrl+Shift+S, Ctrl+Q

    def on_drop(self, paths) -> None:
        """A file dropped on the window: a .toml loads as a scene, a mesh replaces the objects."""
        self.clock.wake()
        for path in paths:
            self._loader.load(path)
            break

    # -- lights in the view --------------------------------------------------------------

    def start_light_drag(self, at) -> bool:
        """A press at window point ``at`` on a light's marker grabs the light."""
        if not self.options.markers:
            return False
        scene = self.document.scene
        center, radius = scene_bounds(scene)
        pixel = self.area.to_pixels(*at)
        camera = self.app.view_camera
        index = light_at(scene.lights, camera, camera.size, pixel, center, radius)
        if index is None:
            return False
        self.light_drag = LightDrag.start(index, scene.lights[index], camera, camera.size, pixel, center, radius)
        return True

    def move_light_drag(self, at) -> None:
        drag = self.light_drag
        camera = self.app.view_camera
        change = drag.move(camera, camera.size, self.area.to_pixels(*at))
        if change is not None and drag.index < len(self.document.scene.lights):
            for field, value in change.items():
                self._controls.set(f"lights[{drag.index}].{field}", value)

    def end_light_drag(self) -> None:
        self.light_drag = None
        self._commit()
